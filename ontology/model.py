"""The Ontology object: a validated set of axioms with the lookups grounding needs.

An ``Ontology`` can only exist valid: its constructor runs the full validation and
raises ``OntologyError`` otherwise, so no caller ever holds a half-built ontology.
Equality is by meaning, not by layout: axiom order and how declarations are grouped
do not matter (RDF has neither), so text -> OWL -> text compares equal. What is true
but worth a person's attention (places that cannot be classified yet, region labels
that may overlap) is in ``warnings``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property

from ontology.errors import Diagnostic, OntologyError
from ontology.grounding import GroundingRoles
from ontology.syntax import (
    GROUNDING_DECLARATIONS,
    And,
    Axiom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    DetectionRule,
    Inclusion,
    Interval,
    LabelDeclaration,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    TypeDeclaration,
)


@dataclass(frozen=True, eq=False)
class Ontology:
    """A validated CRALC ontology.

    ``iri`` is metadata for OWL export (the ontology's namespace); it does not take part
    in equality.
    """

    axioms: tuple[Axiom, ...]
    iri: str | None = field(default=None)

    def __post_init__(self) -> None:
        from ontology.validation import validate

        object.__setattr__(self, "axioms", tuple(self.axioms))
        validate(self.axioms)
        errors, _ = self._grounding_check
        if errors:
            raise OntologyError(errors)

    @classmethod
    def of(cls, axioms: Iterable[Axiom], iri: str | None = None) -> Ontology:
        return cls(tuple(axioms), iri)

    # -- equality by meaning -------------------------------------------------
    @cached_property
    def _key(self) -> tuple[frozenset[object], ...]:
        skipped = (ConceptDeclaration, RoleDeclaration, TypeDeclaration, *GROUNDING_DECLARATIONS)
        logical = frozenset(a for a in self.axioms if not isinstance(a, skipped))
        types = frozenset((t.name, frozenset(t.concepts)) for t in self.types.values())
        grounding = frozenset(
            _grounding_meaning(a) for a in self.axioms if isinstance(a, GROUNDING_DECLARATIONS)
        )
        return (frozenset(self.concepts), frozenset(self.roles), types, logical, grounding)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Ontology) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    # -- vocabulary ----------------------------------------------------------
    @cached_property
    def concepts(self) -> tuple[str, ...]:
        """Declared concept names, in declaration order."""
        names = [n for a in self.axioms if isinstance(a, ConceptDeclaration) for n in a.names]
        return tuple(dict.fromkeys(names))

    @cached_property
    def roles(self) -> tuple[str, ...]:
        """Declared role names, in declaration order."""
        names = [n for a in self.axioms if isinstance(a, RoleDeclaration) for n in a.names]
        return tuple(dict.fromkeys(names))

    @cached_property
    def types(self) -> dict[str, TypeDeclaration]:
        return {a.name: a for a in self.axioms if isinstance(a, TypeDeclaration)}

    # -- grounding roles -------------------------------------------------------
    @cached_property
    def grounding(self) -> GroundingRoles:
        """Which concepts are the place and object roots, the detector's and the regions'
        labels, what a detection sets false: declared in the file or defaulted
        (``ontology.grounding``)."""
        from ontology.grounding import resolve

        return resolve(self)

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        """What is valid but keeps the ontology from being used fully (e.g. no place root:
        its places cannot be classified)."""
        return tuple(self._grounding_check[1])

    @cached_property
    def _grounding_check(self) -> tuple[list[Diagnostic], list[Diagnostic]]:
        from ontology.grounding import check

        return check(self)

    # -- lookups by concept name ----------------------------------------------
    @cached_property
    def definitions(self) -> dict[str, Definition]:
        return {a.name: a for a in self.axioms if isinstance(a, Definition)}

    @cached_property
    def inclusions(self) -> dict[str, Inclusion]:
        return {a.name: a for a in self.axioms if isinstance(a, Inclusion)}

    @cached_property
    def probabilistic_inclusions(self) -> dict[str, tuple[ProbabilisticInclusion, ...]]:
        """The probabilistic inclusions P(C | D) of each concept C (priors included)."""
        out: dict[str, list[ProbabilisticInclusion]] = {}
        for a in self.axioms:
            if isinstance(a, ProbabilisticInclusion):
                out.setdefault(a.name, []).append(a)
        return {k: tuple(v) for k, v in out.items()}

    @cached_property
    def role_intervals(self) -> dict[str, Interval]:
        return {a.role: a.interval for a in self.axioms if isinstance(a, RoleAssessment)}

    def prior(self, name: str) -> Interval | None:
        """P(name) ∈ [a, b] if the ontology states it."""
        for a in self.probabilistic_inclusions.get(name, ()):
            if a.is_prior:
                return a.interval
        return None

    def is_primitive(self, name: str) -> bool:
        """A concept that is neither defined nor included in another: a root of the network."""
        return name not in self.definitions and name not in self.inclusions and not any(
            not a.is_prior for a in self.probabilistic_inclusions.get(name, ())
        )

    # -- told subsumption ----------------------------------------------------
    def told_superconcepts(self, name: str) -> set[str]:
        """Names that ``name`` is told to be under: top-level conjuncts of its definition,
        inclusion or conditioning concepts, closed transitively. Used to find which
        concepts describe places and which describe objects, without a reasoner."""
        seen: set[str] = set()
        stack = [name]
        while stack:
            current = stack.pop()
            for parent in self._direct_told_parents(current):
                if parent not in seen:
                    seen.add(parent)
                    stack.append(parent)
        return seen

    def _direct_told_parents(self, name: str) -> set[str]:
        parents: set[str] = set()
        bodies: list[Concept] = []
        if name in self.definitions:
            bodies.append(self.definitions[name].body)
        if name in self.inclusions:
            bodies.append(self.inclusions[name].superconcept)
        bodies += [a.given for a in self.probabilistic_inclusions.get(name, ()) if not a.is_prior]
        for body in bodies:
            conjuncts = body.operands if isinstance(body, And) else (body,)
            parents |= {c.name for c in conjuncts if isinstance(c, ConceptName)}
        return parents

    def concepts_under(self, root: str) -> tuple[str, ...]:
        """``root`` and every concept told to be under it, in declaration order."""
        return tuple(c for c in self.concepts if c == root or root in self.told_superconcepts(c))


def _grounding_meaning(axiom: Axiom) -> tuple[object, ...]:
    """A grounding declaration without the order of its lists (RDF keeps none)."""
    match axiom:
        case LabelDeclaration(kind=kind, names=names):
            return ("labels", kind, frozenset(names))
        case DetectionRule(label=label, sets_false=sets_false, keeps=keeps):
            listed = None if sets_false is None else frozenset(sets_false)
            return ("negatives", label, listed, frozenset(keeps))
    return ("axiom", axiom)
