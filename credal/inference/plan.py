"""A credal network compiled for message passing: edge arrays, node groups, two schedules.

Nodes are grouped by kernel and (padded) parent count; a group's messages are a few numpy
calls on (group size, parent count) arrays, and on groundings of a few hundred nodes those
calls, not the arithmetic, are the cost, so groups are kept few:
- a NOT is compiled as the one-parent CPT with both rows exact, P(X=1 | u) = 1 - u, whose
  kernel gives the same messages (1 - π and 1/Λ) and shares the group of other such CPTs;
- gates can have any number of parents, so their parent counts are padded with neutral
  dummy parents: a dummy reads a constant edge whose π is exactly 0 (for OR: a factor
  1-0 = 1) or exactly 1 (for AND: a factor 1). Counts are rounded up to a power of two,
  and neighbouring small buckets of one kind are padded further into one group while it
  stays under ``MERGE_CELLS`` (a 2-parent and a 4-parent AND of a grounding become one
  4-parent group). Messages the engine writes to the constant edges are never read.
  (CPT nodes are not padded: their work doubles with each parent.)

The groups come in two cuts, one per schedule of the engine:
- ``levels``: index order is topological, so a node's level (longest path from a root) is
  known in one pass, and nodes of one level never feed each other. Level by level, every
  update sees the newest messages (a Gauss-Seidel sweep): one forward pass is the prior.
- ``groups``: all non-root nodes of one shape at once, whatever their level (a flooding
  sweep): a handful of numpy calls per sweep, however deep the network. They are ordered
  by the mean level of their nodes, so that a flooding sweep that updates them in turn
  carries most news down (and, in reverse, up) by more than one edge.

Everything here depends on the network only, never on evidence: it is built once per
engine. Edge counts (lifting) only live in ``edge_fanout`` and the groups'
``multiplicity``, so ``Plan.with_counts`` swaps them without compiling again.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from credal.inference.cpt_kernel import slot_tables
from credal.inference.gate_kernel import others_matrix
from credal.network import CredalNetwork, FloatArray, Kind, Node
from ontology.errors import InternalError


@dataclass(frozen=True)
class Group:
    """Nodes of one kernel and one (padded) parent count."""

    kind: Kind  # the kernel: CPT (NOT nodes too), AND or OR
    nodes: np.ndarray  # (G,) node indices
    in_edges: np.ndarray  # (G, k) incoming edge indices in parent order, then dummies
    parents: np.ndarray  # (G, k) parent node indices (dummies: the constant nodes)
    multiplicity: np.ndarray  # (G, k) copies of each parent read (gates), as floats
    rows: np.ndarray | None  # (G, 2, 2^k) lower and upper CPT rows, None for gates
    slot_rows: np.ndarray | None  # the rows per parent slot (``slot_tables``), for λ

    @cached_property
    def others(self) -> np.ndarray | None:
        """The gate's ``others_matrix`` (computed on first use, after any new counts)."""
        return others_matrix(self.multiplicity)


@dataclass(frozen=True)
class Level:
    """One level of the topological order and the edges leaving it."""

    nodes: np.ndarray  # node indices
    groups: tuple[Group, ...]
    out_edges: np.ndarray  # edges whose parent lies in this level, sorted by parent
    senders: np.ndarray  # positions in ``nodes`` that have out-edges
    starts: np.ndarray  # where each sender's run of out-edges starts, for np.add.reduceat


@dataclass(frozen=True)
class Plan:
    """Edges 0..E-1 are the network's; edges E and E+1 are the constant π = 0 and π = 1
    edges of dummy parents, read from the constant nodes ``size`` and ``size + 1``.

    ``by_parent`` lists the edges sorted by parent; ``np.add.reduceat`` at ``starts``
    sums each parent's out-edges, and ``senders`` are those parents (nodes with children).
    """

    size: int
    edge_parent: np.ndarray  # (E,)
    edge_fanout: np.ndarray  # (E,) float: copies of the child each parent copy feeds
    levels: tuple[Level, ...]
    roots: tuple[Group, ...]  # nodes without parents: π is their single CPT row
    groups: tuple[Group, ...]  # every other node, by shape, for flooding sweeps
    root_out: np.ndarray  # edges leaving root nodes
    group_out: tuple[np.ndarray, ...]  # per flooding group: the edges leaving its nodes
    by_parent: np.ndarray
    starts: np.ndarray
    senders: np.ndarray

    @property
    def edges(self) -> int:
        return self.edge_parent.size

    def with_counts(self, multiplicity: np.ndarray, fanout: np.ndarray) -> Plan:
        """The same plan with new edge counts, (E,) each in edge order; no recompiling."""
        if multiplicity.shape != (self.edges,) or fanout.shape != (self.edges,):
            raise InternalError(f"edge counts must have shape ({self.edges},)")
        padded = np.concatenate((multiplicity.astype(float), [1.0, 1.0]))  # dummies read 1

        def recount(group: Group) -> Group:
            """Gates read their counts; CPT kernels never do (a CPT reads one copy)."""
            if group.kind is Kind.CPT:
                return group
            return replace(group, multiplicity=padded[group.in_edges])

        levels = tuple(
            replace(level, groups=tuple(map(recount, level.groups))) for level in self.levels
        )
        return replace(
            self,
            edge_fanout=fanout.astype(float),
            levels=levels,
            groups=tuple(map(recount, self.groups)),
        )


def edge_counts(network: CredalNetwork) -> tuple[np.ndarray, np.ndarray]:
    """(multiplicity, fanout) of every edge, in plan order: child by child, parent order."""
    counts = [(e.multiplicity, e.fanout) for node in network.nodes for e in node.parents]
    array = np.asarray(counts, dtype=float).reshape(-1, 2)
    return array[:, 0], array[:, 1]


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


def compile_plan(network: CredalNetwork) -> Plan:
    """Edges numbered child by child in parent order; levels and groups as described above."""
    edge_parent: list[int] = []
    in_edges: list[list[int]] = []
    level = np.zeros(len(network), dtype=int)
    for index, node in enumerate(network.nodes):
        first = len(edge_parent)
        edge_parent.extend(node.parent_indices)
        in_edges.append(list(range(first, len(edge_parent))))
        if node.parents:
            level[index] = 1 + max(level[p] for p in node.parent_indices)
    parents = np.asarray(edge_parent, dtype=int)
    multiplicity, fanout = edge_counts(network)
    constants = _Constants(len(network), parents.size)

    def groups(nodes: np.ndarray) -> tuple[Group, ...]:
        return _groups(network, nodes, in_edges, multiplicity, constants)

    depth = int(level.max(initial=-1)) + 1
    node_order, node_bounds = _by_level(level, depth)
    edge_order = np.lexsort((parents, level[parents]))  # by level, then by parent
    edge_bounds = np.searchsorted(level[parents][edge_order], np.arange(depth + 1))
    position = np.empty(len(network), dtype=int)  # of each node within its level
    position[node_order] = np.arange(len(network)) - node_bounds[level[node_order]]
    levels = []
    for d in range(depth):
        nodes = node_order[node_bounds[d] : node_bounds[d + 1]]
        out_edges = edge_order[edge_bounds[d] : edge_bounds[d + 1]]
        senders, starts = np.unique(position[parents[out_edges]], return_index=True)
        levels.append(Level(nodes, groups(nodes), out_edges, senders, starts))
    by_parent = np.argsort(parents, kind="stable")
    senders, starts = np.unique(parents[by_parent], return_index=True)
    roots = np.flatnonzero(level == 0)
    flooded = sorted(groups(np.flatnonzero(level > 0)), key=lambda g: level[g.nodes].mean())
    return Plan(
        size=len(network),
        edge_parent=parents,
        edge_fanout=fanout,
        levels=tuple(levels),
        roots=groups(roots),
        groups=tuple(flooded),
        root_out=np.flatnonzero(np.isin(parents, roots)),
        group_out=tuple(np.flatnonzero(np.isin(parents, g.nodes)) for g in flooded),
        by_parent=by_parent,
        starts=starts,
        senders=senders,
    )


def _by_level(level: np.ndarray, depth: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices sorted by level (stable, so index order within a level) and level bounds."""
    order = np.argsort(level, kind="stable")
    return order, np.searchsorted(level[order], np.arange(depth + 1))


@dataclass(frozen=True)
class _Constants:
    """Where dummy parents read from: node/edge of π = 0, then of π = 1."""

    nodes: int
    edges: int

    def dummy(self, kind: Kind) -> tuple[int, int]:
        one = kind is Kind.AND
        return self.nodes + one, self.edges + one


MERGE_CELLS = 1024
"""Gate buckets of one kind merge while the merged group has at most this many parent
slots (nodes x padded parent count): below it a numpy call costs the same whatever the
size, above it the padding starts to cost arithmetic."""

NOT_ROWS = np.array([1.0, 0.0])
"""The CPT rows of a NOT: P(X=1 | U=0) = 1, P(X=1 | U=1) = 0."""
NOT_ROWS.setflags(write=False)


def _kernel(node: Node) -> Kind:
    """The kernel that computes a node's messages: a NOT is a CPT (see the module text)."""
    return Kind.CPT if node.kind is Kind.NOT else node.kind


def _bucket(kind: Kind, k: int) -> int:
    """Padded parent count of a node: CPT nodes keep theirs, gates round up to 2^j."""
    if kind is Kind.CPT:
        return k
    return 1 << max(k - 1, 0).bit_length()


def _merged(by_shape: dict[tuple[Kind, int], list[int]]) -> dict[tuple[Kind, int], list[int]]:
    """Gate buckets of one kind folded into the next wider one while under MERGE_CELLS."""
    merged: dict[tuple[Kind, int], list[int]] = {}
    narrower: tuple[Kind, int] | None = None  # the last gate bucket kept, of the same kind
    for kind, k in sorted(by_shape, key=lambda shape: (shape[0].value, shape[1])):
        members = by_shape[(kind, k)]
        if (
            narrower is not None
            and narrower[0] is kind
            and (len(merged[narrower]) + len(members)) * k <= MERGE_CELLS
        ):
            members = merged.pop(narrower) + members
        merged[(kind, k)] = members
        narrower = None if kind is Kind.CPT else (kind, k)
    return merged


def _groups(
    network: CredalNetwork,
    nodes: np.ndarray,
    in_edges: list[list[int]],
    multiplicity: np.ndarray,
    constants: _Constants,
) -> tuple[Group, ...]:
    """The groups of ``nodes``, by kernel and padded parent count."""
    by_shape: dict[tuple[Kind, int], list[int]] = defaultdict(list)
    for index in nodes:
        node = network.nodes[index]
        kernel = _kernel(node)
        by_shape[(kernel, _bucket(kernel, len(node.parents)))].append(int(index))
    shapes = _merged(by_shape)
    padded_counts = np.concatenate((multiplicity, [1.0, 1.0]))
    return tuple(
        _group(network, *shape, members, in_edges, padded_counts, constants)
        for shape, members in shapes.items()
    )


def _group(
    network: CredalNetwork,
    kind: Kind,
    k: int,
    members: list[int],
    in_edges: list[list[int]],
    padded_counts: np.ndarray,
    constants: _Constants,
) -> Group:
    dummy_node, dummy_edge = constants.dummy(kind)
    nodes = [network.nodes[i] for i in members]

    def padded(values: list[int], fill: int) -> list[int]:
        return values + [fill] * (k - len(values))

    shape = (len(members), k)
    edges = np.asarray([padded(in_edges[i], dummy_edge) for i in members], dtype=int)
    edges = edges.reshape(shape)
    parents = [padded(list(n.parent_indices), dummy_node) for n in nodes]
    rows: FloatArray | None = None
    slot_rows: FloatArray | None = None
    if kind is Kind.CPT:
        tables = [(NOT_ROWS, NOT_ROWS) if n.kind is Kind.NOT else n.rows for n in nodes]
        rows = np.stack(([lower for lower, _ in tables], [upper for _, upper in tables]), axis=1)
        slot_rows = slot_tables(rows) if k else None
    return Group(
        kind,
        np.asarray(members, dtype=int),
        edges,
        np.asarray(parents, dtype=int).reshape(shape),
        padded_counts[edges],
        rows,
        slot_rows,
    )
