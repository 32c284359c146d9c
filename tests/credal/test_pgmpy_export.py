"""Precise export to pgmpy, checked against brute-force enumeration of the joint.

pgmpy takes seconds to import (the exporter imports it on call): the module is marked
slow, and pgmpy's inference is imported where it is used, not when tests are collected.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from credal.inference import L2U, Exact
from credal.network import CredalNetwork, Evidence, Kind, Parent
from credal.readwrite import UnsupportedNetworkError
from credal.readwrite.pgmpy import to_pgmpy

pytest.importorskip("pgmpy")
pytestmark = pytest.mark.slow


def random_network(
    rng: np.random.Generator, size: int, precise: bool, polytree: bool = False
) -> CredalNetwork:
    """A random DAG of CPTs and gates; ``precise`` makes every interval a point.

    With ``polytree`` each node's parents come from distinct connected components, so the
    undirected graph stays a forest (where L2U is exact).
    """
    network = CredalNetwork()
    component = list(range(size))
    for index in range(size):
        parents = sorted(rng.choice(index, size=min(index, rng.integers(0, 4)), replace=False))
        if polytree:
            parents = sorted({component[p]: p for p in parents}.values())
            merged = {component[p] for p in parents}
            component = [index if c in merged else c for c in component]
        kind = rng.choice(["cpt", "cpt", "and", "or", "not"]) if parents else "cpt"
        if kind == "not":
            network.add_gate(f"v{index}", Kind.NOT, parents[:1])
        elif kind in ("and", "or"):
            network.add_gate(f"v{index}", Kind(kind), parents)
        else:
            a, b = rng.uniform(0.05, 0.95, (2, 2 ** len(parents)))
            lower, upper = (a, a) if precise else (np.minimum(a, b), np.maximum(a, b))
            network.add_cpt(f"v{index}", parents, lower, upper)
    return network


def p_true_rows(network: CredalNetwork, index: int, rule: str) -> np.ndarray:
    """P(X=1|u) per row, written out independently of the exporter (gates by definition)."""
    node = network.nodes[index]
    states = list(itertools.product((0, 1), repeat=len(node.parents)))  # last parent fastest
    if node.kind is Kind.AND:
        return np.array([float(all(s)) for s in states])
    if node.kind is Kind.OR:
        return np.array([float(any(s)) for s in states])
    if node.kind is Kind.NOT:
        return np.array([1.0 - s[0] for s in states])
    return {"lower": node.lower, "upper": node.upper}[rule]


def brute_force_marginals(
    network: CredalNetwork, evidence: dict[int, int], rule: str = "lower"
) -> np.ndarray:
    """P(X_i=1 | evidence) for every node by summing the full joint."""
    rows = [p_true_rows(network, i, rule) for i in range(len(network))]
    weight_true = np.zeros(len(network))
    total = 0.0
    for states in itertools.product((0, 1), repeat=len(network)):
        if any(states[i] != v for i, v in evidence.items()):
            continue
        weight = 1.0
        for i, node in enumerate(network.nodes):
            row = 0
            for parent in node.parent_indices:
                row = 2 * row + states[parent]
            weight *= rows[i][row] if states[i] else 1.0 - rows[i][row]
        total += weight
        weight_true += weight * np.array(states)
    return weight_true / total


def pgmpy_marginals(network: CredalNetwork, model, evidence: dict[int, int]) -> np.ndarray:
    from pgmpy.inference import VariableElimination

    engine = VariableElimination(model)
    names = {network.nodes[i].name: v for i, v in evidence.items()}
    out = np.empty(len(network))
    for i, node in enumerate(network.nodes):
        if i in evidence:
            out[i] = evidence[i]
            continue
        factor = engine.query([node.name], evidence=names, show_progress=False)
        out[i] = factor.values[1]
    return out


def random_evidence(rng: np.random.Generator, network: CredalNetwork) -> dict[int, int]:
    """Hard evidence on two nodes, drawn from the joint so it has positive probability."""
    marginals = brute_force_marginals(network, {})
    chosen = rng.choice(len(network), size=2, replace=False)
    evidence: dict[int, int] = {}
    for node in chosen:
        p = brute_force_marginals(network, evidence)[int(node)] if evidence else marginals[node]
        evidence[int(node)] = int(rng.random() < p)
    return evidence


def test_precise_networks_match_brute_force_with_evidence() -> None:
    rng = np.random.default_rng(11)
    for _ in range(4):
        network = random_network(rng, 7, precise=True)
        evidence = random_evidence(rng, network)
        model = to_pgmpy(network)
        np.testing.assert_allclose(
            pgmpy_marginals(network, model, evidence),
            brute_force_marginals(network, evidence),
            atol=1e-9,
        )


def test_our_engines_agree_with_pgmpy_on_precise_networks() -> None:
    """Exact on any precise network, L2U on precise polytrees: point bounds equal to pgmpy."""
    rng = np.random.default_rng(3)
    for polytree in (False, True, True):
        network = random_network(rng, 7, precise=True, polytree=polytree)
        evidence = random_evidence(rng, network)
        expected = pgmpy_marginals(network, to_pgmpy(network), evidence)
        engines = [Exact(network), L2U(network)] if polytree else [Exact(network)]
        for engine in engines:
            result = engine.query(Evidence(hard=evidence))
            np.testing.assert_allclose(result.lower, expected, atol=1e-9, err_msg=engine.name)
            np.testing.assert_allclose(result.upper, expected, atol=1e-9, err_msg=engine.name)


def test_endpoint_rules_and_explicit_vertices_pick_those_rows() -> None:
    rng = np.random.default_rng(5)
    network = random_network(rng, 6, precise=False)
    evidence = {len(network) - 1: 1}
    for rule in ("lower", "upper"):
        np.testing.assert_allclose(
            pgmpy_marginals(network, to_pgmpy(network, vertex=rule), evidence),
            brute_force_marginals(network, evidence, rule),
            atol=1e-9,
        )
    mixed = {
        node.name: (node.lower if i % 2 else node.upper)
        for i, node in enumerate(network.nodes)
        if node.kind is Kind.CPT
    }
    model = to_pgmpy(network, vertex=mixed)
    for i, node in enumerate(network.nodes):
        if node.kind is Kind.CPT:
            np.testing.assert_allclose(
                model.get_cpds(node.name).values.reshape(2, -1)[1], mixed[node.name]
            )
            assert mixed[node.name] is (node.lower if i % 2 else node.upper)


def test_invalid_exports_are_refused_with_the_node_named() -> None:
    network = CredalNetwork()
    network.add_cpt("a", [], [0.2], [0.3])
    network.add_gate("b", Kind.NOT, [0])
    with pytest.raises(UnsupportedNetworkError, match=r"'a', row 0: P\(X=1\) = 0.5 lies outside"):
        to_pgmpy(network, vertex={"a": [0.5]})
    with pytest.raises(UnsupportedNetworkError, match="no rows for CPT node"):
        to_pgmpy(network, vertex={})
    with pytest.raises(UnsupportedNetworkError, match="'b' is a NOT gate"):
        to_pgmpy(network, vertex={"a": [0.25], "b": [0.0, 1.0]})
    network.add_gate("any_a", Kind.OR, [Parent(0, multiplicity=3)])
    with pytest.raises(UnsupportedNetworkError, match="expand before writing"):
        to_pgmpy(network)
