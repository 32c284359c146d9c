"""Grounding roles: the concepts places and objects are, what a detector reports, which
labels a region can have, and what a detection says of the labels it did not report.

An ontology declares them in its own file (docs/ontology-language.md, "Grounding
declarations")::

    place root Environment
    object root Object
    detector labels Table, Chair, Board
    region labels Office, Classroom, Hallway
    detection sets false other labels except Board
    detection of Board sets false nothing

Whatever a file leaves out takes the default, when the concept it needs exists: the
place root ``Environment``, the object root ``Object``, as detector labels the leaves
under the object root (not defined, nothing included under them), as region labels the
leaves under the place root (no place concept under them), and a detection setting every
other detector label false. ``Ontology.grounding`` is the result; ``check`` finds what is
wrong (errors) or missing (warnings: an ontology without a place root is valid, but its
places cannot be classified); ``require_classifiable`` is the test every consumer that
classifies places runs first.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

from ontology.errors import Diagnostic, OntologyError
from ontology.exclusion import overlapping_pairs
from ontology.syntax import (
    Axiom,
    Concept,
    Definition,
    DetectionRule,
    Inclusion,
    LabelDeclaration,
    RootDeclaration,
    Span,
    role_names_in,
)

__all__ = [
    "OBJECT_ROOT",
    "PLACE_ROOT",
    "GroundingRoles",
    "NotClassifiableError",
    "object_leaves",
    "place_leaves",
    "require_classifiable",
]

class Ontology(Protocol):
    """What grounding roles are read from: a valid ``ontology.model.Ontology`` (named by
    what it offers, as the model itself resolves its roles with this module)."""

    @property
    def axioms(self) -> tuple[Axiom, ...]: ...
    @property
    def concepts(self) -> tuple[str, ...]: ...
    @property
    def definitions(self) -> Mapping[str, Definition]: ...
    @property
    def inclusions(self) -> Mapping[str, Inclusion]: ...
    @property
    def grounding(self) -> GroundingRoles: ...
    def told_superconcepts(self, name: str) -> set[str]: ...
    def concepts_under(self, root: str) -> tuple[str, ...]: ...


#: The root names taken when a file declares none (and has a concept of that name).
PLACE_ROOT = "Environment"
OBJECT_ROOT = "Object"


@dataclass(frozen=True)
class GroundingRoles:
    """The grounding roles of one ontology, declared or defaulted (module docstring).

    ``negatives`` pairs every detector label, in order, with the labels a detection of it
    sets false. ``declared`` names the fields the file declares itself.
    """

    place_root: str | None
    object_root: str | None
    detector_labels: tuple[str, ...]
    region_labels: tuple[str, ...]
    negatives: tuple[tuple[str, frozenset[str]], ...]
    declared: frozenset[str]

    def sets_false(self, label: str) -> frozenset[str]:
        """The labels a detection of ``label`` sets false."""
        for detected, negated in self.negatives:
            if detected == label:
                return negated
        raise KeyError(f"{label!r} is not a detector label")

    @property
    def negative_map(self) -> dict[str, frozenset[str]]:
        return dict(self.negatives)

    def missing(self) -> tuple[str, ...]:
        """Why places cannot be classified with these roles (nothing when they can)."""
        return tuple(reason for _, reason in self.missing_by_root())

    def missing_by_root(self) -> tuple[tuple[str, str], ...]:
        """``missing()``, each reason with the root it is about (place or object)."""
        reasons = []
        for kind, root, labels, default, individual, label_kind in (
            ("place", self.place_root, self.region_labels, PLACE_ROOT, "place", "region"),
            ("object", self.object_root, self.detector_labels, OBJECT_ROOT, "detected object",
             "detector"),
        ):
            if root is None:
                article = "an" if kind[0] in "aeiou" else "a"
                reasons.append((kind, (
                    f"places cannot be classified until {article} {kind} root is declared: "
                    f"add `{kind} root C` naming the concept every {individual} is (there is "
                    f"no concept {default} to take by default)")))
            elif not labels:
                reasons.append((kind, (
                    f"places cannot be classified: no {kind} concept under the {kind} root "
                    f"{root} can be a {label_kind} label (define or include concepts under "
                    f"it, or declare `{label_kind} labels ...`)")))
        return tuple(reasons)


class NotClassifiableError(OntologyError):
    """A valid ontology whose places cannot be classified: a grounding role is missing."""


def require_classifiable(ontology: Ontology) -> GroundingRoles:
    """The ontology's grounding roles, or NotClassifiableError saying what to declare.

    classify, label and serve call this before they ground anything, so a person's
    ontology without a place root is refused with the same words everywhere.
    """
    roles = ontology.grounding
    missing = _missing(ontology, roles)
    if missing:
        raise NotClassifiableError(missing)
    return roles


def _missing(ontology: Ontology, roles: GroundingRoles) -> list[Diagnostic]:
    """``roles.missing()``, each at the root declaration it is about, if there is one."""
    declared = _Declarations(ontology.axioms)
    located = []
    for kind, reason in roles.missing_by_root():
        declaration = declared.root_declaration(kind)
        located.append(Diagnostic(declaration.span if declaration else None, reason))
    return located


# ---------------------------------------------------------------------------
# Resolution
# ---------------------------------------------------------------------------


def object_leaves(ontology: Ontology, root: str) -> tuple[str, ...]:
    """The concepts under ``root`` that are not defined and have nothing under them: what
    a detector can tell apart (Table, Chair, ... in the bundled ontology)."""
    undefined = [c for c in ontology.concepts if c not in ontology.definitions]
    has_sub = set().union(*(ontology.told_superconcepts(c) for c in undefined))
    return tuple(
        c
        for c in ontology.concepts_under(root)
        if c != root and c in undefined and c not in has_sub
    )


def place_leaves(ontology: Ontology, root: str) -> tuple[str, ...]:
    """The place concepts under ``root`` with no place concept under them: the most
    specific places (Office, Classroom, Hallway in the bundled ontology)."""
    places = [c for c in ontology.concepts_under(root) if c != root]
    inner = {p for c in places for p in ontology.told_superconcepts(c)}
    return tuple(c for c in places if c not in inner)


def resolve(ontology: Ontology) -> GroundingRoles:
    """The grounding roles of a valid ontology: the declared ones and the defaults."""
    declared = _Declarations(ontology.axioms)
    concepts = set(ontology.concepts)
    place_root = declared.root("place") or (PLACE_ROOT if PLACE_ROOT in concepts else None)
    object_root = declared.root("object") or (OBJECT_ROOT if OBJECT_ROOT in concepts else None)
    detector = declared.labels("detector")
    if detector is None:
        detector = object_leaves(ontology, object_root) if object_root else ()
    region = declared.labels("region")
    if region is None:
        region = place_leaves(ontology, place_root) if place_root else ()
    negatives = tuple(
        (label, _negated(declared.rule_for(label), label, detector)) for label in detector
    )
    return GroundingRoles(place_root, object_root, detector, region, negatives,
                          declared.fields())


def _negated(rule: DetectionRule | None, label: str,
             labels: tuple[str, ...]) -> frozenset[str]:
    if rule is not None and rule.sets_false is not None:
        return frozenset(rule.sets_false) - {label}
    keeps = set(rule.keeps) if rule is not None else set()
    return frozenset(labels) - {label} - keeps


class _Declarations:
    """The grounding declarations of a list of axioms, by what they declare."""

    def __init__(self, axioms: Sequence[Axiom]) -> None:
        self.roots = [a for a in axioms if isinstance(a, RootDeclaration)]
        self.label_lists = [a for a in axioms if isinstance(a, LabelDeclaration)]
        self.rules = [a for a in axioms if isinstance(a, DetectionRule)]

    def root(self, kind: str) -> str | None:
        return next((r.name for r in self.roots if r.kind == kind), None)

    def root_declaration(self, kind: str) -> RootDeclaration | None:
        return next((r for r in self.roots if r.kind == kind), None)

    def labels(self, kind: str) -> tuple[str, ...] | None:
        found = self.label_declaration(kind)
        return tuple(dict.fromkeys(found.names)) if found is not None else None

    def label_declaration(self, kind: str) -> LabelDeclaration | None:
        return next((a for a in self.label_lists if a.kind == kind), None)

    def rule_for(self, label: str) -> DetectionRule | None:
        own = next((r for r in self.rules if r.label == label), None)
        return own or next((r for r in self.rules if r.label is None), None)

    def fields(self) -> frozenset[str]:
        names = {f"{r.kind}_root" for r in self.roots}
        names |= {f"{a.kind}_labels" for a in self.label_lists}
        return frozenset(names | ({"negatives"} if self.rules else set()))


# ---------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------


def declaration_problems(axioms: Sequence[Axiom]) -> list[Diagnostic]:
    """What is wrong with the grounding declarations on their own (before the ontology is
    known to be valid): something declared twice, a name listed twice."""
    diagnostics = []
    first: dict[tuple[str, str | None], Span | None] = {}
    key: tuple[str, str | None]
    for axiom in axioms:
        match axiom:
            case RootDeclaration(kind=kind):
                key, what = ("root", kind), f"`{kind} root`"
            case LabelDeclaration(kind=kind):
                key, what = ("labels", kind), f"`{kind} labels`"
            case DetectionRule(label=label):
                key = ("negatives", label)
                what = "the default `detection sets false`" if label is None else \
                    f"`detection of {label}`"
            case _:
                continue
        if key in first:
            where = f" at {first[key]}" if first[key] else ""
            diagnostics.append(Diagnostic(axiom.span, f"{what} is declared twice (first{where})"))
        else:
            first[key] = axiom.span
        diagnostics += _listed_twice(axiom)
    return diagnostics


def _listed_twice(axiom: Axiom) -> Iterator[Diagnostic]:
    if isinstance(axiom, LabelDeclaration):
        names = axiom.names
    elif isinstance(axiom, DetectionRule):
        names = axiom.sets_false if axiom.sets_false is not None else axiom.keeps
    else:
        return
    seen: set[str] = set()
    for name, span in _named(names, axiom.name_spans, axiom.span):
        if name in seen:
            yield Diagnostic(span, f"{name!r} is listed twice")
        seen.add(name)


def _named(names: Sequence[str], spans: Sequence[Span | None],
           fallback: Span | None) -> Iterator[tuple[str, Span | None]]:
    for index, name in enumerate(names):
        yield name, (spans[index] if index < len(spans) else None) or fallback


def check(ontology: Ontology) -> tuple[list[Diagnostic], list[Diagnostic]]:
    """(errors, warnings) of the grounding roles of an otherwise valid ontology."""
    roles = ontology.grounding
    declared = _Declarations(ontology.axioms)
    errors = _root_problems(roles, declared)
    errors += _label_problems(ontology, roles, declared, "region", roles.place_root)
    errors += _label_problems(ontology, roles, declared, "detector", roles.object_root)
    errors += _rule_problems(roles, declared)
    warnings = _missing(ontology, roles)
    if not errors:
        warnings += _overlapping_region_labels(ontology, roles, declared)
    return errors, warnings


def _root_problems(roles: GroundingRoles, declared: _Declarations) -> list[Diagnostic]:
    if roles.place_root is None or roles.place_root != roles.object_root:
        return []
    declaration = declared.root_declaration("object") or declared.root_declaration("place")
    span = declaration.span if declaration is not None else None
    return [Diagnostic(span, f"{roles.place_root} cannot be both the place root and the "
                             "object root: places and objects are different individuals")]


def _label_problems(ontology: Ontology, roles: GroundingRoles, declared: _Declarations,
                    kind: str, root: str | None) -> list[Diagnostic]:
    """Declared labels must be under their root, and region labels must not contain one
    another (defaulted labels are so by construction)."""
    declaration = declared.label_declaration(kind)
    if declaration is None:
        return []
    root_kind = "place" if kind == "region" else "object"
    if root is None:
        return [Diagnostic(declaration.span,
                           f"`{kind} labels` needs a {root_kind} root: declare "
                           f"`{root_kind} root C` (there is no concept "
                           f"{PLACE_ROOT if kind == 'region' else OBJECT_ROOT})")]
    under = set(ontology.concepts_under(root)) - {root}
    problems = []
    named = list(_named(declaration.names, declaration.name_spans, declaration.span))
    for name, span in named:
        if name == root:
            problems.append(Diagnostic(span, f"the {root_kind} root {root} cannot be one of "
                                             f"the {kind} labels: every {root_kind} is one"))
        elif name not in under:
            problems.append(Diagnostic(span, f"{kind} label {name} is not under the "
                                             f"{root_kind} root {root}: no definition, "
                                             f"inclusion or condition puts it there"))
    if kind == "region":
        for name, span in named:
            for other in ontology.told_superconcepts(name) & set(declaration.names):
                problems.append(Diagnostic(span, (
                    f"region labels {other} and {name} overlap: every {name} is a {other}; "
                    "region labels must exclude each other (keep the more specific one)")))
    return problems


def _rule_problems(roles: GroundingRoles, declared: _Declarations) -> list[Diagnostic]:
    labels = set(roles.detector_labels)
    listing = ", ".join(roles.detector_labels) or "none"
    problems = []
    for rule in declared.rules:
        if rule.label is not None and rule.label not in labels:
            problems.append(Diagnostic(rule.label_span or rule.span, (
                f"`detection of {rule.label}`: {rule.label} is not a detector label "
                f"(they are: {listing})")))
            continue
        names = rule.sets_false if rule.sets_false is not None else rule.keeps
        for name, span in _named(names, rule.name_spans, rule.span):
            if name not in labels:
                problems.append(Diagnostic(span, f"{name} is not a detector label "
                                                 f"(they are: {listing})"))
            elif name == rule.label and rule.sets_false is not None:
                problems.append(Diagnostic(span, f"a detection of {name} cannot set {name} "
                                                 "false"))
    return problems


def _overlapping_region_labels(ontology: Ontology, roles: GroundingRoles,
                               declared: _Declarations) -> list[Diagnostic]:
    declaration = declared.label_declaration("region")
    span = declaration.span if declaration is not None else None
    bodies: dict[str, list[Concept]] = {}
    for name, definition in ontology.definitions.items():
        bodies.setdefault(name, []).append(definition.body)
    for name, inclusion in ontology.inclusions.items():
        bodies.setdefault(name, []).append(inclusion.superconcept)
    return [
        Diagnostic(span, (
            f"region labels {first} and {second} may overlap: their definitions do not "
            "exclude each other, and a region's labels should (e.g. `and not some "
            f"{_example_role(bodies, first, second)}.X` for an object X the other one "
            "contains)"))
        for first, second in overlapping_pairs(bodies, roles.region_labels)
    ]


def _example_role(bodies: dict[str, list[Concept]], first: str, second: str) -> str:
    """A role the two labels' told bodies use, for the example of a warning about them:
    the file's own words (``contains`` where they use none)."""
    used = set().union(*(role_names_in(body) for name in (first, second)
                         for body in bodies.get(name, [])))
    return min(used) if used else "contains"
