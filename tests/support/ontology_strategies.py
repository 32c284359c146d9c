"""Hypothesis strategies for random *valid* CRALC ontologies.

The concepts are drawn in a random order that doubles as a topological order: the axioms
of a concept only use concepts drawn before it, so every generated ontology is acyclic.
Each concept gets one of the four shapes validation allows (prior; inclusion with an
optional matching conditional; conditionals on D and optionally on not D; definition),
expressions use every constructor, and intervals include floats that print awkwardly
(0.1 + 0.2, subnormals, 1 - 2**-53) so that text and OWL round trips are really tested.
Some declare grounding roots and a default rule of negative labels (declarations that hold
whatever the hierarchy is).
"""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import strategies as st

from ontology.model import Ontology
from ontology.printer import is_name
from ontology.syntax import (
    And,
    Axiom,
    Bottom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    DetectionRule,
    Exists,
    Forall,
    Inclusion,
    Interval,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    RootDeclaration,
    Top,
    TypeDeclaration,
)

AWKWARD_FLOATS = (0.0, 1.0, 0.1 + 0.2, 1 / 3, 2 / 3, 5e-324, 1e-300, 1 - 2**-53, 0.5, 1e-05)

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,9}", fullmatch=True).filter(is_name)
probabilities = st.one_of(
    st.sampled_from(AWKWARD_FLOATS), st.floats(min_value=0.0, max_value=1.0)
)


@st.composite
def intervals(draw: st.DrawFn) -> Interval:
    lower, upper = sorted([draw(probabilities), draw(probabilities)])
    return Interval(lower, upper)


def concepts(concept_names: Sequence[str], role_names: Sequence[str],
             max_depth: int = 3) -> st.SearchStrategy[Concept]:
    """Concept expressions over the given names, nested at most ``max_depth`` deep."""
    atoms = [st.builds(Top), st.builds(Bottom)]
    if concept_names:
        atoms.append(st.sampled_from(list(concept_names)).map(ConceptName))
    atom = st.one_of(atoms)
    if max_depth == 0:
        return atom
    inner = concepts(concept_names, role_names, max_depth - 1)
    operands = st.lists(inner, min_size=2, max_size=3).map(tuple)
    options = [atom, operands.map(And), operands.map(Or), inner.map(Not)]
    if role_names:
        role = st.sampled_from(list(role_names))
        options += [st.builds(Exists, role, inner), st.builds(Forall, role, inner)]
    return st.one_of(options)


@st.composite
def _concept_axioms(draw: st.DrawFn, name: str, earlier: Sequence[str],
                    role_names: Sequence[str]) -> list[Axiom]:
    """The axioms describing one concept, in one of the four allowed shapes."""
    expression = concepts(earlier, role_names, max_depth=draw(st.integers(0, 3)))
    shape = draw(st.sampled_from(["prior", "inclusion", "conditional", "definition"]))
    if shape == "prior":
        return [ProbabilisticInclusion(name, Top(), draw(intervals()))]
    if shape == "definition":
        return [Definition(name, draw(expression))]
    if shape == "inclusion":
        superconcept = draw(expression)
        axioms: list[Axiom] = [Inclusion(name, superconcept)]
        if draw(st.booleans()):
            axioms.append(ProbabilisticInclusion(name, superconcept, draw(intervals())))
        return axioms
    condition = draw(expression.filter(lambda c: not isinstance(c, Top)))
    axioms = [ProbabilisticInclusion(name, condition, draw(intervals()))]
    if draw(st.booleans()):
        axioms.append(ProbabilisticInclusion(name, Not(condition), draw(intervals())))
    return axioms


@st.composite
def _split(draw: st.DrawFn, items: Sequence[str]) -> list[tuple[str, ...]]:
    """``items`` cut into consecutive non-empty groups (several declarations of one kind);
    no group at all when ``items`` is empty."""
    cuts = sorted(draw(st.sets(st.integers(1, max(1, len(items) - 1)), max_size=2)))
    bounds = [0, *(c for c in cuts if c < len(items)), len(items)]
    return [tuple(items[a:b]) for a, b in zip(bounds, bounds[1:], strict=False) if a < b]


@st.composite
def ontologies(draw: st.DrawFn, max_concepts: int = 8, max_roles: int = 3) -> Ontology:
    """A random valid ontology with 1..max_concepts concepts and 0..max_roles roles."""
    vocabulary = draw(st.lists(names, min_size=1, max_size=max_concepts + max_roles, unique=True))
    role_count = draw(st.integers(0, min(max_roles, len(vocabulary) - 1)))
    role_names = vocabulary[:role_count]
    concept_names = vocabulary[role_count:][:max_concepts]

    axioms: list[Axiom] = []
    for index, name in enumerate(concept_names):
        axioms += draw(_concept_axioms(name, concept_names[:index], role_names))
    axioms += [RoleAssessment(role, draw(intervals())) for role in role_names]
    type_names = draw(st.lists(names, max_size=2, unique=True))
    axioms += [
        TypeDeclaration(t, tuple(draw(st.lists(st.sampled_from(concept_names), min_size=1,
                                               max_size=4, unique=True))))
        for t in type_names
    ]
    if len(concept_names) >= 2 and draw(st.booleans()):
        place, thing = draw(st.permutations(concept_names))[:2]
        axioms += [RootDeclaration("place", place), RootDeclaration("object", thing)]
    if draw(st.booleans()):
        axioms.append(DetectionRule(None, draw(st.sampled_from([None, ()]))))
    axioms += [ConceptDeclaration(group) for group in draw(_split(concept_names))]
    axioms += [RoleDeclaration(group) for group in draw(_split(role_names))]
    iri = draw(st.none() | st.sampled_from(["https://example.org/test#", "urn:x-test:onto#"]))
    return Ontology(tuple(draw(st.permutations(axioms))), iri)
