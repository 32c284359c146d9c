"""Every node's table of P(X=1 | u), with gates expanded into deterministic 0/1 rows.

File formats and precise libraries know only CPTs, so writers turn AND/OR/NOT nodes
into tables here. A gate's table doubles with each parent, which is why the engines
never build it; the writers accept that cost only up to ``MAX_GATE_PARENTS``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from credal.network import CredalNetwork, FloatArray, Kind, Node
from credal.readwrite.errors import UnsupportedNetworkError

MAX_GATE_PARENTS = 12
"""Largest gate written as a table: 2^12 rows, a little above the largest CPT (11
parents) in the public UAI credal benchmarks."""


def require_unlifted(network: CredalNetwork) -> None:
    """Refuse lifted networks: a file or a precise library has no notion of edge counts."""
    if network.is_lifted:
        raise UnsupportedNetworkError(
            "the network is lifted (edges with multiplicity or fanout > 1): expand before writing"
        )


def parent_states(count: int) -> npt.NDArray[np.int64]:
    """All parent configurations as a (2^count, count) 0/1 array, last parent fastest."""
    rows = np.arange(2**count)[:, None]
    return (rows >> np.arange(count - 1, -1, -1)) & 1


def gate_rows(node: Node) -> FloatArray:
    """The deterministic P(X=1 | u) of an AND/OR/NOT gate, one 0/1 entry per row u."""
    count = len(node.parents)
    if count > MAX_GATE_PARENTS:
        raise UnsupportedNetworkError(
            f"node {node.name!r}: a {node.kind.name} gate with {count} parents needs a "
            f"table of 2^{count} rows; at most {MAX_GATE_PARENTS} parents can be written"
        )
    states = parent_states(count)
    if node.kind is Kind.AND:
        return states.all(axis=1).astype(float)
    if node.kind is Kind.OR:
        return states.any(axis=1).astype(float)
    return np.equal(states[:, 0], 0).astype(np.float64)


def interval_rows(node: Node) -> tuple[FloatArray, FloatArray]:
    """Lower and upper P(X=1 | u) per parent configuration u, for any kind of node."""
    if node.kind is Kind.CPT:
        return node.rows
    rows = gate_rows(node)
    return rows, rows
