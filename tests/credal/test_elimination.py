"""The exact engine (credal variable elimination) against enumeration of every vertex.

The oracle is ``Exact``: every vertex of the credal set times the full joint, with no
pruning, no reductions and no code shared with the engine under test.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from credal.classify import Classifier
from credal.grounding import GroundingOptions, ground
from credal.inference import Exact, ImpossibleEvidenceError, InferenceError, OutOfTime
from credal.inference.dispatch import exact_is_cheap
from credal.inference.elimination import Elimination
from credal.inference.elimination.budget import now
from credal.inference.elimination.eliminate import eliminate
from credal.inference.elimination.factors import factor, prune
from credal.inference.elimination.monotone import fix_monotone
from credal.inference.elimination.pendants import collapse_pendants
from credal.inference.elimination.problem import Problem, problem
from credal.inference.elimination.search import Vertices, inner_bound
from credal.network import CredalNetwork, Evidence, Kind, Parent
from credal.objects import ObjectEvidence
from ontology import default_ontology, parse
from tests.support.credal_random import random_evidence, random_loopy, random_polytree
from tests.support.small_ontologies import LAMP

TOLERANCE = 1e-8


IMPOSSIBLE = "impossible"


def oracle(network: CredalNetwork, evidence: Evidence):
    """The oracle's result; ``IMPOSSIBLE`` when both engines call the evidence
    impossible; None when the oracle would take too long."""
    if not exact_is_cheap(network, evidence):
        return None
    try:
        want = Exact(network).query(evidence)
    except ImpossibleEvidenceError:
        with pytest.raises(ImpossibleEvidenceError):
            Elimination(network).query(evidence)
        return IMPOSSIBLE
    return want


def problems(network: CredalNetwork, evidence: Evidence):
    """(node, reduced problem) for every node whose value the evidence leaves open."""
    for node in range(len(network)):
        p = problem(network, evidence, node)
        if isinstance(p, Problem):
            yield node, p


def assert_same(got, want) -> None:
    np.testing.assert_allclose(got.lower, want.lower, atol=TOLERANCE)
    np.testing.assert_allclose(got.upper, want.upper, atol=TOLERANCE)


@pytest.mark.parametrize("seed", range(4))
def test_random_loopy_networks_with_gates_and_evidence_equal_enumeration(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    checked = impossible = 0
    while checked < 15:
        network = random_loopy(rng, int(rng.integers(4, 10)), 2,
                               gate_share=float(rng.choice([0.0, 0.3, 0.6])))
        evidence = random_evidence(rng, network, int(rng.integers(0, 3)),
                                   int(rng.integers(0, 3)))
        want = oracle(network, evidence)
        if want is IMPOSSIBLE:
            impossible += 1
        elif want is not None:
            assert_same(Elimination(network).query(evidence), want)
            checked += 1
    assert impossible < 15  # the loop checked real answers, not only refusals


def test_three_parent_rows_and_polytrees_equal_enumeration() -> None:
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 6:
        size = int(rng.integers(4, 8))
        for network in (random_loopy(rng, size, 3, gate_share=0.3),
                        random_polytree(rng, size + 2, 3, gate_share=0.3)):
            evidence = random_evidence(rng, network, 1, 1)
            want = oracle(network, evidence)
            if want not in (None, IMPOSSIBLE):
                assert_same(Elimination(network).query(evidence), want)
                checked += 1


def test_impossible_evidence_under_some_vertex_only_is_refused() -> None:
    """A row [0, 0.5] under observed X=1: the vertex at 0 makes the evidence impossible,
    even in a part of the network that the query does not depend on."""
    network = CredalNetwork()
    network.add_cpt("A", [], [0.3], [0.6])
    network.add_cpt("B", [], [0.0], [0.5])
    with pytest.raises(ImpossibleEvidenceError):
        Exact(network).query(Evidence({"B": 1}))
    with pytest.raises(ImpossibleEvidenceError):
        Elimination(network).bounds(Evidence({"B": 1}), 0)
    network.add_gate("C", Kind.AND, [0, 1])
    with pytest.raises(ImpossibleEvidenceError, match="every distribution"):
        Elimination(network).bounds(Evidence({"C": 1, "A": 0}), 1)


def test_lifted_networks_are_refused() -> None:
    network = CredalNetwork()
    network.add_cpt("A", [], [0.2], [0.4])
    network.add_gate("Any", Kind.OR, [Parent(0, multiplicity=3)])
    with pytest.raises(InferenceError, match="unlifted"):
        Elimination(network).bounds(None, 1)


# ---------------------------------------------------------------------------
# Groundings: copies of one object, deterministic gates, loops through the place
# ---------------------------------------------------------------------------

ROOMS = LAMP + """
concept Bulb, Dim
Bulb sub Object
P(Bulb | Object) in [0.3, 0.6]
Dim equiv Environment and some contains.Bulb and not some contains.Lamp
"""


@pytest.mark.parametrize(
    ("objects", "rules", "options"),
    [
        ({"Lamp": 2}, "", GroundingOptions()),
        ({"Lamp": 3}, "", GroundingOptions(self_pairs=False)),
        ({"Lamp": 1, "Bulb": 2}, "", GroundingOptions(self_pairs=False)),
        ({"Bulb": 2}, "detection sets false nothing\n", GroundingOptions(self_pairs=False)),
        ({"Lamp": 1}, "", GroundingOptions(anonymous_objects=1, self_pairs=False)),
        ([ObjectEvidence("Lamp", (0.5, 3.0))] * 2, "", GroundingOptions(self_pairs=False)),
    ],
)
def test_groundings_with_copies_equal_enumeration(objects, rules, options) -> None:
    grounding = ground(parse(ROOMS + rules), objects, options, lift=False)
    assert len(grounding.network) <= 20  # the oracle's limit
    want = grounding.intervals(Exact(grounding.network).query(grounding.evidence))
    engine = Elimination(grounding.network)
    for concept, target in grounding.queries.items():
        if isinstance(target, int):
            got = engine.bounds(grounding.evidence, target)
            assert got == pytest.approx(want[concept], abs=TOLERANCE)


def test_identical_copies_are_solved_once() -> None:
    """The pendant of every door (its own evidence hanging off one node) is one part."""
    grounding = ground(default_ontology(), {"Door": 3, "Sign": 2, "Extinguisher": 1,
                                            "Switchbox": 1}, lift=False)
    solved: dict = {}
    engine = Elimination(grounding.network, solved=solved)
    engine.bounds(grounding.evidence, grounding.queries["Hallway"])
    pendants = len(solved) - 1
    assert 0 < pendants < 7  # fewer parts than objects: the doors share theirs


# ---------------------------------------------------------------------------
# The steps, each on its own
# ---------------------------------------------------------------------------

def test_pruning_keeps_every_linear_fractional_optimum() -> None:
    """max and min of (m·R1)/(m·R0) over the versions equal those over the pruned ones,
    for random positive R; with the query in the scope, the dominance test too."""
    rng = np.random.default_rng(3)
    for arity in (1, 2, 3, 4):
        tables = rng.random((60, 2**arity)) * (rng.random((60, 2**arity)) > 0.2) + 1e-3
        f = factor(tuple(range(arity)), tables)
        kept = prune(f)
        assert kept.versions < f.versions or arity == 4
        for _ in range(50):
            r1, r0 = rng.random(2**arity), rng.random(2**arity)
            for best in (max, min):
                assert best((kept.tables @ r1) / (kept.tables @ r0)) == pytest.approx(
                    best((tables @ r1) / (tables @ r0)))
        on = np.arange(2**arity) % 2  # the query is the last axis: it varies fastest
        for sense, best in (("lower", min), ("upper", max)):
            dominated = prune(f, arity - 1, sense)
            for _ in range(50):
                r = rng.random(2**arity)
                assert best((dominated.tables @ (r * on)) / (dominated.tables @ r)) == (
                    pytest.approx(best((tables @ (r * on)) / (tables @ r))))


def test_an_all_zero_version_is_impossible_evidence() -> None:
    with pytest.raises(ImpossibleEvidenceError):
        prune(factor((0,), [[0.5, 0.5], [0.0, 0.0]]))


def test_monotone_rows_are_fixed_and_the_bounds_do_not_move() -> None:
    """Random networks: the bounds with rows fixed by the monotonicity claim equal the
    enumeration's; and on the Hallway query most rows are fixed."""
    rng = np.random.default_rng(11)
    fixed_some = 0
    for _ in range(40):
        network = random_loopy(rng, int(rng.integers(4, 9)), 2, gate_share=0.5)
        evidence = random_evidence(rng, network, int(rng.integers(0, 2)), 0)
        want = oracle(network, evidence)
        if want in (None, IMPOSSIBLE):
            continue
        for node, p in problems(network, evidence):
            for sense, expected in (("lower", want.lower[node]), ("upper", want.upper[node])):
                narrowed = fix_monotone(p, sense)
                fixed_some += narrowed.free_parameters() < p.free_parameters()
                assert eliminate(narrowed, sense) == pytest.approx(expected, abs=TOLERANCE)
    assert fixed_some > 20


def test_pendants_become_roots_and_the_bounds_do_not_move() -> None:
    grounding = ground(default_ontology(), {"Door": 1, "Sign": 1}, lift=False)
    engine = Elimination(grounding.network)
    p = problem(grounding.network, grounding.evidence, grounding.queries["Hallway"])
    assert isinstance(p, Problem)
    collapsed = collapse_pendants(p, engine.solve)
    assert len(collapsed.variables()) < len(p.variables())
    assert len(collapsed.likelihoods) < len(p.likelihoods)
    names = {grounding.network.nodes[v].name for v in collapsed.conditionals
             if v < len(grounding.network) and not collapsed.conditionals[v].parents}
    assert "InteriorObject(o1)" in names  # its evidence (labels false) folded into it
    for sense in ("lower", "upper"):
        full = eliminate(fix_monotone(p, sense), sense)
        assert eliminate(fix_monotone(collapsed, sense), sense) == pytest.approx(full, abs=1e-10)


# ---------------------------------------------------------------------------
# The bundled ontology: an independent computation of the reduced problem
# ---------------------------------------------------------------------------

def test_hallway_of_three_doors_is_0663_and_every_remaining_vertex_agrees() -> None:
    """The known figure, checked against enumeration of every vertex left after the
    reductions (pendants and monotone rows, each tested above), evaluated by plain
    variable elimination without sets or pruning."""
    grounding = ground(default_ontology(), {"Door": 3, "Sign": 2, "Extinguisher": 1,
                                            "Switchbox": 1}, lift=False)
    query = grounding.queries["Hallway"]
    engine = Elimination(grounding.network)
    lower, upper = engine.bounds(grounding.evidence, query)
    assert upper == pytest.approx(0.663, abs=5e-4)
    p = problem(grounding.network, grounding.evidence, query)
    assert isinstance(p, Problem)
    collapsed = collapse_pendants(p, engine.solve)
    for sense, bound in (("lower", lower), ("upper", upper)):
        vertices = Vertices(fix_monotone(collapsed, sense))
        assert 0 < len(vertices.parameters) <= 12
        values = [vertices.posterior(choice) for choice in vertices.every()]
        assert (min(values) if sense == "lower" else max(values)) == pytest.approx(bound)


@pytest.mark.slow
def test_inner_bracket_lies_inside_the_exact_bounds_and_finds_them_here() -> None:
    rng = np.random.default_rng(5)
    for _ in range(10):
        network = random_loopy(rng, 7, 2, gate_share=0.3)
        evidence = random_evidence(rng, network, 1, 1)
        want = oracle(network, evidence)
        if want in (None, IMPOSSIBLE):
            continue
        for node, p in problems(network, evidence):
            low = inner_bound(p, "lower", now() + 0.05)
            high = inner_bound(p, "upper", now() + 0.05)
            assert want.lower[node] - 1e-12 <= low <= high <= want.upper[node] + 1e-12


def test_out_of_time_gives_an_inner_bracket() -> None:
    grounding = ground(default_ontology(), {"Door": 3, "Sign": 2, "Extinguisher": 1,
                                            "Switchbox": 1}, lift=False)
    query = grounding.queries["Hallway"]
    lower, upper = Elimination(grounding.network).bounds(grounding.evidence, query)
    engine = Elimination(grounding.network)
    with pytest.raises(OutOfTime):
        engine.bounds(grounding.evidence, query, deadline=now())
    late = engine.inner(grounding.evidence, query, seconds=0.5)
    assert not late.exact
    assert lower - 1e-12 <= late.lower <= late.upper <= upper + 1e-12


@pytest.mark.slow
def test_classify_exact_names_its_engine_and_brackets_past_the_time() -> None:
    objects = {"Door": 2, "Sign": 1, "Extinguisher": 1, "Switchbox": 1}
    exact = Classifier(default_ontology()).classify(objects, engine="exact")
    assert set(exact.sources.values()) == {"exact"} and exact.engine == "exact"
    assert exact.to_json()["Hallway"]["engine"] == "exact"
    late = Classifier(default_ontology()).classify(objects, engine="exact", seconds=1e-6)
    assert late.sources["Hallway"] == "search"
    entry = late.to_json()["Hallway"]
    assert entry["width"] == pytest.approx(entry["upper"] - entry["lower"])
    assert entry["l2u"] == dict(zip(("lower", "upper"), late.l2u["Hallway"], strict=True))
    low, high = exact.intervals["Hallway"]
    assert low - 1e-12 <= entry["lower"] <= entry["upper"] <= high + 1e-12
    auto = Classifier(default_ontology()).classify(objects, engine="auto", seconds=1e-6)
    assert auto.sources["Hallway"] == "l2u" and not auto.l2u


def test_precise_networks_have_point_bounds() -> None:
    network = CredalNetwork()
    network.add_cpt("A", [], [0.3], [0.3])
    network.add_cpt("B", [0], [0.2, 0.9], [0.2, 0.9])
    network.add_gate("C", Kind.OR, [0, 1])
    got = Elimination(network).query(Evidence({"C": 1}))
    joint = {(a, b): (0.3 if a else 0.7) * ((0.9 if a else 0.2) if b else (0.1 if a else 0.8))
             for a, b in itertools.product((0, 1), repeat=2)}
    evidence = sum(p for (a, b), p in joint.items() if a or b)
    assert got["A"] == pytest.approx((0.3 / evidence,) * 2)
