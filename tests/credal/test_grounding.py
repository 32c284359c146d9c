"""Grounding an ontology over a place and its objects (credal.grounding).

Oracles: a tiny ontology grounded by hand, node by node; closed forms on a polytree; a
brute-force enumeration of the interpretations of a two-individual domain straight from
the DL semantics (no grounding code involved); and the unlifted, unsimplified network
as the reference for the lifted and simplified ones.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from credal.grounding import (
    Fixed,
    Grounder,
    GroundingError,
    GroundingOptions,
    UnknownObjectError,
    ground,
    leaf_labels,
)
from credal.inference import L2U, Exact
from credal.network import CredalNetwork, Kind
from credal.objects import ObjectEvidence
from ontology import DEFAULT_ONTOLOGY_PATH, Ontology, default_ontology, parse
from ontology.errors import OntologyError
from ontology.syntax import (
    And,
    Bottom,
    ConceptName,
    Exists,
    Forall,
    Not,
    Or,
    Top,
)
from tests.support.small_ontologies import GATES, LAMP


def structure(network: CredalNetwork) -> list[tuple]:
    """Everything that defines a network, by node names (comparable across groundings)."""
    names = network.names()
    return [
        (
            node.name,
            node.kind,
            tuple((names[p.node], p.multiplicity, p.fanout) for p in node.parents),
            None if node.lower is None else tuple(zip(node.lower, node.upper, strict=True)),
        )
        for node in network.nodes
    ]


def l2u_intervals(grounding) -> dict[str, tuple[float, float]]:
    result = L2U(grounding.network, tolerance=1e-13).query(grounding.evidence)
    assert result.converged
    return grounding.intervals(result)


def assert_close(a: dict, b: dict, tolerance: float) -> None:
    assert a.keys() == b.keys()
    for concept in a:
        assert a[concept] == pytest.approx(b[concept], abs=tolerance), concept


# ---------------------------------------------------------------------------
# The tiny ontology, by hand
# ---------------------------------------------------------------------------


def test_lamp_grounding_plain_node_by_node():
    grounding = ground(parse(LAMP), {"Lamp": 1}, lift=False, simplify=False)
    cpt, gate = Kind.CPT, Kind.AND
    assert structure(grounding.network) == [
        ("Environment(x)", cpt, (), ((0.3, 0.6),)),
        ("contains(x,x)", cpt, (), ((0.1, 0.5),)),
        ("Object(x)", cpt, (), ((0.4, 0.7),)),
        ("Lamp(x)", cpt, (("Object(x)", 1, 1),), ((0.0, 0.0), (0.2, 0.9))),
        ("[contains(x,x) and Lamp(x)]", gate,
         (("contains(x,x)", 1, 1), ("Lamp(x)", 1, 1)), None),
        ("contains(x,o1)", cpt, (), ((0.1, 0.5),)),
        ("Object(o1)", cpt, (), ((0.4, 0.7),)),
        ("Lamp(o1)", cpt, (("Object(o1)", 1, 1),), ((0.0, 0.0), (0.2, 0.9))),
        ("[contains(x,o1) and Lamp(o1)]", gate,
         (("contains(x,o1)", 1, 1), ("Lamp(o1)", 1, 1)), None),
        ("[some contains.Lamp](x)", Kind.OR,
         (("[contains(x,x) and Lamp(x)]", 1, 1), ("[contains(x,o1) and Lamp(o1)]", 1, 1)),
         None),
        ("Bright(x)", gate,
         (("Environment(x)", 1, 1), ("[some contains.Lamp](x)", 1, 1)), None),
    ]
    names = grounding.network.names()
    assert {names[i]: v for i, v in grounding.evidence.hard.items()} == {
        "Environment(x)": 1,
        "Lamp(o1)": 1,
    }
    assert grounding.queries == {"Environment": 0, "Bright": 10}


def test_lamp_grounding_simplified_node_by_node():
    """Environment(x)=1 and Lamp(o1)=1 are absorbed; Object(o1) and the observed nodes no
    longer touch the query and are dropped."""
    grounding = ground(parse(LAMP), {"Lamp": 1}, lift=False)
    assert structure(grounding.network) == [
        ("contains(x,x)", Kind.CPT, (), ((0.1, 0.5),)),
        ("Object(x)", Kind.CPT, (), ((0.4, 0.7),)),
        ("Lamp(x)", Kind.CPT, (("Object(x)", 1, 1),), ((0.0, 0.0), (0.2, 0.9))),
        ("[contains(x,x) and Lamp(x)]", Kind.AND,
         (("contains(x,x)", 1, 1), ("Lamp(x)", 1, 1)), None),
        ("contains(x,o1)", Kind.CPT, (), ((0.1, 0.5),)),
        ("[some contains.Lamp](x)", Kind.OR,  # Bright(x) = Environment(x) ⊓ this = this
         (("[contains(x,x) and Lamp(x)]", 1, 1), ("contains(x,o1)", 1, 1)), None),
    ]
    assert grounding.queries == {"Environment": Fixed(True), "Bright": 5}
    assert not grounding.evidence.hard and not grounding.evidence.soft


@pytest.mark.parametrize("simplify", [False, True])
@pytest.mark.parametrize("engine", [L2U, Exact])
def test_lamp_bounds_match_closed_form(simplify, engine):
    """A polytree: P(Bright) = 1 - (1 - c·o·l)(1 - c'), increasing in every parameter,
    so its bounds sit at the interval ends (L2U is exact here too)."""
    grounding = ground(parse(LAMP), {"Lamp": 1}, lift=False, simplify=simplify)
    result = engine(grounding.network).query(grounding.evidence)
    bounds = grounding.intervals(result)
    lower = 1 - (1 - 0.1 * 0.4 * 0.2) * (1 - 0.1)
    upper = 1 - (1 - 0.5 * 0.7 * 0.9) * (1 - 0.5)
    assert bounds["Bright"] == pytest.approx((lower, upper), abs=1e-12)
    assert bounds["Environment"] == pytest.approx((1.0, 1.0))


# ---------------------------------------------------------------------------
# Gates against the DL semantics, by enumerating interpretations
# ---------------------------------------------------------------------------


def _holds(ontology, individuals, world, concept, a) -> bool:
    """Whether individual ``a`` is in the extension of ``concept`` in interpretation ``world``."""

    def holds(c, b):
        return _holds(ontology, individuals, world, c, b)

    match concept:
        case Top():
            return True
        case Bottom():
            return False
        case ConceptName(name=name) if name in ontology.definitions:
            return holds(ontology.definitions[name].body, a)
        case ConceptName(name=name):
            return world[(name, a)]
        case And(operands=ops):
            return all(holds(op, a) for op in ops)
        case Or(operands=ops):
            return any(holds(op, a) for op in ops)
        case Not(operand=op):
            return not holds(op, a)
        case Exists(role=r, filler=f):
            return any(world[(r, a, b)] and holds(f, b) for b in individuals if b != a)
        case Forall(role=r, filler=f):
            return all(not world[(r, a, b)] or holds(f, b) for b in individuals if b != a)
    raise AssertionError(concept)


def semantic_probability(ontology, individuals, query, hard, soft) -> float:
    """P(query(x) | evidence) summed over every interpretation of the finite domain.

    Random atoms are the undefined concepts per individual and the roles per ordered pair
    of distinct individuals (no self pairs); a concept included in A is false wherever A
    is false (the DL reading of ⊑).
    """
    undefined = [c for c in ontology.concepts if c not in ontology.definitions]
    atoms = [(c, a) for c in undefined for a in individuals]
    pairs = list(itertools.permutations(individuals, 2))
    atoms += [(r, a, b) for r in ontology.roles for a, b in pairs]
    numerator = denominator = 0.0
    for values in itertools.product((False, True), repeat=len(atoms)):
        world = dict(zip(atoms, values, strict=True))

        def holds(concept, a, world=world):
            return _holds(ontology, individuals, world, concept, a)

        weight = 1.0
        for atom, value in world.items():
            if len(atom) == 3:
                p = ontology.role_intervals[atom[0]].lower
            elif atom[0] in ontology.inclusions:
                above = holds(ontology.inclusions[atom[0]].superconcept, atom[1])
                (assessment,) = ontology.probabilistic_inclusions[atom[0]]
                p = assessment.interval.lower if above else 0.0
            else:
                p = ontology.prior(atom[0]).lower
            weight *= p if value else 1 - p
        for (name, a), value in hard.items():
            weight *= holds(ConceptName(name), a) == value
        for (name, a), ratio in soft.items():
            weight *= ratio if holds(ConceptName(name), a) else 1.0
        denominator += weight
        numerator += weight * holds(ConceptName(query), "x")
    return numerator / denominator


@pytest.mark.parametrize(
    ("objects", "hard", "soft"),
    [
        ({"Lamp": 1}, {("Lamp", "o1"): 1, ("Bulb", "o1"): 0}, {}),
        ({"Bulb": 1}, {("Lamp", "o1"): 0, ("Bulb", "o1"): 1}, {}),
        ([ObjectEvidence("Bulb", (3.0, 3.0))], {("Lamp", "o1"): 0}, {("Bulb", "o1"): 3.0}),
    ],
)
def test_gates_match_semantics_under_the_exact_engine(objects, hard, soft):
    """Without self pairs (an option) the simplified grounding fits the exact engine."""
    ontology = parse(GATES)
    hard = {("Environment", "x"): 1, **hard}
    options = GroundingOptions(self_pairs=False)
    grounding = ground(ontology, objects, options, lift=False)
    bounds = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
    for concept in ("Cosy", "Bare", "Odd"):
        expected = semantic_probability(ontology, ("x", "o1"), concept, hard, soft)
        assert 0 < expected < 1
        assert bounds[concept] == pytest.approx((expected, expected), abs=1e-12)


def test_constant_place_concepts_are_fixed_when_simplified():
    ontology = parse(GATES + "concept Never\nNever equiv Environment and bottom\n")
    grounding = ground(ontology, {"Lamp": 1})
    assert grounding.queries["Never"] == Fixed(False)
    assert grounding.queries["Environment"] == Fixed(True)


# ---------------------------------------------------------------------------
# Lifting and simplification do not change L2U's answer
# ---------------------------------------------------------------------------

MIXES = [
    {"Chair": 3, "Table": 2, "Monitor": 1, "Cabinet": 1, "Door": 1},
    {"Door": 2, "Sign": 3, "Extinguisher": 1, "Switchbox": 1, "Board": 2},
    {"Table": 3, "Chair": 3},
    [ObjectEvidence("Chair", (2.0, 5.0))] * 2
    + [ObjectEvidence("Chair"), ObjectEvidence("Sign", (0.5, 4.0))],
]


@pytest.mark.parametrize("objects", MIXES)
def test_lifted_l2u_equals_unlifted_l2u(objects):
    ontology = default_ontology()
    lifted = ground(ontology, objects)
    plain = ground(ontology, objects, lift=False)
    assert lifted.network.is_lifted or len(lifted.classes) == len(plain.classes)
    assert len(lifted.network) < len(plain.network)
    assert_close(l2u_intervals(lifted), l2u_intervals(plain), 1e-8)


@pytest.mark.parametrize("self_pairs", [True, False])
def test_lifting_with_anonymous_objects(self_pairs):
    """Unseen objects have free labels: the only classes with "other member" pairs."""
    options = GroundingOptions(anonymous_objects=3, self_pairs=self_pairs)
    objects = {"Chair": 2, "Table": 1}
    lifted = ground(default_ontology(), objects, options)
    plain = ground(default_ontology(), objects, options, lift=False)
    assert [c.label for c in plain.classes] == ["Chair", "Chair", "Table", None, None, None]
    names = lifted.network.names()
    assert ("near(o3,o3)" in names) == self_pairs and "near(o3,o3')" in names
    assert_close(l2u_intervals(lifted), l2u_intervals(plain), 1e-8)


@pytest.mark.parametrize("objects", MIXES[:2])
def test_simplification_does_not_change_l2u(objects):
    ontology = default_ontology()
    simplified = ground(ontology, objects)
    plain = ground(ontology, objects, simplify=False)
    assert len(simplified.network) < len(plain.network)
    assert_close(l2u_intervals(simplified), l2u_intervals(plain), 1e-8)


def test_lifted_network_size_does_not_grow_with_counts():
    """Classes: o1 the chairs, o2 the tables, o3 the anonymous objects (sorted)."""
    grounder = Grounder(default_ontology(), GroundingOptions(anonymous_objects=30))
    few = grounder.ground({"Chair": 2, "Table": 3})
    many = grounder.ground({"Chair": 1000, "Table": 400})
    assert few.network.names() == many.network.names()
    counts = {
        (node.name, many.network.names()[p.node]): (p.multiplicity, p.fanout)
        for node in many.network.nodes
        for p in node.parents
    }
    # x reads contains(x, chair) for each of the 1000 chairs
    assert counts[("[some contains.Chair](x)", "contains(x,o1)")] == (1000, 1)
    # a table is near each chair; Chair(chair) is observed, so the pair is the role itself
    assert counts[("[some near.Chair](o2)", "near(o2,o1)")] == (1000, 1)
    # Chair(anonymous) feeds the ∃near.Chair of every one of the 400 tables
    assert counts[("[near(o2,o3) and Chair(o3)]", "Chair(o3)")] == (1, 400)
    # the other 29 anonymous objects of an anonymous one, and its self pair
    assert counts[("[near(o3,o3') and Chair(o3')]", "Chair(o3)")] == (1, 29)
    assert counts[("[some near.Chair](o3)", "[near(o3,o3') and Chair(o3')]")] == (29, 1)
    assert counts[("[some near.Chair](o3)", "[near(o3,o3) and Chair(o3)]")] == (1, 1)


def test_template_is_reused_and_instantiates_like_a_fresh_compile():
    grounder = Grounder(default_ontology())
    first = grounder.classes({"Chair": 2, "Sign": 1})
    second = grounder.classes({"Chair": 7, "Sign": 1})
    assert grounder.template(first) is grounder.template(second)
    reused = grounder.template(first).instantiate(second)
    fresh = Grounder(default_ontology()).ground({"Chair": 7, "Sign": 1})
    assert structure(reused.network) == structure(fresh.network)
    assert reused.evidence == fresh.evidence


def test_soft_likelihoods_are_swapped_without_recompiling():
    grounder = Grounder(default_ontology())
    weak = grounder.ground([ObjectEvidence("Door", (1.5, 2.0))])
    strong = grounder.ground([ObjectEvidence("Door", (1e9, 1e9))])
    sure = grounder.ground({"Door": 1})
    assert structure(weak.network) == structure(strong.network)
    weak_b, strong_b, sure_b = map(l2u_intervals, (weak, strong, sure))
    assert_close(strong_b, sure_b, 1e-6)  # a near-certain soft detection is a hard one
    # a doubtful door moves Hallway's upper bound less than a sure one
    none = l2u_intervals(grounder.ground({}))
    assert none["Hallway"][1] < weak_b["Hallway"][1] < sure_b["Hallway"][1]


# ---------------------------------------------------------------------------
# Options, types, errors
# ---------------------------------------------------------------------------


def test_default_label_set_is_the_leaves_under_object():
    assert leaf_labels(default_ontology(), "Object") == (
        "Table", "Chair", "Cabinet", "Monitor", "Printer",
        "Sign", "Extinguisher", "Switchbox", "Board", "Door",
    )


def observed_labels(ontology: Ontology, objects) -> dict[str, int]:
    """The hard evidence on the labels of o1, by label."""
    grounding = ground(ontology, objects, lift=False, simplify=False)
    names = {grounding.network.nodes[i].name: v for i, v in grounding.evidence.hard.items()}
    return {name[: -len("(o1)")]: v for name, v in names.items() if name.endswith("(o1)")}


def indoor_with(rules: str) -> Ontology:
    """The bundled ontology with ``rules`` in place of its own detection rule."""
    own = "detection sets false other labels\n"
    text = Path(DEFAULT_ONTOLOGY_PATH).read_text(encoding="utf-8")
    assert text.count(own) == 1
    return parse(text.replace(own, rules))


def test_a_detection_sets_every_other_label_false_by_default():
    labels = leaf_labels(default_ontology(), "Object")
    seen = observed_labels(default_ontology(), {"Chair": 1})
    assert seen == {label: int(label == "Chair") for label in labels}
    assert observed_labels(indoor_with(""), {"Chair": 1}) == seen  # the undeclared default


def test_which_labels_a_detection_sets_false_is_the_ontologys_declaration():
    paper = observed_labels(indoor_with("detection sets false other labels except Board\n"),
                            {"Chair": 1})
    assert "Board" not in paper and paper["Table"] == 0 and paper["Chair"] == 1
    assert len(paper) == len(leaf_labels(default_ontology(), "Object")) - 1
    only = observed_labels(indoor_with("detection sets false other labels\n"
                                       "detection of Chair sets false Table\n"), {"Chair": 1})
    assert only == {"Chair": 1, "Table": 0}
    none = observed_labels(indoor_with("detection sets false nothing\n"), {"Chair": 1})
    assert none == {"Chair": 1}
    # sparing Board leaves Classroom (which wants a board) more likely
    objects = {"Chair": 2, "Table": 1}
    default = l2u_intervals(ground(default_ontology(), objects))
    spared = l2u_intervals(ground(
        indoor_with("detection sets false other labels except Board\n"), objects))
    assert spared["Classroom"][1] > default["Classroom"][1] + 0.05


def test_types_restrict_the_concepts_of_each_individual():
    ontology = parse(LAMP + "type place: Environment, Bright\ntype thing: Object, Lamp\n")
    options = GroundingOptions(place_type="place", object_type="thing")
    grounding = ground(ontology, {"Lamp": 1}, options, lift=False)
    # x is no lamp: Bright(x) reduces to contains(x, o1), read by a one-input OR
    assert [n.name for n in grounding.network.nodes] == [
        "contains(x,o1)", "[some contains.Lamp](x)"
    ]
    bounds = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
    assert bounds["Bright"] == pytest.approx((0.1, 0.5))


def test_observed_contains_is_an_option():
    ontology = parse(LAMP)
    options = GroundingOptions(observe_contains=True)
    for simplify in (True, False):
        grounding = ground(ontology, {"Lamp": 1}, options, lift=False, simplify=simplify)
        bounds = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
        assert bounds["Bright"] == pytest.approx((1.0, 1.0))  # x surely contains a lamp


def test_unknown_object_names_the_label_and_lists_the_known_ones():
    with pytest.raises(UnknownObjectError) as caught:
        ground(default_ontology(), {"Chair": 1, "Sofa": 2})
    assert caught.value.label == "Sofa"
    assert "Chair" in caught.value.known and "Door" in caught.value.known
    assert "'Sofa'" in str(caught.value) and "Switchbox" in str(caught.value)
    with pytest.raises(UnknownObjectError, match="'Desk'"):  # a concept, but no label
        ground(default_ontology(), [ObjectEvidence("Desk")])


@pytest.mark.parametrize(
    ("objects", "message"),
    [
        ({"Chair": -1}, "must be an integer >= 0"),
        ({"Chair": 1.5}, "must be an integer"),
        ({"Chair": True}, "must be an integer"),
        ([ObjectEvidence("Chair", (2.0, 1.0))], "likelihood ratio"),
        ([ObjectEvidence("Chair", (0.0, math.inf))], "likelihood ratio"),
        ([ObjectEvidence("Chair", (1.0,))], "pair"),
        (["Chair"], "expected ObjectEvidence"),
    ],
)
def test_malformed_objects_are_refused(objects, message):
    with pytest.raises(GroundingError, match=message):
        ground(default_ontology(), objects)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (GroundingOptions(place_root="Kitchen"), "place_root 'Kitchen'"),
        (GroundingOptions(object_root="Thing"), "object_root 'Thing'"),
        (GroundingOptions(labels=("Chair", "Sofa")), "Sofa"),
        (GroundingOptions(place_type="place"), "not a declared type"),
        (GroundingOptions(observe_contains=True, contains_role="holds"), "holds"),
    ],
)
def test_bad_options_are_refused(options, message):
    with pytest.raises(GroundingError, match=message):
        ground(default_ontology(), {"Chair": 1}, options)


def test_impossible_evidence_is_refused_with_its_node():
    ontology = parse(LAMP + "type place: Environment, Bright\ntype thing: Object\n")
    options = GroundingOptions(place_type="place", object_type="thing", labels=("Lamp",))
    with pytest.raises(GroundingError, match=r"Lamp\(o1\)=1 is impossible"):
        ground(ontology, {"Lamp": 1}, options)


def test_cyclic_or_invalid_ontologies_never_reach_grounding():
    cyclic = LAMP + "concept Loop\nLoop equiv Object and some contains.Loop\n"
    with pytest.raises(OntologyError, match="Loop"):
        parse(cyclic)
    with pytest.raises(OntologyError):
        parse(LAMP.replace("[0.4, 0.7]", "[0.7, 0.4]"))
    with pytest.raises(TypeError, match="validated Ontology"):
        ground(parse(LAMP).axioms, {"Lamp": 1})


def test_two_lamps_polytree_l2u_equals_exact_equals_closed_form():
    grounding = ground(parse(LAMP), {"Lamp": 2}, lift=False)
    exact = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
    lifted = l2u_intervals(ground(parse(LAMP), {"Lamp": 2}))
    closed = (1 - (1 - 0.1 * 0.4 * 0.2) * 0.9**2, 1 - (1 - 0.5 * 0.7 * 0.9) * 0.5**2)
    assert exact["Bright"] == pytest.approx(closed, abs=1e-12)
    assert lifted["Bright"] == pytest.approx(closed, abs=1e-12)


# GATES' primitives and role, and one place concept with two restrictions on one role.
STRICT = (GATES.split("Lit equiv")[0].replace("Lit, Cosy, Bare, Odd", "Strict")
          + "Strict equiv Environment and only r.Bulb and only r.(Lamp or not Object)\n")


def test_two_restrictions_only_on_one_role_share_its_negation():
    """``only r.A and only r.B`` negates r(x, o1) once for both (two nodes of one name
    would be refused by the network), and still means what the DL semantics says."""
    ontology = parse(STRICT)
    objects = [ObjectEvidence("Bulb", (3.0, 3.0))]
    hard, soft = {("Environment", "x"): 1, ("Lamp", "o1"): 0}, {("Bulb", "o1"): 3.0}
    grounding = ground(ontology, objects, GroundingOptions(self_pairs=False), lift=False)
    bounds = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
    expected = semantic_probability(ontology, ("x", "o1"), "Strict", hard, soft)
    assert 0 < expected < 1
    assert bounds["Strict"] == pytest.approx((expected, expected), abs=1e-12)
