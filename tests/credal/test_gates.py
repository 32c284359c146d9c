"""Deterministic gates: closed forms, lifted multiplicity and fanout against expanded copies."""

from __future__ import annotations

import time

import numpy as np
import pytest

from credal.inference import L2U, Exact
from credal.network import CredalNetwork, Evidence, Kind, Parent


def interval(rng: np.random.Generator) -> tuple[list[float], list[float]]:
    low, high = sorted(rng.uniform(0.05, 0.95, size=2))
    return [float(low)], [float(high)]


@pytest.mark.parametrize("kind", [Kind.OR, Kind.AND])
def test_gate_prior_bounds_are_the_closed_forms(kind: Kind) -> None:
    rng = np.random.default_rng(0)
    network = CredalNetwork()
    bounds = [interval(rng) for _ in range(4)]
    roots = [network.add_cpt(f"R{i}", [], *b) for i, b in enumerate(bounds)]
    gate = network.add_gate("G", kind, [Parent(roots[0], multiplicity=2), *roots[1:]])
    negation = network.add_gate("N", Kind.NOT, [gate])
    low = np.array([b[0][0] for b in bounds])
    high = np.array([b[1][0] for b in bounds])
    powers = np.array([2, 1, 1, 1])
    if kind is Kind.OR:
        want = (1 - np.prod((1 - low) ** powers), 1 - np.prod((1 - high) ** powers))
    else:
        want = (np.prod(low**powers), np.prod(high**powers))
    result = L2U(network).query()
    assert result[gate] == pytest.approx(want, abs=1e-14)
    assert result[negation] == pytest.approx((1 - want[1], 1 - want[0]), abs=1e-14)


def test_gates_match_exact_with_evidence_on_their_children() -> None:
    rng = np.random.default_rng(1)
    for kind in (Kind.OR, Kind.AND):
        for _ in range(10):
            network = CredalNetwork()
            roots = [network.add_cpt(f"R{i}", [], *interval(rng)) for i in range(3)]
            gate = network.add_gate("G", kind, roots)
            negation = network.add_gate("N", Kind.NOT, [gate])
            low, high = sorted(rng.uniform(0, 1, size=2))
            network.add_cpt("Y", [negation], [0.1, low], [0.3, high])
            for evidence in (
                Evidence({"Y": int(rng.integers(2))}),
                Evidence({"G": 1}),
                Evidence({"N": 1}, {"R0": (0.3, 3.0)}),
            ):
                got, want = L2U(network).query(evidence), Exact(network).query(evidence)
                np.testing.assert_allclose(got.lower, want.lower, atol=1e-9)
                np.testing.assert_allclose(got.upper, want.upper, atol=1e-9)


def _copies_into_gate(rng: np.random.Generator, kind: Kind, multiplicities: list[int]):
    """Root subtrees R_j -> C_j read m_j times by a gate G -> Y, lifted and expanded.

    Returns (lifted, expanded, names): names maps each lifted node to the expanded node
    standing for its first copy.
    """
    lifted, expanded = CredalNetwork(), CredalNetwork()
    names: dict[str, str] = {}
    lifted_edges, expanded_edges = [], []
    for j, m in enumerate(multiplicities):
        root = interval(rng)
        c_low, c_high = sorted(rng.uniform(0.05, 0.95, size=2))
        c_rows = ([0.1, c_low], [0.1, c_high])
        r = lifted.add_cpt(f"R{j}", [], *root)
        lifted_edges.append(Parent(lifted.add_cpt(f"C{j}", [r], *c_rows), multiplicity=m))
        for copy in range(m):
            rc = expanded.add_cpt(f"R{j}.{copy}", [], *root)
            expanded_edges.append(expanded.add_cpt(f"C{j}.{copy}", [rc], *c_rows))
        names[f"R{j}"], names[f"C{j}"] = f"R{j}.0", f"C{j}.0"
    y_rows = ([0.2, 0.5], [0.4, 0.9])
    for network, edges in ((lifted, lifted_edges), (expanded, expanded_edges)):
        network.add_cpt("Y", [network.add_gate("G", kind, edges)], *y_rows)
    names["G"], names["Y"] = "G", "Y"
    return lifted, expanded, names


def _expanded_evidence(evidence: Evidence, expanded: CredalNetwork) -> Evidence:
    """The same observation on every copy of each observed lifted node."""

    def copies(name: str) -> list[str]:
        return [n for n in expanded.names() if n == name or n.startswith(f"{name}.")]

    return Evidence(
        {c: v for name, v in evidence.hard.items() for c in copies(name)},
        {c: r for name, r in evidence.soft.items() for c in copies(name)},
    )


@pytest.mark.parametrize("kind", [Kind.OR, Kind.AND])
def test_multiplicity_equals_exact_on_the_expanded_network(kind: Kind) -> None:
    rng = np.random.default_rng(2)
    for multiplicities in ([3], [2, 1], [1, 2], [2, 2]):
        lifted, expanded, names = _copies_into_gate(rng, kind, multiplicities)
        exact = Exact(expanded)
        for evidence in (
            Evidence({"Y": 1}),
            Evidence({"Y": 0}, {"C0": (0.4, 2.5)}),
            Evidence({"G": 1 if kind is Kind.OR else 0}),
            Evidence({"C0": 1}, {"Y": (2.0, 2.0)}),
        ):
            got = L2U(lifted).query(evidence)
            want = exact.query(_expanded_evidence(evidence, expanded))
            for name, copy in names.items():
                assert got[name] == pytest.approx(want[copy], abs=1e-9), (multiplicities, name)


def test_fanout_equals_exact_on_the_expanded_network() -> None:
    # U feeds f copies of a CPT child X and of an AND gate G(U, V), each copy with its own V.
    rng = np.random.default_rng(3)
    for fanout in (1, 2, 3):
        u, v = interval(rng), interval(rng)
        x_rows = ([0.2, 0.6], [0.3, 0.95])
        lifted = CredalNetwork()
        lu, lv = lifted.add_cpt("U", [], *u), lifted.add_cpt("V", [], *v)
        lifted.add_cpt("X", [Parent(lu, fanout=fanout)], *x_rows)
        lifted.add_gate("G", Kind.AND, [Parent(lu, fanout=fanout), lv])
        expanded = CredalNetwork()
        eu = expanded.add_cpt("U", [], *u)
        for copy in range(fanout):
            expanded.add_cpt(f"X.{copy}", [eu], *x_rows)
            ev = expanded.add_cpt(f"V.{copy}", [], *v)
            expanded.add_gate(f"G.{copy}", Kind.AND, [eu, ev])
        for evidence in (
            Evidence({"X": 1}),
            Evidence({"G": 0}, {"X": (0.5, 1.5)}),
            Evidence({"X": 0, "G": 1}),
        ):
            got = L2U(lifted).query(evidence)
            want = Exact(expanded).query(_expanded_evidence(evidence, expanded))
            for name, copy in (("U", "U"), ("V", "V.0"), ("X", "X.0"), ("G", "G.0")):
                assert got[name] == pytest.approx(want[copy], abs=1e-9), (fanout, name)


def test_or_over_a_thousand_parents_is_closed_form_and_fast() -> None:
    # P(R0 | OR = 1) = π0 / (1 - (1-π0) Π_others (1-π)): lowest at π0 = l, others at h.
    low, high, n = 0.001, 0.004, 1000
    wide = CredalNetwork()
    roots = [wide.add_cpt(f"R{i}", [], [low], [high]) for i in range(n)]
    wide.add_gate("Any", Kind.OR, roots)
    lifted = CredalNetwork()
    lifted.add_gate("Any", Kind.OR, [Parent(lifted.add_cpt("R0", [], [low], [high]), n)])
    want = (
        low / (1 - (1 - low) * (1 - high) ** (n - 1)),
        high / (1 - (1 - high) * (1 - low) ** (n - 1)),
    )
    for network in (wide, lifted):
        engine = L2U(network)
        start = time.perf_counter()
        result = engine.query(Evidence({"Any": 1}))
        elapsed = time.perf_counter() - start
        assert result["R0"] == pytest.approx(want, rel=1e-12)
        assert result.converged
        assert elapsed < 0.1  # a few milliseconds unloaded; generous on a shared machine
    prior = L2U(wide).query()["Any"]
    assert prior == pytest.approx((1 - (1 - low) ** n, 1 - (1 - high) ** n), rel=1e-12)
