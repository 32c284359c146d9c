"""The Gaussian over a state's poses as the filter reads it: a linear system, updated
exactly one factor at a time, re-anchored on iSAM2 now and then (``mapping.solver``).

A ``PoseGaussian`` (immutable) is the linearisation point, the solution δ, every node's
marginal covariance, the covariance columns (``mapping.covariance``) and every factor's
whitened Jacobian. A new node is one exact Gaussian step, a loop closure the rank-3
Kalman update (``ClosureUpdate``), ``synced`` takes an iSAM2's point and δ. The updates
and the first-estimate Jacobians: docs/design.md §6.9.
"""

from __future__ import annotations

import gtsam
import numpy as np

from mapping.covariance import (
    MAX_COLUMN_UPDATES,
    POSE_DIM,
    ClosureUpdate,
    CovarianceColumns,
    odometry_link,
    rows_of,
)
from mapping.geometry import retract
from mapping.update import PoseUpdate
from ontology.errors import InternalError

LinearFactor = tuple[tuple[int, ...], np.ndarray]
"""A factor of the linear system: its keys and its whitened Jacobian (3 x 3 per key)."""


class PoseGaussian:
    """The linear-Gaussian model of a state's poses (see the module docstring).

    One made by a loop closure computes its δ and marginals from its parent's when
    first read, for all nodes at once (``delta``, ``marginals``) or, cheaper, for one
    (``node_delta``, ``marginal``: what gating a further closure within the step
    reads). One node's values always come from the same formula, whatever was read
    before, so results do not depend on what was looked at.
    """

    def __init__(self, point: np.ndarray, columns: CovarianceColumns,
                 factors: tuple[LinearFactor, ...], delta: np.ndarray | None = None,
                 marginals: np.ndarray | None = None,
                 closure: tuple[PoseGaussian, ClosureUpdate] | None = None) -> None:
        """Either ``delta`` and ``marginals``, or ``closure``: the parent and the loop
        closure that make this one."""
        self.point = read_only(point)
        """(n, 3) linearisation point, one (x, y, θ) row per node."""
        self.columns = columns
        self.factors = factors
        self._delta = None if delta is None else read_only(delta)
        self._marginals = None if marginals is None else read_only(marginals)
        self._closure = closure
        self._poses: np.ndarray | None = None

    @classmethod
    def empty(cls) -> PoseGaussian:
        return cls(np.zeros((0, POSE_DIM)), CovarianceColumns(0, _no_column), (),
                   np.zeros((0, POSE_DIM)), np.zeros((0, POSE_DIM, POSE_DIM)))

    @classmethod
    def restored(cls, point: np.ndarray, delta: np.ndarray, marginals: np.ndarray,
                 factors: tuple[LinearFactor, ...]) -> PoseGaussian:
        """The Gaussian ``before_closures`` gave these values (a snapshot's,
        ``mapping.snapshot``), its covariance columns rebuilt from its factors."""
        return cls(point, CovarianceColumns.rebuilt(factors), factors, delta, marginals)

    def before_closures(self) -> PoseGaussian:
        """The Gaussian this one's trailing loop closures were added to (itself when it
        was not made by a closure): one whose δ and marginals are arrays, not formulas
        over a parent's, so a snapshot stores them and re-adds the closures."""
        gaussian = self
        while gaussian._closure is not None:
            gaussian = gaussian._closure[0]
        return gaussian

    @property
    def node_count(self) -> int:
        return len(self.point)

    @property
    def delta(self) -> np.ndarray:
        """(n, 3) solution of the linear system, in each node's tangent space."""
        if self._delta is None:
            assert self._closure is not None
            parent, closure = self._closure
            self._delta = read_only(closure.delta(parent.delta))
        return self._delta

    @property
    def marginals(self) -> np.ndarray:
        """(n, 3, 3) marginal covariance of every node."""
        if self._marginals is None:
            assert self._closure is not None
            parent, closure = self._closure
            self._marginals = read_only(closure.marginals(parent.marginals))
        return self._marginals

    def node_delta(self, node: int) -> np.ndarray:
        if self._closure is None:
            return self.delta[node]
        parent, closure = self._closure
        return closure.node_delta(node, parent.node_delta(node))

    def marginal(self, node: int) -> np.ndarray:
        if self._closure is None:
            return self.marginals[node]
        parent, closure = self._closure
        return closure.marginal(node, parent.marginal(node))

    def poses(self) -> np.ndarray:
        """(n, 3) estimated (x, y, θ) of every node: the point retracted by δ (cached)."""
        if self._poses is None:
            self._poses = read_only(retract(self.point, self.delta))
        return self._poses

    def pose(self, node: int) -> gtsam.Pose2:
        """One node's estimate, by gtsam's own retraction (what ``poses`` vectorises)."""
        return gtsam.Pose2(*self.point[node]).retract(self.node_delta(node))

    def joint(self, a: int, b: int) -> np.ndarray:
        """(6, 6) joint covariance of nodes a and b, in that order: their marginals and
        the cross term from b's column alone (the gate asks with b the newest node,
        whose column is one short step from the last one)."""
        cross = self.columns.column(b)[rows_of(a)]
        return np.block([[self.marginal(a), cross], [cross.T, self.marginal(b)]])

    def after(self, update: PoseUpdate) -> PoseGaussian:
        """The Gaussian with one more factor (see the module docstring)."""
        new_node = update.new_node
        if new_node is None:
            return self._after_closure(update)
        if new_node != self.node_count:
            raise InternalError(f"update {update} adds node {new_node}, expected "
                                f"{self.node_count}")
        if update.second is None:
            return self._after_prior(update)
        return self._after_odometry(update)

    def synced(self, isam: gtsam.ISAM2) -> PoseGaussian:
        """This Gaussian with the linearisation point and δ of ``isam``, which holds
        the same factors (``mapping.solver``); the covariance stays."""
        point = gtsam.utilities.extractPose2(isam.getLinearizationPoint())
        delta = isam.getDelta().vector().reshape(-1, POSE_DIM)
        if point.shape != self.point.shape or delta.shape != self.delta.shape:
            raise InternalError(f"iSAM2 holds {len(point)} nodes, the Gaussian "
                                f"{self.node_count}")
        return PoseGaussian(point, self.columns, self.factors, delta, self.marginals)

    def _linearised(self, update: PoseUpdate, point: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """The update's factor linearised at ``point``: (whitened Jacobian, rhs)."""
        values = gtsam.Values()
        keys = (update.first,) if update.second is None else (update.first, update.second)
        for key in keys:
            values.insert(key, gtsam.Pose2(*point[key]))
        jacobian, rhs = update.factor().linearize(values).jacobian()
        return jacobian, rhs

    def _after_prior(self, update: PoseUpdate) -> PoseGaussian:
        if self.node_count != 0:
            raise InternalError(f"a prior on node {update.first} of a map with nodes")
        assert update.initial is not None
        point = np.array([update.initial], dtype=float)
        jacobian, rhs = self._linearised(update, point)
        inverse = np.linalg.inv(jacobian)
        factors = (((0,), jacobian),)
        return PoseGaussian(point, CovarianceColumns.factorised(factors, 1), factors,
                            (inverse @ rhs)[None, :], (inverse @ inverse.T)[None])

    def _after_odometry(self, update: PoseUpdate) -> PoseGaussian:
        x, y = update.first, update.second
        assert y is not None and update.initial is not None
        point = np.vstack([self.point, update.initial])
        jacobian, rhs = self._linearised(update, point)
        on_y_inverse, transition, noise = odometry_link(jacobian)
        delta = np.vstack([self.delta, transition @ self.delta[x] + on_y_inverse @ rhs])
        marginal = transition @ self.marginals[x] @ transition.T + noise
        factors = (*self.factors, ((x, y), jacobian))
        if self.columns.depth + 1 >= MAX_COLUMN_UPDATES:  # the chain is long: factorise
            columns = CovarianceColumns.factorised(factors, y + 1)
        else:
            columns = self.columns.after_new_node(x, y, transition, noise)
        return PoseGaussian(point, columns, factors, delta,
                            np.concatenate([self.marginals, marginal[None]]))

    def _after_closure(self, update: PoseUpdate) -> PoseGaussian:
        a, b = update.first, update.second
        assert b is not None
        if max(a, b) >= self.node_count:
            raise InternalError(f"loop closure {a} -> {b} in a map of {self.node_count} nodes")
        jacobian, rhs = self._linearised(update, self.point)
        closure = ClosureUpdate(self.columns, a, b, jacobian, rhs,
                                np.r_[self.node_delta(a), self.node_delta(b)])
        factors = (*self.factors, ((a, b), jacobian))
        return PoseGaussian(self.point, closure.columns, factors, closure=(self, closure))


def read_only(array: np.ndarray) -> np.ndarray:
    """The array, made read-only: shared by every state with this history."""
    array.flags.writeable = False
    return array


def _no_column(node: int) -> np.ndarray:
    raise IndexError(f"node {node} is not in an empty map")

