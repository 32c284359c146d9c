"""Exact credal inference for small networks, by enumerating the vertices of the credal set.

The lower/upper of P(X=1 | e) over a separately specified binary credal network is
attained at a vertex: every CPT row with l < h at l or h, every soft-evidence ratio
interval at an endpoint. For each vertex the posterior comes from the full joint over all
2^n states. The joint is a product of factors, and only the factors of nodes with free
rows (and of interval soft evidence) depend on the vertex, each on its own node's choices;
so the vertex set is their product, multiplied out factor by factor into blocks of at
most 2^20 (vertex, state) cells, with a Python loop only over what does not fit a block.

It is the oracle that L2U is tested against, so it shares no code with it. Lifted
networks (edges with multiplicity or fanout > 1) are refused: expand them first.
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from credal.inference.errors import ImpossibleEvidenceError, InferenceError, NetworkTooLargeError
from credal.network import CredalNetwork, Evidence, Kind, ResolvedEvidence, Result

MAX_NODES = 20
"""At most 2^20 joint states (their row tables alone take about 100 MB)."""
MAX_WORK = 2**27
"""At most 2^27 (vertex, state) cells per query: a few seconds."""
_BATCH_CELLS = 2**20


def free_rows(network: CredalNetwork) -> int:
    """Number of CPT rows with l < h in ``network``."""
    return sum(
        int(np.count_nonzero(np.less(*n.rows))) for n in network.nodes if n.kind is Kind.CPT
    )


class Exact:
    """Vertex enumeration × full joint; construction precomputes the state tables."""

    name = "exact"

    def __init__(self, network: CredalNetwork) -> None:
        if network.is_lifted:
            raise InferenceError(
                "exact inference needs an unlifted network: an edge has multiplicity or "
                "fanout > 1 (expand the copies first)"
            )
        if len(network) > MAX_NODES:
            raise NetworkTooLargeError(
                f"exact inference enumerates 2^n joint states: {len(network)} nodes exceed "
                f"the limit of {MAX_NODES}"
            )
        self.network = network
        states = np.arange(2 ** len(network))
        # bits[i, s]: value of node i in joint state s
        self._bits = ((states[None, :] >> np.arange(len(network))[:, None]) & 1).astype(bool)
        self._ones = self._bits.T.astype(float)  # (states, nodes): sums P(X_i = 1, e)
        self._rows = [self._row_index(i) for i in range(len(network))]
        self._fixed = self._deterministic_factor()

    def free_rows(self) -> int:
        """Number of CPT rows with l < h (each doubles the vertices)."""
        return free_rows(self.network)

    def query(self, evidence: Evidence | None = None) -> Result:
        """Bounds of P(X=1 | evidence) for every node (observed ones get their value)."""
        resolved = (evidence or Evidence()).resolved(self.network)
        states = self._bits.shape[1]
        free = self.free_rows() + sum(1 for a, b in resolved.soft.values() if a < b)
        if states << free > MAX_WORK:
            raise NetworkTooLargeError(
                f"exact inference: {free} free parameters (CPT rows with l < h and "
                f"soft-evidence intervals) over {states} states exceed {MAX_WORK} cells"
            )
        factors = self._vertex_factors(resolved)
        # Vertices are the product of every factor's own vertices. The first factors are
        # multiplied out into one (vertices, states) block; the rest are looped over.
        inner = (self._fixed * self._evidence_factor(resolved))[None, :]
        while factors and inner.shape[0] * factors[0].shape[0] * states <= _BATCH_CELLS:
            inner = (inner[:, None, :] * factors.pop(0)[None, :, :]).reshape(-1, states)
        lower = np.full(len(self.network), np.inf)
        upper = np.full(len(self.network), -np.inf)
        for picks in itertools.product(*(range(f.shape[0]) for f in factors)):
            joint = inner
            for factor, pick in zip(factors, picks, strict=True):
                joint = joint * factor[pick]
            total = joint.sum(axis=1)
            if not np.all(total > 0):
                raise ImpossibleEvidenceError(
                    "the evidence has probability zero under some extreme point of the "
                    "credal set, so its conditional bounds are undefined"
                )
            # einsum, not BLAS matmul: BLAS threads thrash on a shared machine
            posterior = np.einsum("vs,sn->vn", joint, self._ones) / total[:, None]
            lower = np.minimum(lower, posterior.min(axis=0))
            upper = np.maximum(upper, posterior.max(axis=0))
        return Result(self.network, np.clip(lower, 0, 1), np.clip(upper, 0, 1), self.name)

    def _row_index(self, index: int) -> np.ndarray:
        """For every joint state, the CPT row of node ``index`` (last parent fastest)."""
        row = np.zeros(self._bits.shape[1], dtype=np.int32)
        for parent in self.network.nodes[index].parent_indices:
            row = 2 * row + self._bits[parent]
        return row

    def _deterministic_factor(self) -> np.ndarray:
        """Product over gates of [gate value consistent] and over precise CPT rows' factors."""
        factor = np.ones(self._bits.shape[1])
        for index, node in enumerate(self.network.nodes):
            x = self._bits[index]
            parents = self._bits[list(node.parent_indices)]
            if node.kind is Kind.CPT:
                lower, upper = node.rows
                p = np.where(lower == upper, lower, 1.0)[self._rows[index]]
                q = np.where(lower == upper, 1.0 - lower, 1.0)[self._rows[index]]
                factor *= np.where(x, p, q)
            else:
                factor *= x == _gate_value(node.kind, parents)
        return factor

    def _evidence_factor(self, evidence: ResolvedEvidence) -> np.ndarray:
        """Indicator of hard evidence times precise soft-evidence likelihoods."""
        factor = np.ones(self._bits.shape[1])
        for index, value in evidence.hard.items():
            factor *= self._bits[index] == bool(value)
        for index, (a, b) in evidence.soft.items():
            if a == b:
                factor *= np.where(self._bits[index], *_likelihood_pair(a))
        return factor

    def _vertex_factors(self, evidence: ResolvedEvidence) -> list[np.ndarray]:
        """One (2^F, states) factor per node with F free rows, and one (2, states) per
        soft-evidence interval a < b: the joint's factors that depend on the vertex."""
        factors = []
        for index, node in enumerate(self.network.nodes):
            if node.kind is not Kind.CPT:
                continue
            lower, upper = node.rows
            free = np.flatnonzero(lower < upper)
            if not free.size:
                continue
            picks = (np.arange(2**free.size)[:, None] >> np.arange(free.size)) & 1
            p = np.broadcast_to(lower, (picks.shape[0], lower.size)).copy()
            p[:, free] = np.where(picks, upper[free], lower[free])
            rows = self._rows[index]
            p_state = p[:, rows]
            value = np.where(self._bits[index], p_state, 1.0 - p_state)
            factors.append(np.where(lower[rows] < upper[rows], value, 1.0))
        for index, (a, b) in evidence.soft.items():
            if a < b:
                one, zero = _likelihood_pair(np.array([[a], [b]]))
                factors.append(np.where(self._bits[index], one, zero))
        return factors


def _gate_value(kind: Kind, parents: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """The gate's value in every state, from its (parents, states) values."""
    if kind is Kind.AND:
        return np.asarray(parents.all(axis=0))
    if kind is Kind.OR:
        return np.asarray(parents.any(axis=0))
    return ~parents[0, :]


def _likelihood_pair(ratio: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """(P(obs | X=1), P(obs | X=0)) up to a common factor; ratio = ∞ gives (1, 0)."""
    ratio = np.asarray(ratio, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(np.isinf(ratio), 1.0, ratio / (1.0 + ratio)), np.where(
            np.isinf(ratio), 0.0, 1.0 / (1.0 + ratio)
        )
