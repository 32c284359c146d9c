"""A credal network flattened for the compiled kernels: node, edge and row arrays.

Edges are numbered child by child in parent order, so node i's incoming edges are
``in_start[i]`` to ``in_start[i + 1]``; ``out_edges`` lists them again sorted by parent,
node i's outgoing ones at ``out_start[i]`` to ``out_start[i + 1]``. CPT rows of all nodes
are concatenated (node i's at ``row_start[i]``, row-major over its parents, parent 0 most
significant); a NOT is the one-parent CPT with both rows exact, P(X=1 | u) = 1 - u,
whose messages are those of a NOT (1 - π and 1/Λ), and gates have no rows.

Everything here depends on the network only, never on evidence: it is built once per
engine. Edge counts (lifting) only live in ``multiplicity`` and ``fanout``, so
``Plan.with_counts`` swaps them without flattening again.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from credal.network import CredalNetwork, Kind, Node
from ontology.errors import InternalError

CPT = 0
AND = 1
OR = 2
KERNELS = {Kind.CPT: CPT, Kind.NOT: CPT, Kind.AND: AND, Kind.OR: OR}
"""The kernel that computes a node's messages (``Plan.kernel``): a NOT is a CPT."""

FREE = -1
"""The kernels' ``observed`` entry of an unobserved node (else its value, 0 or 1)."""

NOT_ROWS = np.array([1.0, 0.0])
"""The CPT rows of a NOT: P(X=1 | U=0) = 1, P(X=1 | U=1) = 0."""
NOT_ROWS.setflags(write=False)


@dataclass(frozen=True)
class Plan:
    """The arrays the kernels read, in the order ``kernels.propagate`` takes them."""

    kernel: np.ndarray  # (n,) int8: CPT, AND or OR
    in_start: np.ndarray  # (n+1,) int64
    edge_parent: np.ndarray  # (E,) int64
    multiplicity: np.ndarray  # (E,) float: copies of the parent a gate reads
    fanout: np.ndarray  # (E,) float: copies of the child each parent copy feeds
    out_start: np.ndarray  # (n+1,) int64
    out_edges: np.ndarray  # (E,) int64
    row_start: np.ndarray  # (n+1,) int64
    lower: np.ndarray  # (rows,) float: lower bounds of P(X=1 | u), all CPT nodes
    upper: np.ndarray  # (rows,) float

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the kernels take them (the fields' order)."""
        return tuple(getattr(self, f.name) for f in fields(self))

    @property
    def size(self) -> int:
        return self.kernel.size

    @property
    def edges(self) -> int:
        return self.edge_parent.size

    def with_counts(self, multiplicity: np.ndarray, fanout: np.ndarray) -> Plan:
        """The same plan with new edge counts, (E,) each in edge order; no flattening."""
        if multiplicity.shape != (self.edges,) or fanout.shape != (self.edges,):
            raise InternalError(f"edge counts must have shape ({self.edges},)")
        # fresh writable float arrays: numba compiles the kernels anew for any other type
        return replace(
            self,
            multiplicity=np.array(multiplicity, dtype=float),
            fanout=np.array(fanout, dtype=float),
        )


def edge_counts(network: CredalNetwork) -> tuple[np.ndarray, np.ndarray]:
    """(multiplicity, fanout) of every edge, in plan order: child by child, parent order."""
    counts = [(e.multiplicity, e.fanout) for node in network.nodes for e in node.parents]
    array = np.asarray(counts, dtype=float).reshape(-1, 2)
    return np.ascontiguousarray(array[:, 0]), np.ascontiguousarray(array[:, 1])


def same_structure(network: CredalNetwork, other: CredalNetwork) -> bool:
    """Whether two networks differ at most in their edge counts (same nodes, kinds, rows).

    Nodes shared by both (as groundings of one template share them) are not compared.
    """
    return len(network) == len(other) and all(
        a is b or _same_node(a, b) for a, b in zip(network.nodes, other.nodes, strict=True)
    )


def _same_node(a: Node, b: Node) -> bool:
    return (
        a.kind is b.kind
        and a.parent_indices == b.parent_indices
        and (
            a.kind is not Kind.CPT
            or all(np.array_equal(x, y) for x, y in zip(a.rows, b.rows, strict=True))
        )
    )


def _rows(node: Node) -> tuple[np.ndarray, np.ndarray]:
    if node.kind is Kind.NOT:
        return NOT_ROWS, NOT_ROWS
    if node.kind is Kind.CPT:
        assert node.lower is not None and node.upper is not None
        return node.lower, node.upper
    return NOT_ROWS[:0], NOT_ROWS[:0]


def compile_plan(network: CredalNetwork) -> Plan:
    """The network's arrays, as described above."""
    nodes = network.nodes
    degree = np.fromiter((len(node.parents) for node in nodes), dtype=np.int64, count=len(nodes))
    in_start = np.zeros(len(nodes) + 1, dtype=np.int64)
    np.cumsum(degree, out=in_start[1:])
    edge_parent = np.fromiter(
        (p.node for node in nodes for p in node.parents), dtype=np.int64, count=int(in_start[-1])
    )
    out_edges = np.argsort(edge_parent, kind="stable").astype(np.int64)
    out_start = np.zeros(len(nodes) + 1, dtype=np.int64)
    np.cumsum(np.bincount(edge_parent, minlength=len(nodes)), out=out_start[1:])
    rows = [_rows(node) for node in nodes]
    row_start = np.zeros(len(nodes) + 1, dtype=np.int64)
    np.cumsum([lower.size for lower, _ in rows], out=row_start[1:])
    kernel = np.fromiter((KERNELS[node.kind] for node in nodes), dtype=np.int8, count=len(nodes))
    multiplicity, fanout = edge_counts(network)
    return Plan(
        kernel=kernel,
        in_start=in_start,
        edge_parent=edge_parent,
        multiplicity=multiplicity,
        fanout=fanout,
        out_start=out_start,
        out_edges=out_edges,
        row_start=row_start,
        lower=np.concatenate([lower for lower, _ in rows] or [NOT_ROWS[:0]]),
        upper=np.concatenate([upper for _, upper in rows] or [NOT_ROWS[:0]]),
    )
