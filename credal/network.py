"""Binary credal networks: interval CPT nodes and deterministic gates.

A ``CPT`` node has one interval P(X=1 | u) ∈ [lower[u], upper[u]] per parent
configuration, rows row-major with the last parent fastest (as in UAI files), each row
chosen independently; ``AND``/``OR``/``NOT`` are gates. Lifted edges carry
``Parent.multiplicity`` and ``Parent.fanout``. The semantics and lifting:
docs/design.md §1.5, §2.6, §3.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt

from credal.errors import CredalError
from ontology.errors import InputError, InternalError

FloatArray = npt.NDArray[np.float64]
"""Probabilities: CPT rows, bounds."""


class NetworkError(CredalError, InputError):
    """A network that is not a valid binary credal network; the message names the node."""


class Kind(Enum):
    CPT = "cpt"
    AND = "and"
    OR = "or"
    NOT = "not"


@dataclass(frozen=True)
class Parent:
    """An edge into a node: the parent's index and the lifting counts of the edge."""

    node: int
    multiplicity: int = 1
    fanout: int = 1


@dataclass(frozen=True, eq=False)
class Node:
    """One binary variable. ``lower``/``upper`` are set for CPT nodes only."""

    name: str
    kind: Kind
    parents: tuple[Parent, ...] = ()
    lower: FloatArray | None = None
    upper: FloatArray | None = None

    @property
    def parent_indices(self) -> tuple[int, ...]:
        return tuple(p.node for p in self.parents)

    @property
    def rows(self) -> tuple[FloatArray, FloatArray]:
        """``(lower, upper)`` of a CPT node; asking a gate is a bug."""
        if self.lower is None or self.upper is None:
            raise InternalError(f"node {self.name!r}: a {self.kind.name} node has no CPT rows")
        return self.lower, self.upper


@dataclass
class CredalNetwork:
    """A DAG of binary nodes, added parents-first (so index order is a topological order)."""

    nodes: list[Node] = field(default_factory=list)
    _by_name: dict[str, int] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.nodes)

    def index(self, name: str) -> int:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"no node named {name!r} in the network") from None

    def names(self) -> list[str]:
        return [n.name for n in self.nodes]

    def add_cpt(
        self,
        name: str,
        parents: Sequence[int | Parent],
        lower: Iterable[float],
        upper: Iterable[float],
    ) -> int:
        """Add a CPT node; ``lower[u]``/``upper[u]`` bound P(X=1 | parent configuration u)."""
        edges = self._edges(name, parents)
        if any(e.multiplicity != 1 for e in edges):
            raise NetworkError(f"node {name!r}: a CPT node cannot read lifted parent copies")
        lo = np.asarray(list(lower), dtype=float)
        hi = np.asarray(list(upper), dtype=float)
        rows = 2 ** len(edges)
        if lo.shape != (rows,) or hi.shape != (rows,):
            raise NetworkError(
                f"node {name!r}: {len(edges)} parents need {rows} rows, "
                f"got {lo.size} lower and {hi.size} upper values"
            )
        if not (np.all(lo >= 0) and np.all(hi <= 1) and np.all(lo <= hi)):
            bad = int(np.flatnonzero((lo < 0) | (hi > 1) | (lo > hi))[0])
            raise NetworkError(
                f"node {name!r}, row {bad}: interval [{lo[bad]}, {hi[bad]}] "
                "is not within 0 <= lower <= upper <= 1"
            )
        lo.setflags(write=False)
        hi.setflags(write=False)
        return self._append(Node(name, Kind.CPT, edges, lo, hi))

    def add_gate(self, name: str, kind: Kind, parents: Sequence[int | Parent]) -> int:
        """Add a deterministic AND / OR / NOT node."""
        edges = self._edges(name, parents)
        if kind is Kind.CPT:
            raise NetworkError(f"node {name!r}: use add_cpt for CPT nodes")
        if kind is Kind.NOT and (len(edges) != 1 or edges[0].multiplicity != 1):
            raise NetworkError(f"node {name!r}: NOT takes exactly one parent")
        if kind in (Kind.AND, Kind.OR) and not edges:
            raise NetworkError(f"node {name!r}: {kind.name} needs at least one parent")
        return self._append(Node(name, kind, edges))

    def _edges(self, name: str, parents: Sequence[int | Parent]) -> tuple[Parent, ...]:
        edges = tuple(p if isinstance(p, Parent) else Parent(int(p)) for p in parents)
        for e in edges:
            if not 0 <= e.node < len(self.nodes):
                raise NetworkError(f"node {name!r}: parent index {e.node} does not exist yet")
            if e.multiplicity < 1 or e.fanout < 1:
                raise NetworkError(f"node {name!r}: edge counts must be >= 1")
        if len({e.node for e in edges}) != len(edges):
            raise NetworkError(f"node {name!r}: a parent is listed twice")
        return edges

    def _append(self, node: Node) -> int:
        if node.name in self._by_name:
            raise NetworkError(f"node {node.name!r} already exists")
        self._by_name[node.name] = len(self.nodes)
        self.nodes.append(node)
        return len(self.nodes) - 1

    def children(self) -> list[list[tuple[int, Parent]]]:
        """For each node, its (child index, edge) pairs."""
        out: list[list[tuple[int, Parent]]] = [[] for _ in self.nodes]
        for child, node in enumerate(self.nodes):
            for edge in node.parents:
                out[edge.node].append((child, edge))
        return out

    @property
    def is_lifted(self) -> bool:
        return any(e.multiplicity > 1 or e.fanout > 1 for n in self.nodes for e in n.parents)


@dataclass(frozen=True)
class Evidence:
    """Observations: hard values, and soft ones as likelihood-ratio intervals.

    ``soft[i] = (a, b)`` says P(observation | X_i=1) / P(observation | X_i=0) ∈ [a, b]:
    a virtual child of X_i. Keys may be node indices or names (resolved by the engines).
    """

    hard: Mapping[int | str, int] = field(default_factory=dict)
    soft: Mapping[int | str, tuple[float, float]] = field(default_factory=dict)

    def resolved(self, network: CredalNetwork) -> ResolvedEvidence:
        """The same evidence keyed by node index, checked against the network."""

        def key(k: int | str) -> int:
            try:
                i = network.index(k) if isinstance(k, str) else int(k)
            except KeyError as error:
                raise NetworkError(f"evidence on node {k!r}, which does not exist") from error
            if not 0 <= i < len(network):
                raise NetworkError(f"evidence on node {k!r}, which does not exist")
            return i

        hard = {key(k): int(v) for k, v in self.hard.items()}
        for i, v in hard.items():
            if v not in (0, 1):
                raise NetworkError(f"evidence {network.nodes[i].name}={v}: values are 0 or 1")
        soft = {key(k): (float(a), float(b)) for k, (a, b) in self.soft.items()}
        for i, (a, b) in soft.items():
            if not 0 <= a <= b:
                raise NetworkError(
                    f"soft evidence on {network.nodes[i].name}: likelihood ratio "
                    f"[{a}, {b}] must satisfy 0 <= lower <= upper"
                )
        return ResolvedEvidence(hard, soft)


@dataclass(frozen=True)
class ResolvedEvidence:
    """``Evidence`` keyed by node index and checked against one network: what engines read."""

    hard: Mapping[int, int]
    soft: Mapping[int, tuple[float, float]]


@dataclass(frozen=True)
class Result:
    """Bounds of P(X=1 | evidence) for every node, with how the engine got them."""

    network: CredalNetwork = field(repr=False)
    lower: FloatArray
    upper: FloatArray
    engine: str
    converged: bool = True
    sweeps: int = 0
    change: float = 0.0

    def __getitem__(self, node: int | str) -> tuple[float, float]:
        i = self.network.index(node) if isinstance(node, str) else node
        return float(self.lower[i]), float(self.upper[i])


def ancestors(start: Iterable[int], parents: Callable[[int], Iterable[int]]) -> set[int]:
    """``start`` and every node above it, given each node's parents."""
    seen: set[int] = set()
    stack = list(start)
    while stack:
        node = stack.pop()
        if node not in seen:
            seen.add(node)
            stack.extend(parents(node))
    return seen
