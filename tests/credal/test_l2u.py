"""L2U against the exact vertex oracle: equal on polytrees, convergent on small loopy nets."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from credal.inference import L2U, Exact, ImpossibleEvidenceError, InferenceError, infer, kernels
from credal.inference.dispatch import exact_is_cheap
from credal.network import CredalNetwork, Evidence, Kind, NetworkError, Parent
from tests.support.credal_random import random_evidence, random_loopy, random_polytree


def assert_bounds_equal(got, want, tol: float = 1e-9) -> None:
    np.testing.assert_allclose(got.lower, want.lower, atol=tol, rtol=0)
    np.testing.assert_allclose(got.upper, want.upper, atol=tol, rtol=0)


def exact_or_none(network: CredalNetwork, evidence: Evidence):
    """The exact answer, or None when it is too costly or the evidence is impossible."""
    if not exact_is_cheap(network, evidence):
        return None
    try:
        return Exact(network).query(evidence)
    except ImpossibleEvidenceError:
        return None


def test_two_node_chain_with_zero_row_matches_hand_computation() -> None:
    # A -> B, P(A) ∈ [0.2, 0.8], P(B|A) ∈ [0.2, 0.8], P(B|¬A) = 0, observed B = 0.
    network = CredalNetwork()
    a = network.add_cpt("A", [], [0.2], [0.8])
    network.add_cpt("B", [a], [0.0, 0.2], [0.0, 0.8])
    # P(A | B=0) = P(A)(1-p) / (P(A)(1-p) + 1 - P(A)): lowest at P(A)=0.2, p=0.8.
    lowest = (0.2 * 0.2) / (0.2 * 0.2 + 0.8)
    highest = (0.8 * 0.8) / (0.8 * 0.8 + 0.2)
    assert lowest == pytest.approx(0.0476, abs=1e-4)
    assert highest == pytest.approx(0.7619, abs=1e-4)
    for result in (
        L2U(network).query(Evidence({"B": 0})),
        Exact(network).query(Evidence({"B": 0})),
    ):
        assert result["A"] == pytest.approx((lowest, highest), abs=1e-12)
        assert result["B"] == (0.0, 0.0)


def test_child_evidence_keeps_the_upper_bound_that_pyagrum_loses() -> None:
    # P(A) ∈ [0.3, 0.6], P(B|A) ∈ [0.7, 0.9], P(B|¬A) ∈ [0.1, 0.4], observed B = 1.
    network = CredalNetwork()
    a = network.add_cpt("A", [], [0.3], [0.6])
    network.add_cpt("B", [a], [0.1, 0.7], [0.4, 0.9])
    result = L2U(network).query(Evidence({"B": 1}))
    upper = 0.6 * 0.9 / (0.6 * 0.9 + 0.4 * 0.1)
    lower = 0.3 * 0.7 / (0.3 * 0.7 + 0.7 * 0.4)
    assert result["A"] == pytest.approx((lower, upper), abs=1e-12)


@pytest.mark.parametrize("gate_share", [0.0, 0.5])
def test_l2u_is_exact_on_random_polytrees(gate_share: float) -> None:
    rng = np.random.default_rng(7 + int(10 * gate_share))
    checked = 0
    while checked < 120:
        network = random_polytree(rng, int(rng.integers(2, 8)), 3, gate_share)
        evidence = random_evidence(rng, network, int(rng.integers(0, 3)), int(rng.integers(0, 3)))
        exact = exact_or_none(network, evidence)
        if exact is None:
            continue
        result = L2U(network).query(evidence)
        assert result.converged
        assert_bounds_equal(result, exact)
        checked += 1


def test_no_evidence_is_one_forward_pass_and_exact_on_polytrees() -> None:
    rng = np.random.default_rng(3)
    for _ in range(30):
        network = random_polytree(rng, 6, 3, 0.3)
        result = L2U(network).query()
        assert (result.sweeps, result.converged, result.change) == (1, True, 0.0)
        assert_bounds_equal(result, Exact(network).query())


@pytest.mark.parametrize("parents", [5, 7, 11])
def test_many_parents_take_the_transform_path_and_stay_exact(parents: int) -> None:
    # Root parents beyond the dense kernel (11 is the largest in the UAI benchmarks), a
    # few of them imprecise, and one child with a few free rows.
    rng = np.random.default_rng(parents)
    for _ in range(2):
        network = CredalNetwork()
        roots = []
        for i in range(parents):
            low, high = sorted(rng.random(2))
            roots.append(network.add_cpt(f"R{i}", [], [low], [high if i < 3 else low]))
        low = rng.random(2**parents)
        high = low.copy()
        free = rng.choice(2**parents, size=3, replace=False)
        high[free] = np.minimum(1.0, low[free] + 0.4)
        network.add_cpt("X", roots, low, high)
        for evidence in (Evidence({"X": 1}), Evidence({"X": 0}, {"R0": (0.5, 2.0)})):
            assert_bounds_equal(L2U(network).query(evidence), Exact(network).query(evidence))


def test_vertex_transform_equals_explicit_vertex_enumeration() -> None:
    rng = np.random.default_rng(8)
    k = 3
    tables = rng.random((4, 2**k))
    lower = rng.random(k)
    upper = np.minimum(1.0, lower + 0.3)
    work = np.zeros((6, 2**k))
    work[:4] = tables
    work[kernels.LOWS, :k] = lower
    work[kernels.HIGHS, :k] = upper
    kernels._transform(work, 4, 2**k, k)
    for vertex, picks in enumerate(itertools.product((0, 1), repeat=k)):
        pi = [upper[i] if pick else lower[i] for i, pick in enumerate(picks)]
        for row in range(4):
            want = sum(
                tables[row, u]
                * np.prod([p if bit else 1 - p for p, bit in zip(pi, bits, strict=True)])
                for u, bits in enumerate(itertools.product((0, 1), repeat=k))
            )
            assert work[row, vertex] == pytest.approx(want, abs=1e-14)


def test_random_small_loopy_networks_converge() -> None:
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 30:
        network = random_loopy(rng, int(rng.integers(4, 8)), 3, 0.3)
        evidence = random_evidence(rng, network, int(rng.integers(0, 3)), int(rng.integers(0, 2)))
        if exact_or_none(network, evidence) is None:
            continue
        checked += 1
        result = L2U(network).query(evidence)
        assert result.converged and result.change < 1e-10
        assert np.all(result.lower <= result.upper + 1e-12)
        assert np.all((result.lower >= 0) & (result.upper <= 1))


def test_sweep_cap_is_reported_as_not_converged() -> None:
    rng = np.random.default_rng(2)
    network = random_loopy(rng, 8, 3)
    evidence = Evidence({len(network) - 1: 1})
    result = L2U(network, max_sweeps=1).query(evidence)
    assert result.sweeps == 1 and not result.converged


def test_repeated_queries_do_not_leak_state() -> None:
    rng = np.random.default_rng(9)
    network = random_loopy(rng, 8, 3)
    engine = L2U(network)
    evidences = [random_evidence(rng, network, 2, 1) for _ in range(4)]
    first = [engine.query(e) for e in evidences]
    for evidence, result in zip(evidences, first, strict=True):
        assert_bounds_equal(L2U(network).query(evidence), result, tol=0)


def test_precise_soft_evidence_equals_an_observed_virtual_child() -> None:
    network = CredalNetwork()
    a = network.add_cpt("A", [], [0.2], [0.7])
    b = network.add_cpt("B", [a], [0.1, 0.6], [0.3, 0.9])
    with_child = CredalNetwork()
    a2 = with_child.add_cpt("A", [], [0.2], [0.7])
    b2 = with_child.add_cpt("B", [a2], [0.1, 0.6], [0.3, 0.9])
    with_child.add_cpt("E", [b2], [0.1, 0.3], [0.1, 0.3])  # likelihood ratio 3
    soft = L2U(network).query(Evidence(soft={b: (3.0, 3.0)}))
    child = L2U(with_child).query(Evidence({"E": 1}))
    np.testing.assert_allclose(soft.lower, child.lower[:2], atol=1e-12)
    np.testing.assert_allclose(soft.upper, child.upper[:2], atol=1e-12)


def test_impossible_evidence_is_an_error_naming_a_node() -> None:
    network = CredalNetwork()
    a = network.add_cpt("A", [], [1.0], [1.0])
    network.add_cpt("B", [a], [0.0, 1.0], [0.0, 1.0])
    with pytest.raises(ImpossibleEvidenceError, match="probability zero"):
        L2U(network).query(Evidence({"B": 0}))
    with pytest.raises(ImpossibleEvidenceError):
        Exact(network).query(Evidence({"B": 0}))


def test_bad_arguments_are_rejected() -> None:
    network = CredalNetwork()
    network.add_cpt("A", [], [0.2], [0.8])
    with pytest.raises(NetworkError, match="does not exist"):
        L2U(network).query(Evidence({5: 1}))
    with pytest.raises(NetworkError, match="'Z', which does not exist"):
        L2U(network).query(Evidence({"Z": 1}))
    with pytest.raises(InferenceError, match="tolerance"):
        L2U(network, tolerance=0)
    with pytest.raises(InferenceError, match="unknown inference engine"):
        infer(network, engine="gibbs")


def test_auto_picks_exact_for_small_networks_and_l2u_otherwise() -> None:
    rng = np.random.default_rng(4)
    small = random_polytree(rng, 5, 2)
    assert infer(small).engine == "exact"
    assert infer(small, engine="l2u").engine == "l2u"
    large = random_loopy(rng, 30, 3)
    result = infer(large, Evidence({0: 1}))
    assert result.engine == "l2u" and result.converged


def union(networks: list[CredalNetwork]) -> tuple[CredalNetwork, list[int]]:
    """The disjoint union of ``networks`` (node names prefixed) and each one's first index."""
    combined = CredalNetwork()
    offsets = []
    for number, network in enumerate(networks):
        offset = len(combined)
        offsets.append(offset)
        for node in network.nodes:
            parents = [
                Parent(p.node + offset, p.multiplicity, p.fanout) for p in node.parents
            ]
            name = f"c{number}.{node.name}"
            if node.kind is Kind.CPT:
                combined.add_cpt(name, parents, node.lower, node.upper)
            else:
                combined.add_gate(name, node.kind, parents)
    return combined, offsets


def test_many_components_side_by_side_stay_exact() -> None:
    # 400 small polytrees side by side, in one engine: each settles after a different
    # number of sweeps, and the engine skips the updates of the settled ones; each
    # component is checked against the exact oracle on its own.
    rng = np.random.default_rng(11)
    parts_, evidences, exacts = [], [], []
    while len(parts_) < 400:
        network = random_polytree(rng, int(rng.integers(3, 7)), 2, 0.3)
        evidence = random_evidence(rng, network, int(rng.integers(0, 3)), 1)
        exact = exact_or_none(network, evidence)
        if exact is not None:
            parts_.append(network)
            evidences.append(evidence)
            exacts.append(exact)
    combined, offsets = union(parts_)
    engine = L2U(combined)
    hard = {i + o: v for e, o in zip(evidences, offsets, strict=True) for i, v in e.hard.items()}
    soft = {i + o: r for e, o in zip(evidences, offsets, strict=True) for i, r in e.soft.items()}
    result = engine.query(Evidence(hard, soft))
    assert result.converged
    for network, offset, exact in zip(parts_, offsets, exacts, strict=True):
        span = slice(offset, offset + len(network))
        np.testing.assert_allclose(result.lower[span], exact.lower, atol=1e-9, rtol=0)
        np.testing.assert_allclose(result.upper[span], exact.upper, atol=1e-9, rtol=0)


def test_long_precise_chain_matches_forward_backward() -> None:
    # A 60-node chain with precise CPTs is a Bayesian network: the marginals given evidence
    # at both ends and in the middle follow from the forward-backward recursion.
    rng = np.random.default_rng(12)
    size = 60
    prior = 0.3
    rows = rng.uniform(0.05, 0.95, size=(size, 2))  # P(X_t=1 | X_{t-1}=0), (... =1)
    network = CredalNetwork()
    network.add_cpt("X0", [], [prior], [prior])
    for t in range(1, size):
        network.add_cpt(f"X{t}", [t - 1], rows[t], rows[t])
    observed = {0: 1, 25: 0, size - 1: 1}
    forward = np.zeros((size, 2))  # P(X_t, evidence up to t), unnormalised
    forward[0] = [0.0, 1.0]  # X0 observed 1
    for t in range(1, size):
        transition = np.array([[1 - rows[t, 0], rows[t, 0]], [1 - rows[t, 1], rows[t, 1]]])
        forward[t] = forward[t - 1] @ transition
        if t in observed:
            forward[t] *= np.eye(2)[observed[t]]
        forward[t] /= forward[t].sum()
    backward = np.ones((size, 2))  # P(evidence after t | X_t)
    for t in range(size - 2, -1, -1):
        transition = np.array(
            [[1 - rows[t + 1, 0], rows[t + 1, 0]], [1 - rows[t + 1, 1], rows[t + 1, 1]]]
        )
        after = backward[t + 1] * (np.eye(2)[observed[t + 1]] if t + 1 in observed else 1)
        backward[t] = transition @ after
        backward[t] /= backward[t].sum()
    posterior = forward * backward
    want = posterior[:, 1] / posterior.sum(axis=1)
    result = L2U(network).query(Evidence(observed))
    assert result.converged
    np.testing.assert_allclose(result.lower, want, atol=1e-9, rtol=0)
    np.testing.assert_allclose(result.upper, want, atol=1e-9, rtol=0)


def test_with_counts_reuses_the_plan_and_equals_a_fresh_compile() -> None:
    rng = np.random.default_rng(14)

    def lifted(copies: int, fanout: int) -> CredalNetwork:
        network = CredalNetwork()
        root = network.add_cpt("R", [], [0.2], [0.6])
        child = network.add_cpt("C", [Parent(root, fanout=fanout)], [0.1, 0.7], [0.3, 0.9])
        gate = network.add_gate("Any", Kind.OR, [Parent(child, copies), root])
        network.add_cpt("Y", [gate], [0.2, 0.6], [0.4, 0.8])
        return network

    engine = L2U(lifted(1, 1))
    for copies, fanout in ((3, 2), (40, 5), (1, 1)):
        network = lifted(copies, fanout)
        evidence = Evidence({"Y": int(rng.integers(2))}, {"C": (0.5, 2.0)})
        assert_bounds_equal(
            engine.with_counts(network).query(evidence), L2U(network).query(evidence), tol=0
        )
    other = lifted(2, 2)
    other.add_cpt("Extra", [], [0.5], [0.5])
    with pytest.raises(InferenceError, match="same nodes"):
        engine.with_counts(other)
