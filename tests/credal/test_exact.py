"""The exact oracle against independent brute force: itertools over states and vertices."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from credal.inference import Exact, ImpossibleEvidenceError, InferenceError, NetworkTooLargeError
from credal.network import CredalNetwork, Evidence, Kind, Parent
from tests.support.credal_random import random_evidence, random_loopy


def brute_force_posterior(
    network: CredalNetwork, p_one: list[list[float]], evidence: Evidence, ratios: dict
) -> list[float] | None:
    """P(X_i=1 | e) by summing the joint over every state with plain Python loops.

    ``p_one[i][row]`` is P(X_i=1 | row) for CPT nodes; ``ratios`` the chosen soft ratios.
    None when the evidence has probability zero.
    """
    n = len(network)
    total = 0.0
    ones = [0.0] * n
    for state in itertools.product((0, 1), repeat=n):
        weight = 1.0
        for i, node in enumerate(network.nodes):
            values = [state[p] for p in node.parent_indices]
            if node.kind is Kind.CPT:
                row = int("".join(map(str, values)) or "0", 2)
                p = float(p_one[i][row])
                weight *= p if state[i] else 1 - p
            else:
                value = {Kind.AND: all, Kind.OR: any}.get(node.kind, lambda v: not v[0])(values)
                weight *= float(state[i] == int(value))
        for i, v in evidence.hard.items():
            weight *= float(state[i] == v)
        for i, r in ratios.items():  # P(obs | X=1) : P(obs | X=0) = r : 1, r may be ∞
            one, zero = (1.0, 0.0) if r == float("inf") else (r / (1 + r), 1 / (1 + r))
            weight *= one if state[i] else zero
        total += weight
        for i in range(n):
            ones[i] += weight * state[i]
    return [o / total for o in ones] if total > 0 else None


def random_precise(rng: np.random.Generator, size: int) -> CredalNetwork:
    """A loopy network with l == h everywhere (a plain Bayesian network)."""
    imprecise = random_loopy(rng, size, 3, gate_share=0.2)
    precise = CredalNetwork()
    for node in imprecise.nodes:
        if node.kind is Kind.CPT:
            p = rng.uniform(0.05, 0.95, size=node.lower.size)
            precise.add_cpt(node.name, node.parents, p, p)
        else:
            precise.add_gate(node.name, node.kind, node.parents)
    return precise


def test_precise_networks_equal_plain_bayes() -> None:
    rng = np.random.default_rng(1)
    checked = 0
    while checked < 15:
        network = random_precise(rng, int(rng.integers(3, 8)))
        evidence = random_evidence(rng, network, int(rng.integers(0, 3)), 0)
        precise_soft = {int(rng.integers(len(network))): float(rng.uniform(0.2, 4))}
        precise_soft = {i: r for i, r in precise_soft.items() if i not in evidence.hard}
        evidence = Evidence(evidence.hard, {i: (r, r) for i, r in precise_soft.items()})
        p_one = [list(n.lower) if n.kind is Kind.CPT else [] for n in network.nodes]
        want = brute_force_posterior(network, p_one, evidence, precise_soft)
        if want is None:
            continue  # a deterministic gate made the evidence impossible
        result = Exact(network).query(evidence)
        np.testing.assert_allclose(result.lower, want, atol=1e-12)
        np.testing.assert_allclose(result.upper, want, atol=1e-12)
        checked += 1


def test_bounds_are_min_and_max_over_every_vertex() -> None:
    rng = np.random.default_rng(2)
    checked = 0
    while checked < 6:
        network = random_loopy(rng, 4, 2)
        evidence = random_evidence(rng, network, 1, 1)
        soft_node, (a, b) = next(iter(evidence.soft.items()))
        free = [
            (i, row)
            for i, n in enumerate(network.nodes)
            for row in range(n.lower.size)
            if n.lower[row] < n.upper[row]
        ]
        posteriors = []
        for choice in itertools.product((0, 1), repeat=len(free) + 1):
            p_one = [list(n.lower) for n in network.nodes]
            for (i, row), pick in zip(free, choice, strict=False):
                p_one[i][row] = network.nodes[i].upper[row] if pick else network.nodes[i].lower[row]
            ratio = {soft_node: b if choice[-1] else a}
            posteriors.append(brute_force_posterior(network, p_one, evidence, ratio))
            if posteriors[-1] is None:
                with pytest.raises(ImpossibleEvidenceError):
                    Exact(network).query(evidence)
                break
        else:
            result = Exact(network).query(evidence)
            np.testing.assert_allclose(result.lower, np.min(posteriors, axis=0), atol=1e-12)
            np.testing.assert_allclose(result.upper, np.max(posteriors, axis=0), atol=1e-12)
            checked += 1


def test_ten_nodes_with_twelve_free_rows_take_well_under_a_second() -> None:
    rng = np.random.default_rng(3)
    network = CredalNetwork()
    free_left = 12
    for i in range(10):
        parents = sorted(int(p) for p in rng.choice(i, size=min(i, 2), replace=False))
        low = rng.uniform(0.1, 0.6, size=2 ** len(parents))
        high = low.copy()
        take = min(free_left, low.size)
        high[:take] += 0.3
        free_left -= take
        network.add_cpt(f"X{i}", parents, low, high)
    engine = Exact(network)
    assert engine.free_rows() == 12
    evidence = Evidence({"X9": 1}, {"X4": (0.5, 2.0)})  # 13 free parameters in all
    timings = []
    for _ in range(3):  # best of three: the machine is shared
        start = time.perf_counter()
        result = engine.query(evidence)
        timings.append(time.perf_counter() - start)
    assert min(timings) < 0.5
    assert result["X9"] == (1.0, 1.0)
    assert np.all(result.lower[:9] < result.upper[:9])


def test_lifted_and_large_networks_are_refused() -> None:
    lifted = CredalNetwork()
    a = lifted.add_cpt("A", [], [0.2], [0.8])
    lifted.add_gate("Any", Kind.OR, [Parent(a, multiplicity=3)])
    with pytest.raises(InferenceError, match="unlifted"):
        Exact(lifted)
    large = CredalNetwork()
    for i in range(21):
        large.add_cpt(f"X{i}", [], [0.5], [0.5])
    with pytest.raises(NetworkTooLargeError, match="21 nodes"):
        Exact(large)
    many_free = CredalNetwork()
    for i in range(4):
        many_free.add_cpt(f"R{i}", [], [0.2], [0.8])
    many_free.add_cpt("X", range(4), [0.2] * 16, [0.8] * 16)
    many_free.add_cpt("Y", range(4), [0.2] * 16, [0.8] * 16)
    with pytest.raises(NetworkTooLargeError, match="36 free parameters"):
        Exact(many_free).query()
