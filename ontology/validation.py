"""Validation of CRALC axioms: everything that must hold before an ontology can be grounded.

``validate`` collects every problem rather than stopping at the first, each at its
``file:line:col``: names declared once and legal, every used name declared (with a "did
you mean"), intervals inside [0, 1], one probabilistic shape per concept and one
assessment per role, acyclic definitions, well-formed types, grounding declarations
of declared concepts made once (what they must say of the hierarchy is checked on the
valid ontology, ``ontology.grounding``). The rules:
docs/ontology-language.md, "Rules a file must satisfy"; why: docs/design.md §1.3-1.4.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from ontology.dependencies import is_acyclic, path
from ontology.errors import Diagnostic, OntologyError
from ontology.grounding import declaration_problems
from ontology.printer import format_concept, format_interval, is_name
from ontology.syntax import (
    And,
    Axiom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    DetectionRule,
    Exists,
    Forall,
    Inclusion,
    Interval,
    LabelDeclaration,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    RootDeclaration,
    Span,
    TypeDeclaration,
)


def validate(axioms: Sequence[Axiom]) -> None:
    """Raise ``OntologyError`` listing every problem (sorted by position) if there is any."""
    vocabulary, diagnostics = _check_declarations(axioms)
    diagnostics += _check_names_used(axioms, vocabulary)
    diagnostics += _check_intervals(axioms)
    diagnostics += _check_types(axioms)
    diagnostics += _check_probabilistic_shapes(axioms)
    diagnostics += _check_everything_has_a_probability(axioms, vocabulary)
    diagnostics += _check_acyclic(axioms)
    diagnostics += declaration_problems(axioms)
    if diagnostics:
        raise OntologyError(sorted(diagnostics, key=_position))


def _position(diagnostic: Diagnostic) -> tuple[int, str, int, int]:
    """Sort key: located diagnostics in file order, then the unlocated ones as found."""
    span = diagnostic.span
    return (0, span.source, span.line, span.column) if span else (1, "", 0, 0)


def _where(span: Span | None) -> str:
    return f" at {span}" if span else ""


# ---------------------------------------------------------------------------
# Declarations and names
# ---------------------------------------------------------------------------


@dataclass
class _DeclaredNames:
    """Declared names, each with the span of its (first) declaration."""

    concepts: dict[str, Span | None]
    roles: dict[str, Span | None]


def _declared_names(axiom: ConceptDeclaration | RoleDeclaration | TypeDeclaration
                    | LabelDeclaration | DetectionRule,
                    names: Sequence[str]) -> Iterator[tuple[str, Span | None]]:
    """Each name of a declaration with its own span (the declaration's when unknown)."""
    spans = axiom.name_spans if len(axiom.name_spans) == len(names) else ()
    for index, name in enumerate(names):
        yield name, (spans[index] if spans else None) or axiom.span


def _check_declarations(axioms: Sequence[Axiom]) -> tuple[_DeclaredNames, list[Diagnostic]]:
    vocabulary = _DeclaredNames({}, {})
    diagnostics: list[Diagnostic] = []
    for axiom in axioms:
        if isinstance(axiom, ConceptDeclaration):
            kind, table = "concept", vocabulary.concepts
        elif isinstance(axiom, RoleDeclaration):
            kind, table = "role", vocabulary.roles
        else:
            continue
        for name, span in _declared_names(axiom, axiom.names):
            if not is_name(name, kind):
                diagnostics.append(Diagnostic(span, _bad_name(kind, name)))
            if name in vocabulary.concepts:
                earlier, first = "concept", vocabulary.concepts[name]
            elif name in vocabulary.roles:
                earlier, first = "role", vocabulary.roles[name]
            else:
                table[name] = span
                continue
            problem = "declared twice" if earlier == kind else "declared as a concept and a role"
            diagnostics.append(
                Diagnostic(span, f"{name!r} is {problem} (first as a {earlier}{_where(first)})")
            )
    return vocabulary, diagnostics


def _bad_name(kind: str, name: str) -> str:
    return (
        f"{name!r} is not a valid {kind} name: use letters, digits and _, not starting "
        "with a digit, and no keyword"
    )


def _names_in(concept: Concept, fallback: Span | None) -> Iterator[tuple[str, str, Span | None]]:
    """(kind, name, span) of every name occurrence in ``concept``; kind is concept or role."""
    match concept:
        case ConceptName(name=name, span=span):
            yield "concept", name, span or fallback
        case And(operands=operands) | Or(operands=operands):
            for operand in operands:
                yield from _names_in(operand, concept.span or fallback)
        case Not(operand=operand):
            yield from _names_in(operand, concept.span or fallback)
        case Exists(role=role, filler=filler) | Forall(role=role, filler=filler):
            yield "role", role, concept.role_span or concept.span or fallback
            yield from _names_in(filler, concept.span or fallback)


def _names_used_by(axiom: Axiom) -> Iterator[tuple[str, str, Span | None]]:
    """(kind, name, span) of every name that ``axiom`` uses (declarations excluded)."""
    match axiom:
        case Inclusion(name=name, superconcept=body) | Definition(name=name, body=body):
            yield "concept", name, axiom.span
            yield from _names_in(body, axiom.span)
        case ProbabilisticInclusion(name=name, given=given):
            yield "concept", name, axiom.span
            yield from _names_in(given, axiom.span)
        case RoleAssessment(role=role):
            yield "role", role, axiom.span
        case TypeDeclaration(concepts=concepts):
            for name, span in _declared_names(axiom, concepts):
                yield "concept", name, span
        case RootDeclaration(name=name):
            yield "concept", name, axiom.name_span or axiom.span
        case LabelDeclaration(names=names):
            for name, span in _declared_names(axiom, names):
                yield "concept", name, span
        case DetectionRule(label=label, sets_false=sets_false, keeps=keeps):
            if label is not None:
                yield "concept", label, axiom.label_span or axiom.span
            listed = sets_false if sets_false is not None else keeps
            for name, span in _declared_names(axiom, listed):
                yield "concept", name, span


def _check_names_used(axioms: Sequence[Axiom], vocabulary: _DeclaredNames) -> list[Diagnostic]:
    known = {"concept": vocabulary.concepts, "role": vocabulary.roles}
    diagnostics = []
    for axiom in axioms:
        for kind, name, span in _names_used_by(axiom):
            if name in known[kind]:
                continue
            other = "role" if kind == "concept" else "concept"
            if name in known[other]:
                message = f"{name!r} is a {other}, not a {kind}"
            else:
                message = f"unknown {kind} {name!r}"
                close = difflib.get_close_matches(name, list(known[kind]), n=1)
                if close:
                    message += f" (did you mean {close[0]!r}?)"
            diagnostics.append(Diagnostic(span, message))
    return diagnostics


# ---------------------------------------------------------------------------
# Intervals and types
# ---------------------------------------------------------------------------


def _check_intervals(axioms: Sequence[Axiom]) -> list[Diagnostic]:
    diagnostics = []
    for axiom in axioms:
        if isinstance(axiom, ProbabilisticInclusion | RoleAssessment):
            interval: Interval = axiom.interval
            # Written so that NaN fails too: every comparison with NaN is false.
            if not 0.0 <= interval.lower <= interval.upper <= 1.0:
                diagnostics.append(Diagnostic(
                    interval.span or axiom.span,
                    f"interval {format_interval(interval)} is not a probability interval: "
                    "need 0 <= lower <= upper <= 1",
                ))
    return diagnostics


def _check_types(axioms: Sequence[Axiom]) -> list[Diagnostic]:
    diagnostics = []
    seen: dict[str, Span | None] = {}
    for axiom in axioms:
        if not isinstance(axiom, TypeDeclaration):
            continue
        if not is_name(axiom.name, "type"):
            diagnostics.append(Diagnostic(axiom.span, _bad_name("type", axiom.name)))
        if axiom.name in seen:
            diagnostics.append(Diagnostic(
                axiom.span,
                f"type {axiom.name!r} is declared twice (first{_where(seen[axiom.name])})",
            ))
        else:
            seen[axiom.name] = axiom.span
    return diagnostics


# ---------------------------------------------------------------------------
# Probabilistic shapes
# ---------------------------------------------------------------------------


def _text_of(axiom: ProbabilisticInclusion) -> str:
    """How the axiom reads, without its interval: ``P(C)`` or ``P(C | D)``."""
    if axiom.is_prior:
        return f"P({axiom.name})"
    return f"P({axiom.name} | {format_concept(axiom.given)})"


def _check_probabilistic_shapes(axioms: Sequence[Axiom]) -> list[Diagnostic]:
    definitions: dict[str, list[Definition]] = {}
    inclusions: dict[str, list[Inclusion]] = {}
    probabilities: dict[str, list[ProbabilisticInclusion]] = {}
    assessments: dict[str, list[RoleAssessment]] = {}
    for axiom in axioms:
        match axiom:
            case Definition(name=name):
                definitions.setdefault(name, []).append(axiom)
            case Inclusion(name=name):
                inclusions.setdefault(name, []).append(axiom)
            case ProbabilisticInclusion(name=name):
                probabilities.setdefault(name, []).append(axiom)
            case RoleAssessment(role=role):
                assessments.setdefault(role, []).append(axiom)

    diagnostics = []
    for name, found in definitions.items():
        diagnostics += [
            Diagnostic(d.span, f"concept {name!r} is defined twice (first{_where(found[0].span)})")
            for d in found[1:]
        ]
    for name, included in inclusions.items():
        diagnostics += [
            Diagnostic(
                i.span,
                f"concept {name!r} has a second inclusion (first{_where(included[0].span)}): "
                f"combine them with `and` into one `{name} sub ...`",
            )
            for i in included[1:]
        ]
    for role, assessed in assessments.items():
        diagnostics += [
            Diagnostic(a.span, f"P({role}) is given twice (first{_where(assessed[0].span)})")
            for a in assessed[1:]
        ]
    for name in dict.fromkeys([*definitions, *inclusions, *probabilities]):
        diagnostics += _check_concept_shape(
            name, definitions.get(name, []), inclusions.get(name, []), probabilities.get(name, [])
        )
    return diagnostics


def _check_concept_shape(name: str, definitions: list[Definition], inclusions: list[Inclusion],
                         probabilities: list[ProbabilisticInclusion]) -> list[Diagnostic]:
    """Check that one concept has one of the four allowed shapes (see the module docstring)."""
    if definitions:
        deterministic = "a defined concept is deterministic"
        return [
            Diagnostic(i.span, f"{name!r} is defined, so it cannot also have an inclusion: "
                               f"{deterministic}")
            for i in inclusions
        ] + [
            Diagnostic(p.span, f"{name!r} is defined, so it cannot have {_text_of(p)}: "
                               f"{deterministic}")
            for p in probabilities
        ]

    diagnostics = []
    distinct: list[ProbabilisticInclusion] = []
    for p in probabilities:
        first = next((q for q in distinct if q.given == p.given), None)
        if first is None:
            distinct.append(p)
        else:
            diagnostics.append(
                Diagnostic(p.span, f"{_text_of(p)} is given twice (first{_where(first.span)})")
            )

    if inclusions:
        superconcept = inclusions[0].superconcept
        expected = f"P({name} | {format_concept(superconcept)})"
        diagnostics += [
            Diagnostic(p.span, f"{_text_of(p)} must condition on {name}'s superconcept "
                               f"{format_concept(superconcept)}: write {expected}")
            for p in distinct
            if p.given != superconcept
        ]
        return diagnostics

    priors = [p for p in distinct if p.is_prior]
    conditionals = [p for p in distinct if not p.is_prior]
    if priors and conditionals:
        later = max(priors[0], conditionals[0], key=probabilities.index)
        diagnostics.append(Diagnostic(
            later.span,
            f"{name!r} has both a prior P({name}) and a conditional "
            f"{_text_of(conditionals[0])}: give either the prior or the conditionals",
        ))
    elif conditionals:
        first, *others = conditionals
        for index, p in enumerate(others):
            if index > 0 or not _complementary(first.given, p.given):
                condition, negation = format_concept(first.given), format_concept(Not(first.given))
                diagnostics.append(Diagnostic(
                    p.span,
                    f"{_text_of(p)} must condition on {condition} or on {negation}, "
                    f"like {_text_of(first)}{_where(first.span)}",
                ))
    return diagnostics


def _complementary(a: Concept, b: Concept) -> bool:
    return b == Not(a) or a == Not(b)


def _check_everything_has_a_probability(axioms: Sequence[Axiom],
                                        vocabulary: _DeclaredNames) -> list[Diagnostic]:
    described = {
        a.name for a in axioms if isinstance(a, Definition | Inclusion | ProbabilisticInclusion)
    }
    assessed = {a.role for a in axioms if isinstance(a, RoleAssessment)}
    return [
        Diagnostic(span, f"concept {name} has no prior: add P({name}) in [a, b]")
        for name, span in vocabulary.concepts.items()
        if name not in described
    ] + [
        Diagnostic(span, f"role {role} has no probability: add P({role}) in [a, b]")
        for role, span in vocabulary.roles.items()
        if role not in assessed
    ]


# ---------------------------------------------------------------------------
# Acyclicity
# ---------------------------------------------------------------------------


# The axioms that describe a named concept in terms of others: the arcs of the "uses" graph.
_DescribingAxiom = Definition | Inclusion | ProbabilisticInclusion


def _parents_used(axiom: _DescribingAxiom) -> list[str]:
    """Concept names that ``axiom`` describes its concept with, in order of appearance.

    Roles never have incoming arcs (no axiom describes a role in terms of concepts), so
    they cannot lie on a cycle and are left out of the graph.
    """
    match axiom:
        case Definition(body=body) | Inclusion(superconcept=body):
            return _ordered_names(body)
        case ProbabilisticInclusion(given=given) if not axiom.is_prior:
            return _ordered_names(given)
    return []


def _ordered_names(concept: Concept) -> list[str]:
    names = [name for kind, name, _ in _names_in(concept, None) if kind == "concept"]
    return list(dict.fromkeys(names))


def _check_acyclic(axioms: Sequence[Axiom]) -> list[Diagnostic]:
    """Add the "uses" arcs axiom by axiom; an arc that would close a cycle is reported at the
    axiom that adds it, and left out so that each cycle is reported exactly once.

    Valid ontologies, the usual case, are recognised in linear time first; the arc-by-arc
    search only runs when there is a cycle to name.
    """
    arcs = [(axiom, parent) for axiom in axioms if isinstance(axiom, _DescribingAxiom)
            for parent in _parents_used(axiom)]
    if _is_acyclic(arcs):
        return []
    uses: dict[str, list[str]] = {}
    diagnostics = []
    for axiom, parent in arcs:
        child = axiom.name
        path_back = path(uses, parent, child)
        if path_back is None:
            uses.setdefault(child, []).append(parent)
        else:
            cycle = " -> ".join([child, *path_back])
            diagnostics.append(Diagnostic(axiom.span, f"cycle: {cycle}"))
    return diagnostics


def _is_acyclic(arcs: list[tuple[_DescribingAxiom, str]]) -> bool:
    uses: dict[str, set[str]] = {}
    for axiom, parent in arcs:
        uses.setdefault(axiom.name, set()).add(parent)
    return is_acyclic(uses)
