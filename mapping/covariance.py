"""Covariance columns of a state's poses: one sparse factorisation, then exact updates.

A column Σ e_a is one solve with a factorisation of the information matrix
(``mapping.cholesky``); a new node (``after_new_node``) or a loop closure
(``ClosureUpdate``) updates the columns exactly, and a state factorises afresh only once
its columns are ``MAX_COLUMN_UPDATES`` updates from their factorisation, at a new node.
Why: docs/design.md §6.11.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from mapping.cholesky import SparseCholesky

POSE_DIM = 3
MAX_COLUMN_UPDATES = 32
"""Columns carried through this many updates are factorised afresh (at the next new
node). Measured at 1000 nodes: a factorisation about 10 ms, one link of a column's walk
about 7 µs; with one or two columns asked per update, the sum of the two costs is least
at 30-50 updates."""


@dataclass(frozen=True)
class _NewNode:
    """The link a new node y makes, joined to x by y = F x + noise (covariance Q)."""

    x: int
    y: int
    transition: np.ndarray
    noise: np.ndarray


@dataclass(frozen=True)
class _Closure:
    """The link a loop closure makes: Σ' = Σ - K W Kᵀ (``ClosureUpdate``)."""

    gain: np.ndarray
    inverse: np.ndarray


class CovarianceColumns:
    """Columns of the covariance of a state's poses, cached per node: from a sparse
    factorisation (``factorised``), or from another state's columns and one more factor
    (``ClosureUpdate``, ``after_new_node``).

    Updated columns form a chain of links back to a factorisation. A column is made by
    one walk: back along the links to the nearest columns that hold it (or hold the
    node it descends from by odometry), then forward, each link changing one
    preallocated array in place: a closure subtracts K (W K[node]ᵀ), a new node appends
    its rows F Σ[x, node] (or, on the node's own path, turns the column of x into its
    own). Each link costs a few small products, with no copy of the column per link.
    """

    def __init__(self, node_count: int, solve: Callable[[int], np.ndarray] | None = None,
                 parent: CovarianceColumns | None = None,
                 link: _NewNode | _Closure | None = None) -> None:
        """Columns of ``node_count`` nodes: by ``solve`` (a factorisation), or from
        ``parent``'s and one ``link``."""
        self.node_count = node_count
        self._solve = solve
        self._parent = parent
        self._link = link
        self._columns: dict[int, np.ndarray] = {}
        self.depth: int = 0 if parent is None else parent.depth + 1
        """How many updates lie between these columns and their factorisation."""

    @classmethod
    def factorised(cls, factors: Sequence[tuple[tuple[int, ...], np.ndarray]],
                   node_count: int) -> CovarianceColumns:
        """Columns by solves with the information matrix of ``factors``: (keys, whitened
        Jacobian with one 3-column block per key) each. Factorised when first asked."""
        size = POSE_DIM * node_count
        by_arity: dict[int, tuple[list[tuple[int, ...]], list[np.ndarray], list[int]]] = {}
        for row, (keys, jacobian) in enumerate(factors):
            group = by_arity.setdefault(len(keys), ([], [], []))
            group[0].append(keys)
            group[1].append(jacobian)
            group[2].append(row)
        rows, columns, values = [], [], []
        for arity_keys, jacobians, first_rows in by_arity.values():
            block_columns = (POSE_DIM * np.array(arity_keys)[:, :, None]
                             + np.arange(POSE_DIM)).reshape(len(arity_keys), 1, -1)
            block_rows = (POSE_DIM * np.array(first_rows)[:, None]
                          + np.arange(POSE_DIM))[:, :, None]
            stacked = np.array(jacobians)
            rows.append(np.broadcast_to(block_rows, stacked.shape).ravel())
            columns.append(np.broadcast_to(block_columns, stacked.shape).ravel())
            values.append(stacked.ravel())
        jacobian_matrix = scipy.sparse.csc_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(columns))),
            shape=(POSE_DIM * len(factors), size))
        factor: list[SparseCholesky] = []

        def solve(node: int) -> np.ndarray:
            if not factor:
                factor.append(SparseCholesky(jacobian_matrix.T @ jacobian_matrix))
            unit = np.zeros((size, POSE_DIM))
            unit[rows_of(node)] = np.eye(POSE_DIM)
            return factor[0].solve(unit)

        return cls(node_count, solve)

    @classmethod
    def rebuilt(cls, factors: Sequence[tuple[tuple[int, ...], np.ndarray]]
                ) -> CovarianceColumns:
        """The columns of a state whose updates made ``factors`` (a prior on node 0, then
        one factor per update: odometry to a new node, or a loop closure), built as the
        updates built them: factorised at the same update, with the same links since,
        so each column is the one the updates' columns give (a snapshot's restore,
        ``mapping.snapshot``). Only a closure since that factorisation asks for columns."""
        nodes, last, nodes_at_last, depth = 1, 0, 1, 0
        for i, (keys, _) in enumerate(factors[1:], 1):
            if keys[-1] == nodes:  # odometry to a new node (as ``PoseGaussian.after``)
                nodes += 1
                if depth + 1 >= MAX_COLUMN_UPDATES:
                    last, nodes_at_last, depth = i, nodes, 0
                    continue
            depth += 1
        columns = cls.factorised(factors[:last + 1], nodes_at_last)
        for keys, jacobian in factors[last + 1:]:
            a, b = keys
            if b == columns.node_count:
                _, transition, noise = odometry_link(jacobian)
                columns = columns.after_new_node(a, b, transition, noise)
            else:
                columns = columns.after_closure(*closure_link(columns, a, b, jacobian))
        return columns

    def column(self, node: int) -> np.ndarray:
        """(3 * node_count, 3): the covariance of every pose with ``node``'s (cached)."""
        cached = self._columns.get(node)
        if cached is None:
            cached = self._columns[node] = self._walked(node)
        return cached

    def column_for_update(self, node: int) -> np.ndarray:
        """The column for columns derived from these: cached here only if asked here
        (or if these are a factorisation, whose columns are asked for again and again),
        so that a chain of updated columns does not keep one copy per link."""
        cached = self._columns.get(node)
        return self._walked(node) if cached is None else cached

    def after_new_node(self, x: int, y: int, transition: np.ndarray,
                       noise: np.ndarray) -> CovarianceColumns:
        """The columns once a new node y joins by a factor on (x, y) alone (odometry):
        y = F x + noise in the linear system, F = ``transition``, noise covariance Q =
        ``noise``. Marginalising y out gives back the old system, so old entries stay
        and the new ones are Σ[y, k] = F Σ[x, k] and Σ[y, y] = F Σ[x, x] Fᵀ + Q."""
        return CovarianceColumns(self.node_count + 1, parent=self,
                                 link=_NewNode(x, y, transition, noise))

    def after_closure(self, gain: np.ndarray, inverse: np.ndarray) -> CovarianceColumns:
        """The columns once a factor between existing nodes joins: Σ - K W Kᵀ."""
        return CovarianceColumns(self.node_count, parent=self, link=_Closure(gain, inverse))

    def _walked(self, node: int) -> np.ndarray:
        """The column of ``node`` by one walk along the links (class docstring)."""
        links: list[tuple[_NewNode | _Closure, bool]] = []
        """The links to apply, newest first, each with whether it made the wanted node."""
        level, wanted = self, node
        while True:
            start = level._columns.get(wanted)
            if start is not None:
                break
            if level._solve is not None:  # a factorisation keeps every column it solved
                start = level._columns[wanted] = level._solve(wanted)
                break
            link = level._link
            assert level._parent is not None and link is not None
            made_wanted = isinstance(link, _NewNode) and link.y == wanted
            links.append((link, made_wanted))
            if made_wanted:
                assert isinstance(link, _NewNode)
                wanted = link.x
            level = level._parent
        if not links:
            return start
        column = np.empty((POSE_DIM * self.node_count, POSE_DIM))
        filled = len(start)
        column[:filled] = start
        for link, made_wanted in reversed(links):
            if isinstance(link, _Closure):
                gain = link.gain
                column[:filled] -= gain @ (link.inverse @ gain[rows_of(wanted)].T)
                continue
            if made_wanted:  # the column of x becomes the new node's: Σ[:, x] Fᵀ
                column[:filled] = column[:filled] @ link.transition.T
            new_rows = link.transition @ column[rows_of(link.x)]
            if made_wanted:
                new_rows += link.noise
                wanted = link.y
            column[filled:filled + POSE_DIM] = new_rows
            filled += POSE_DIM
        return column


class ClosureUpdate:
    """A factor between two existing nodes a and b (a loop closure), added to a state's
    linear system: the new marginals, columns and solution, from the old columns.

    With the factor's whitened Jacobian H and right-hand side r, the information matrix
    gains the rank-3 term HᵀH, so (Woodbury, the Kalman update) with K = Σ[:, ab] Hᵀ and
    W = (H Σ_ab Hᵀ + I)^{-1}:

        Σ' = Σ - K W Kᵀ,        δ' = δ + K W (r - H δ_ab),

    δ being the solution (the estimate is the linearisation point retracted by δ).
    From the two columns of a and b, every node's new marginal and δ come in one
    vectorised pass, and any new column in a few small products, without factorising.
    """

    def __init__(self, columns: CovarianceColumns, a: int, b: int, jacobian: np.ndarray,
                 rhs: np.ndarray, delta_ab: np.ndarray) -> None:
        """``columns`` and ``delta_ab`` (δ of a and b, stacked) describe the state before;
        ``jacobian`` is (3, 6), the blocks of a and b."""
        self._gain, self._inverse = closure_link(columns, a, b, jacobian)  # K, W
        self._correction = self._inverse @ (rhs - jacobian @ delta_ab)
        self.columns = columns.after_closure(self._gain, self._inverse)

    def marginals(self, before: np.ndarray) -> np.ndarray:
        """(n, 3, 3) marginals after the factor, from ``before``, those of the same state
        as the columns."""
        blocks = self._gain.reshape(-1, POSE_DIM, POSE_DIM)
        weighted = (self._gain @ self._inverse).reshape(-1, POSE_DIM, POSE_DIM)
        return before - weighted @ blocks.transpose(0, 2, 1)  # K_k W K_kᵀ per node k

    def marginal(self, node: int, before: np.ndarray) -> np.ndarray:
        """``node``'s marginal after the factor, from the one before."""
        block = self._gain[rows_of(node)]
        return before - block @ self._inverse @ block.T

    def delta(self, before: np.ndarray) -> np.ndarray:
        """(n, 3) solution after the factor, from ``before``, the one of the same state."""
        return before + (self._gain @ self._correction).reshape(-1, POSE_DIM)

    def node_delta(self, node: int, before: np.ndarray) -> np.ndarray:
        """``node``'s δ after the factor, from the one before."""
        return before + self._gain[rows_of(node)] @ self._correction


def odometry_link(jacobian: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A new node y's odometry factor on (x, y), whitened Jacobian [H_x, H_y]: H_y⁻¹,
    the transition F = -H_y⁻¹ H_x and the noise covariance Q = H_y⁻¹ H_y⁻ᵀ."""
    on_x, on_y = jacobian[:, :POSE_DIM], jacobian[:, POSE_DIM:]
    on_y_inverse = np.linalg.inv(on_y)
    return on_y_inverse, -on_y_inverse @ on_x, on_y_inverse @ on_y_inverse.T


def closure_link(columns: CovarianceColumns, a: int, b: int, jacobian: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A loop closure's gain K = Σ[:, ab] Hᵀ ((3n, 3)) and W = (H Σ_ab Hᵀ + I)⁻¹, from
    the columns before it (``ClosureUpdate``)."""
    gain = (columns.column_for_update(a) @ jacobian[:, :POSE_DIM].T
            + columns.column_for_update(b) @ jacobian[:, POSE_DIM:].T)
    rows = np.r_[rows_of(a), rows_of(b)]
    return gain, np.linalg.inv(jacobian @ gain[rows] + np.eye(POSE_DIM))


def rows_of(node: int) -> slice:
    """The rows (or columns) of ``node``'s pose in the stacked covariance."""
    return slice(POSE_DIM * node, POSE_DIM * (node + 1))
