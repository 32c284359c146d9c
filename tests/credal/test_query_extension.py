"""Query concepts grounded over a compiled place (credal.grounding.extension).

Oracles: the grounding compiled anew with the query as a fresh place concept
(``with_query_concepts``, then L2U on its own network), which the extension must equal
within 1e-9 for any ontology, expression and evidence; and, on groundings that are
polytrees (where L2U is exact), enumeration of every vertex of the credal set
(``credal.inference.exact``) on the plain grounding.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from credal.classify import Classifier, classification_cost, classify, with_query_concepts
from credal.grounding import Grounder, GroundingOptions, ground
from credal.grounding.compiler import _Compiler
from credal.grounding.extension import QueryBase
from credal.inference.exact import Exact
from credal.objects import ObjectEvidence
from ontology import default_ontology, parse, parse_concept
from ontology.syntax import And, ConceptName
from tests.support.ontology_strategies import concepts
from tests.support.small_ontologies import GATES, LAMP, NESTED

TOLERANCE = 1e-9
GATES_NAMES = ("Environment", "Object", "Lamp", "Bulb", "Lit", "Cosy", "Bare", "Odd")

evidence = st.lists(
    st.tuples(st.sampled_from(["Lamp", "Bulb"]), st.booleans(), st.integers(1, 3)),
    min_size=0, max_size=3,
).map(lambda classes: [ObjectEvidence(label, (0.5 + k, 2.0 + k) if soft else None)
                       for k, (label, soft, size) in enumerate(classes)
                       for _ in range(size)])


def _compiled_anew(ontology, objects, concept, options=None):  # noqa: ANN001, ANN202
    """The query's bounds from the grounding with the query as a place concept of its own."""
    extended, names = with_query_concepts(ontology, {"q": concept})
    return classify(extended, objects, options).intervals[names["q"]]


@pytest.mark.slow
@settings(max_examples=120, deadline=None)
@given(query=concepts(GATES_NAMES, ("r",), max_depth=3), objects=evidence,
       self_pairs=st.booleans())
def test_extension_equals_the_grounding_compiled_anew(query, objects, self_pairs) -> None:
    ontology = parse(GATES)
    options = GroundingOptions(self_pairs=self_pairs)
    got = Classifier(ontology, options).concepts(objects, {"q": query}).intervals["q"]
    assert got == pytest.approx(_compiled_anew(ontology, objects, query, options),
                                abs=TOLERANCE)


BUNDLED_QUERIES = (
    "Office and some contains.Chair and not some contains.Board",
    "Hallway or not some contains.Door",
    "Room and (some contains.Printer or some contains.Monitor)",
    "only contains.(Chair or Table)",
    "some near.Office",
    "not some contains.Table and some contains.Chair",
    "Classroom and some contains.Board",
    "Environment",
    "bottom or Room",
)
BUNDLED_OBJECTS = (
    {"Chair": 3, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1},
    {"Door": 3, "Sign": 2, "Extinguisher": 1, "Switchbox": 1},
    [ObjectEvidence("Chair", (1.5, 4.0)), ObjectEvidence("Printer", (0.5, 3.0)),
     ObjectEvidence("Door", None), ObjectEvidence("Door", None)],
    {},
)


@pytest.mark.parametrize("objects", BUNDLED_OBJECTS)
def test_extension_equals_compiled_anew_on_the_bundled_ontology(objects) -> None:
    ontology = default_ontology()
    asked = {text: parse_concept(text) for text in BUNDLED_QUERIES}
    got = Classifier(ontology).concepts(objects, asked).intervals
    for text, concept in asked.items():
        assert got[text] == pytest.approx(_compiled_anew(ontology, objects, concept),
                                          abs=TOLERANCE), text


@pytest.mark.parametrize(("objects", "query"), [
    ({"Lamp": 1}, "not some contains.Lamp"),
    ({"Lamp": 2}, "only contains.Lamp"),
    ([ObjectEvidence("Lamp", (0.5, 3.0))], "not Bright"),
    pytest.param([ObjectEvidence("Lamp", (0.2, 0.9)), ObjectEvidence("Lamp", (1.5, 2.0))],
                 "not some contains.Lamp", marks=pytest.mark.slow),  # 16 nodes to enumerate
    ({}, "some contains.Lamp"),
])
def test_extension_equals_enumeration_on_polytrees(objects, query) -> None:
    """LAMP's groundings are polytrees (each pair's role and lamp nodes feed one gate):
    there L2U is exact, and so must the extension be."""
    ontology = parse(LAMP)
    concept = parse_concept(query)
    extended, names = with_query_concepts(ontology, {"q": concept})
    plain = ground(extended, objects, lift=False)
    assert len(plain.network) <= 20  # the oracle's limit
    want = plain.intervals(Exact(plain.network).query(plain.evidence))[names["q"]]
    got = Classifier(ontology).concepts(objects, {"q": concept}).intervals["q"]
    assert got == pytest.approx(want, abs=TOLERANCE)


def test_a_query_adds_only_its_own_nodes_over_one_shared_base() -> None:
    ontology = parse(NESTED)
    grounder = Grounder(ontology)
    classes = grounder.classes({"Lamp": 2, "Desk": 2})
    base = grounder.query_base(classes)
    assert grounder.query_base(grounder.classes({"Lamp": 5, "Desk": 3})) is base
    root = ConceptName("Environment")
    known = grounder.extension(classes, And((root, parse_concept("some contains.Desk"))))
    assert known.nodes == ()  # Room's body: a node of the base, read as it is
    new = grounder.extension(classes, And((root, parse_concept(
        "not some contains.Board and some contains.Lamp"))))
    full = _Compiler(grounder.vocabulary, tuple(c.shape for c in classes), True)
    full.template()
    assert 0 < len(new.nodes) < len(full.nodes) / 4
    assert all(b < len(base.template.nodes) for b in new.boundary)


def test_a_query_reaching_evidence_no_place_concept_needs_is_answered_with_it() -> None:
    """A soft Bulb feeds no place concept of NESTED: the base keeps its part of the
    network (which the classification template prunes), and a query about bulbs reads it."""
    ontology = parse(NESTED.replace("concept Environment", "concept Bulb, Environment")
                     + "Bulb sub Object\nP(Bulb | Object) in [0.1, 0.6]\n")
    objects = [ObjectEvidence("Bulb", (0.3, 5.0)), ObjectEvidence("Desk", None)]
    grounder = Grounder(ontology)
    classes = grounder.classes(objects)
    assert len(QueryBase(grounder.vocabulary, tuple(c.shape for c in classes)
                         ).template.nodes) > len(grounder.template(classes).nodes)
    concept = parse_concept("some contains.Bulb")
    got = Classifier(ontology).concepts(objects, {"q": concept}).intervals["q"]
    assert got == pytest.approx(_compiled_anew(ontology, objects, concept), abs=TOLERANCE)
    unobserved = _compiled_anew(ontology, [ObjectEvidence("Desk", None)], concept)
    assert got != pytest.approx(unobserved, abs=1e-3)  # the bulb's likelihood counts


def test_place_names_and_expressions_together_keep_their_keys() -> None:
    ontology = parse(NESTED)
    objects = {"Lamp": 1, "Desk": 1}
    result = Classifier(ontology).concepts(objects, {
        "office": ConceptName("Office"), "q": parse_concept("Office and not Hall")})
    assert list(result.intervals) == ["office", "q"]
    assert result.intervals["office"] == classify(ontology, objects).intervals["Office"]
    assert result.converged and result.sources == {"office": "l2u", "q": "l2u"}


@pytest.mark.slow
@settings(max_examples=100, deadline=None)
@given(query=concepts(GATES_NAMES, ("r", "s"), max_depth=4), objects=evidence,
       self_pairs=st.booleans())
def test_the_query_bound_is_never_below_what_base_and_extension_build(query, objects,
                                                                        self_pairs) -> None:
    ontology = parse(GATES.replace("role r", "role r, s") + "P(s) in [0.1, 0.9]\n")
    options = GroundingOptions(self_pairs=self_pairs)
    grounder = Grounder(ontology, options)
    classes = grounder.classes(objects)
    shape = tuple(c.shape for c in classes)
    compiler = _Compiler(grounder.vocabulary, shape, True)
    compiler.compile_place()
    fork = compiler.fork()
    asked = And((ConceptName("Environment"), query))
    fork.value(asked, fork.place)
    cost = grounder.cost(classes, (asked,))
    assert cost.nodes >= len(fork.nodes)
    assert len(compiler.nodes) <= grounder.cost(classes).nodes <= cost.nodes
    place_name = (isinstance(query, ConceptName)
                  and query.name in grounder.vocabulary.place_concepts)
    assert classification_cost(ontology, objects, {"q": query}, options) == (
        grounder.cost(classes) if place_name else cost)  # a place name is read off its own


def test_query_bases_are_kept_for_a_bounded_number_of_shapes(monkeypatch) -> None:
    monkeypatch.setattr("credal.grounding.grounder.BASES_KEPT", 2)
    grounder = Grounder(parse(NESTED))
    shapes = [{"Lamp": 1}, {"Desk": 1}, {"Board": 1}]
    bases = [grounder.query_base(grounder.classes(objects)) for objects in shapes]
    assert len(grounder._bases) == 2
    assert grounder.query_base(grounder.classes(shapes[-1])) is bases[-1]
    assert grounder.query_base(grounder.classes(shapes[0])) is not bases[0]  # compiled again
