"""Random binary credal networks and evidence for the inference tests and benchmarks.

Intervals deliberately include the awkward cases: degenerate [p, p], zeros, ones and
rows fixed at 0 or 1, since those are where message-passing code divides by zero.
"""

from __future__ import annotations

import numpy as np

from credal.network import CredalNetwork, Evidence, Kind


def random_interval(rng: np.random.Generator) -> tuple[float, float]:
    """An interval in [0, 1]; about half are one of the edge cases."""
    draw = rng.random()
    p = float(rng.random())
    if draw < 0.12:
        return p, p
    if draw < 0.17:
        return 0.0, 0.0
    if draw < 0.22:
        return 1.0, 1.0
    if draw < 0.32:
        return 0.0, p
    if draw < 0.42:
        return p, 1.0
    low, high = sorted(rng.random(2))
    return float(low), float(high)


def random_rows(rng: np.random.Generator, parents: int) -> tuple[list[float], list[float]]:
    rows = [random_interval(rng) for _ in range(2**parents)]
    return [r[0] for r in rows], [r[1] for r in rows]


def _add_random_node(
    rng: np.random.Generator, network: CredalNetwork, parents: list[int], gate_share: float
) -> None:
    name = f"X{len(network)}"
    if parents and rng.random() < gate_share:
        if len(parents) == 1 and rng.random() < 0.5:
            network.add_gate(name, Kind.NOT, parents)
        else:
            network.add_gate(name, Kind.AND if rng.random() < 0.5 else Kind.OR, parents)
        return
    network.add_cpt(name, parents, *random_rows(rng, len(parents)))


def random_polytree(
    rng: np.random.Generator, size: int, max_parents: int = 3, gate_share: float = 0.0
) -> CredalNetwork:
    """A polytree: each new node takes its parents from distinct connected components."""
    network = CredalNetwork()
    component = list(range(size))

    def root(i: int) -> int:
        while component[i] != i:
            i = component[i]
        return i

    for index in range(size):
        roots: dict[int, int] = {}
        for candidate in rng.permutation(index):
            roots.setdefault(root(int(candidate)), int(candidate))
        count = int(rng.integers(0, min(max_parents, len(roots)) + 1))
        parents = sorted(list(roots.values())[:count])
        for p in parents:
            component[root(p)] = index
        _add_random_node(rng, network, parents, gate_share)
    return network


def random_loopy(
    rng: np.random.Generator, size: int, max_parents: int = 3, gate_share: float = 0.0
) -> CredalNetwork:
    """A DAG whose undirected skeleton has at least one cycle."""
    while True:
        network = CredalNetwork()
        for index in range(size):
            count = int(rng.integers(0, min(max_parents, index) + 1))
            parents = sorted(int(p) for p in rng.choice(index, size=count, replace=False))
            _add_random_node(rng, network, parents, gate_share)
        if not is_polytree(network):
            return network


def is_polytree(network: CredalNetwork) -> bool:
    """A forest skeleton: every edge joins two components."""
    component = list(range(len(network)))

    def root(i: int) -> int:
        while component[i] != i:
            i = component[i]
        return i

    for index, node in enumerate(network.nodes):
        for parent in node.parent_indices:
            a, b = root(parent), root(index)
            if a == b:
                return False
            component[a] = b
    return True


def random_evidence(
    rng: np.random.Generator, network: CredalNetwork, hard: int, soft: int
) -> Evidence:
    """``hard`` observed nodes and ``soft`` likelihood-ratio intervals on distinct nodes.

    Some ratio intervals are precise, some reach 0 or ∞ (log space edge cases).
    """
    chosen = rng.permutation(len(network))[: hard + soft]
    observed: dict[int | str, int] = {int(i): int(rng.integers(0, 2)) for i in chosen[:hard]}
    ratios: dict[int | str, tuple[float, float]] = {}
    for i in chosen[hard:]:
        low, high = sorted(rng.uniform(0.05, 5.0, size=2))
        draw = rng.random()
        if draw < 0.25:
            high = low  # a precise likelihood ratio
        elif draw < 0.35:
            low = 0.0  # "could be a sure no"
        elif draw < 0.45:
            high = np.inf  # "could be a sure yes"
        ratios[int(i)] = (float(low), float(high))
    return Evidence(observed, ratios)
