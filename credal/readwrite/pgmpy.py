"""Export one precise member of a credal network to pgmpy, for precise tools and cross-checks.

A credal network is a set of Bayesian networks: every choice of P(X=1|u) within
[lower, upper] for every row. ``to_pgmpy`` picks one such member (a vertex when every
row sits at an endpoint) and hands it to pgmpy as a ``DiscreteBayesianNetwork``; gates
become deterministic CPDs. pgmpy is imported only here, on call: it is slow to import.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Literal

import numpy as np

from credal.network import CredalNetwork, FloatArray, Kind, Node
from credal.readwrite.errors import UnsupportedNetworkError
from credal.readwrite.rows import interval_rows, require_unlifted

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from pgmpy.models import DiscreteBayesianNetwork  # type: ignore[import-untyped]  # no stubs

Choice = Literal["midpoint", "lower", "upper"]

VERTEX_TOLERANCE = 1e-9
"""How far a chosen P(X=1|u) may stray outside [lower, upper] (float noise from callers)."""


def to_pgmpy(
    network: CredalNetwork, vertex: Choice | Mapping[int | str, ArrayLike] = "midpoint"
) -> DiscreteBayesianNetwork:
    """The precise network whose rows are ``vertex``: an endpoint rule or explicit rows.

    ``vertex`` is "midpoint", "lower" or "upper" (the same rule for every CPT row), or a
    mapping from every CPT node (index or name) to its rows of P(X=1|u). Lifted networks
    are refused: pgmpy would need the expanded copies.
    """
    from pgmpy.factors.discrete import TabularCPD  # type: ignore[import-untyped]  # no stubs
    from pgmpy.models import DiscreteBayesianNetwork

    require_unlifted(network)
    rows = _chosen_rows(network, vertex)
    model = DiscreteBayesianNetwork()
    model.add_nodes_from(network.names())
    model.add_edges_from(
        (network.nodes[p].name, node.name) for node in network.nodes for p in node.parent_indices
    )
    for node, p_true in zip(network.nodes, rows, strict=True):
        parents = [network.nodes[p].name for p in node.parent_indices]
        model.add_cpds(
            TabularCPD(
                node.name,
                2,
                np.vstack([1.0 - p_true, p_true]),
                evidence=parents or None,
                evidence_card=[2] * len(parents) or None,
            )
        )
    model.check_model()
    return model


def _chosen_rows(
    network: CredalNetwork, vertex: Choice | Mapping[int | str, ArrayLike]
) -> list[FloatArray]:
    """P(X=1|u) of every node under the choice; gates keep their deterministic rows."""
    if isinstance(vertex, str):
        return [_endpoint_rows(node, vertex) for node in network.nodes]
    chosen: dict[int, FloatArray] = {}
    for key, values in vertex.items():
        index = network.index(key) if isinstance(key, str) else int(key)
        if not 0 <= index < len(network):
            raise UnsupportedNetworkError(f"vertex given for node {key!r}, which does not exist")
        chosen[index] = _checked_rows(network.nodes[index], values)
    missing = [
        n.name for i, n in enumerate(network.nodes) if n.kind is Kind.CPT and i not in chosen
    ]
    if missing:
        raise UnsupportedNetworkError(f"the vertex gives no rows for CPT node(s) {missing[:10]}")
    return [chosen[i] if i in chosen else interval_rows(n)[0] for i, n in enumerate(network.nodes)]


def _endpoint_rows(node: Node, rule: str) -> FloatArray:
    lower, upper = interval_rows(node)
    if rule == "lower":
        return lower
    if rule == "upper":
        return upper
    if rule == "midpoint":
        return (lower + upper) / 2.0
    raise UnsupportedNetworkError(
        f"vertex must be 'midpoint', 'lower', 'upper' or a mapping, not {rule!r}")


def _checked_rows(node: Node, values: ArrayLike) -> FloatArray:
    if node.kind is not Kind.CPT:
        raise UnsupportedNetworkError(
            f"node {node.name!r} is a {node.kind.name} gate: it has no rows to choose"
        )
    lower, upper = interval_rows(node)
    rows = np.asarray(values, dtype=np.float64)
    if rows.shape != lower.shape:
        raise UnsupportedNetworkError(
            f"node {node.name!r}: the vertex has shape {rows.shape}, the CPT {lower.shape}"
        )
    outside = (rows < lower - VERTEX_TOLERANCE) | (rows > upper + VERTEX_TOLERANCE)
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        raise UnsupportedNetworkError(
            f"node {node.name!r}, row {row}: P(X=1) = {rows[row]} lies outside "
            f"[{lower[row]}, {upper[row]}]"
        )
    return np.clip(rows, lower, upper)
