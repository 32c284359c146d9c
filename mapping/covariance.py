"""Joint marginal covariances of a state's poses from one sparse factorisation.

``ISAM2.jointMarginalCovariance`` of two nodes far apart in the Bayes tree costs
milliseconds per pair (at 1000 nodes about 10 ms: it eliminates the path between them),
and the filter asks for one per validated proposal. The joint of nodes a and b is also
the (a, b) rows of covariance columns Σ e_a and Σ e_b, Σ = Λ^{-1}, and a column is one
solve with a factorisation of the information matrix Λ = AᵀA. A is the Jacobian of the
state's factors, whitened and linearised at iSAM2's linearisation point, which is the
linear system iSAM2's Bayes tree holds: the result is iSAM2's own joint up to rounding
(the tests compare them). Factorising costs 5-45 ms at 1000 nodes (the more loop
closures, the more fill-in), and a column is then two triangular solves (up to about
1 ms). A state factorises only when it has no columns to update: a new node
(``after_new_node``) or a loop closure (``ClosureUpdate``) updates the columns exactly,
so factorisations come after iSAM2 relinearises or after ``MAX_COLUMN_UPDATES``
(``mapping.particle``) updates.
"""

from __future__ import annotations

from collections.abc import Callable

import gtsam
import numpy as np
import scipy.linalg.lapack
import scipy.sparse
import scipy.sparse.linalg

POSE_DIM = 3


class CovarianceColumns:
    """Columns of the covariance of a state's poses, cached per node: from a sparse
    factorisation (``factorised``), or from another state's columns and one more factor
    (``ClosureUpdate``, ``after_new_node``)."""

    def __init__(self, solve: Callable[[int], np.ndarray], depth: int = 0) -> None:
        self._solve = solve
        self._columns: dict[int, np.ndarray] = {}
        self.depth = depth
        """How many updates lie between these columns and their factorisation."""

    @classmethod
    def factorised(cls, isam: gtsam.ISAM2, node_count: int) -> CovarianceColumns:
        """Columns of ``isam``'s covariance by solves with its information matrix."""
        linear = isam.getFactorsUnsafe().linearize(isam.getLinearizationPoint())
        # columns in the order of the sorted keys, i.e. of the nodes 0, 1, ...
        rows, columns, values = linear.sparseJacobian_()
        size = POSE_DIM * node_count
        inside = columns <= size  # the last column (size + 1) is the right-hand side
        jacobian = scipy.sparse.csc_matrix(
            (values[inside], (rows[inside].astype(int) - 1, columns[inside].astype(int) - 1)),
            shape=(int(rows.max()), size))
        information = (jacobian.T @ jacobian).tocsc()
        factor = scipy.sparse.linalg.splu(
            information, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
            options={"SymmetricMode": True})

        def solve(node: int) -> np.ndarray:
            unit = np.zeros((size, POSE_DIM))
            unit[_rows(node)] = np.eye(POSE_DIM)
            return factor.solve(unit)

        return cls(solve)

    def column(self, node: int) -> np.ndarray:
        """(3 * node_count, 3): the covariance of every pose with ``node``'s (cached)."""
        if node not in self._columns:
            self._columns[node] = self._solve(node)
        return self._columns[node]

    def column_for_update(self, node: int) -> np.ndarray:
        """The column for columns derived from these: cached here only if asked here,
        so that a chain of updated columns does not keep one copy per link."""
        cached = self._columns.get(node)
        return self._solve(node) if cached is None else cached

    def joint(self, a: int, b: int) -> np.ndarray:
        """(6, 6) joint covariance of the poses of nodes a and b, in that order."""
        rows = np.r_[_rows(a), _rows(b)]
        joint = np.hstack([self.column(a)[rows], self.column(b)[rows]])
        return 0.5 * (joint + joint.T)

    def after_new_node(self, factor: gtsam.NonlinearFactor,
                       linearisation_point: gtsam.Values) -> CovarianceColumns:
        """The columns once a new node y joins by ``factor`` on (x, y) alone (odometry).

        With the factor's whitened Jacobian [H_x, H_y], y = F x + noise in the linear
        system, F = -H_y^{-1} H_x and noise covariance Q = (H_yᵀ H_y)^{-1}; marginalising
        y out gives back the old system, so old entries stay and the new ones are
        Σ[y, k] = F Σ[x, k] and Σ[y, y] = F Σ[x, x] Fᵀ + Q. Exact in the linear system,
        so valid when iSAM2 relinearised nothing in that update (the caller checks).
        """
        x, y = factor.keys()
        jacobian = factor.linearize(linearisation_point).jacobian()[0]
        on_x, on_y = jacobian[:, :POSE_DIM], jacobian[:, POSE_DIM:]
        transition = -np.linalg.solve(on_y, on_x)
        noise = np.linalg.inv(on_y.T @ on_y)

        def solve(node: int) -> np.ndarray:
            if node == y:
                with_x = self.column_for_update(x) @ transition.T
                return np.vstack([with_x, transition @ with_x[_rows(x)] + noise])
            column = self.column_for_update(node)
            return np.vstack([column, transition @ column[_rows(x)]])

        return CovarianceColumns(solve, self.depth + 1)


class ClosureUpdate:
    """A factor between two existing nodes a and b (a loop closure), added to a state's
    linear system: the new marginals, columns and solution, from the old columns.

    With the factor's whitened Jacobian H and right-hand side r (linearised at iSAM2's
    linearisation point), the information matrix gains the rank-3 term HᵀH, so
    (Woodbury, the Kalman update) with K = Σ[:, ab] Hᵀ and W = (H Σ_ab Hᵀ + I)^{-1}:

        Σ' = Σ - K W Kᵀ,        δ' = δ + K W (r - H δ_ab),

    δ being the solution (iSAM2's delta: its estimate is the linearisation point
    retracted by δ). From the two columns of a and b, every node's new marginal comes
    in one vectorised pass instead of one ``marginalCovariance`` per node, and any new
    column, or a node's new δ, in a few small products, without building the new iSAM2
    or factorising. Exact in the linear system, so it is iSAM2's result when iSAM2
    relinearises nothing in that update (up to its wildfire threshold on δ).
    """

    def __init__(self, columns: CovarianceColumns, factor: gtsam.NonlinearFactor,
                 linearisation_point: gtsam.Values, delta: Callable[[int], np.ndarray]
                 ) -> None:
        """``columns`` and ``delta`` (node -> its δ) describe the state before."""
        a, b = factor.keys()
        jacobian, rhs = factor.linearize(linearisation_point).jacobian()
        self._before_columns, self._before_delta = columns, delta
        self._gain = np.hstack([columns.column_for_update(a),
                                columns.column_for_update(b)]) @ jacobian.T  # K, (3n, 3)
        rows = np.r_[_rows(a), _rows(b)]
        self._inverse = np.linalg.inv(jacobian @ self._gain[rows] + np.eye(POSE_DIM))  # W
        self._correction = self._inverse @ (rhs - jacobian @ np.r_[delta(a), delta(b)])
        self.columns = CovarianceColumns(self._column, columns.depth + 1)

    def marginals(self, before: np.ndarray) -> np.ndarray:
        """(n, 3, 3) marginals after the factor, from ``before``, those of the same state
        as the columns."""
        blocks = self._gain.reshape(-1, POSE_DIM, POSE_DIM)
        return before - np.einsum("kab,bc,kdc->kad", blocks, self._inverse, blocks)

    def delta(self, node: int) -> np.ndarray:
        """``node``'s δ after the factor."""
        return self._before_delta(node) + self._gain[_rows(node)] @ self._correction

    def _column(self, node: int) -> np.ndarray:
        gain = self._gain
        return (self._before_columns.column_for_update(node)
                - gain @ (self._inverse @ gain[_rows(node)].T))


def all_marginals(isam: gtsam.ISAM2, node_count: int) -> np.ndarray:
    """(n, 3, 3) marginal covariances of every node, in one top-down pass over a Bayes
    tree of the state's linear system.

    ``ISAM2.marginalCovariance`` computes each node's marginal on its own, through the
    cliques between the node and the root; on a map with many loop closures (large
    cliques) that costs up to a millisecond per node. A clique's conditional
    R x_F + S x_S = d (whitened) gives the joint of its frontal and separator variables
    from the separator's, which lies inside the parent clique's joint:

        Σ_FS = -G Σ_SS,   Σ_FF = R^{-1} R^{-T} - Σ_FS Gᵀ,   G = R^{-1} S,

    so the joints of all cliques, root first, cost one small dense product each. The
    tree is a fresh multifrontal elimination of the factors linearised at iSAM2's
    linearisation point, the system iSAM2's own tree holds: the marginals are iSAM2's up
    to rounding (the tests compare them).
    """
    linear = isam.getFactorsUnsafe().linearize(isam.getLinearizationPoint())
    tree = linear.eliminateMultifrontal()
    joints: dict[int, tuple[list[int], np.ndarray]] = {}
    marginals = np.empty((node_count, POSE_DIM, POSE_DIM))
    for node in range(node_count):
        path = []  # cliques from this node's up to the first one already done
        clique = tree[node]
        while clique is not None and clique.conditional().firstFrontalKey() not in joints:
            path.append(clique)
            clique = None if clique.isRoot() else clique.parent()
        for clique in reversed(path):  # root first
            conditional = clique.conditional()
            keys, joint = _clique_joint(conditional, clique, joints)
            joints[conditional.firstFrontalKey()] = (keys, joint)
            frontals = conditional.R().shape[0] // POSE_DIM
            for i, key in enumerate(keys[:frontals]):
                marginals[key] = joint[_rows(i), _rows(i)]
    return marginals


def _clique_joint(
    conditional: gtsam.GaussianConditional, clique: gtsam.GaussianBayesTreeClique,
    joints: dict[int, tuple[list[int], np.ndarray]],
) -> tuple[list[int], np.ndarray]:
    """The joint covariance of a clique's frontal and separator variables, from its
    parent's joint (already in ``joints``)."""
    keys = list(conditional.keys())
    r_inverse, info = scipy.linalg.lapack.dtrtri(conditional.R(), lower=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular conditional of node {keys[0]}")
    size = r_inverse.shape[0]
    if len(keys) == size // POSE_DIM:  # a root
        return keys, r_inverse @ r_inverse.T
    parent_keys, parent_joint = joints[clique.parent().conditional().firstFrontalKey()]
    position = {key: i for i, key in enumerate(parent_keys)}
    rows = (POSE_DIM * np.array([position[key] for key in keys[size // POSE_DIM:]])[:, None]
            + np.arange(POSE_DIM)).ravel()
    separator = parent_joint[np.ix_(rows, rows)]
    gain = r_inverse @ conditional.S()
    cross = -gain @ separator
    joint = np.empty((size + len(rows), size + len(rows)))
    joint[:size, :size] = r_inverse @ r_inverse.T - cross @ gain.T
    joint[:size, size:] = cross
    joint[size:, :size] = cross.T
    joint[size:, size:] = separator
    return keys, joint


def _rows(node: int) -> slice:
    """The rows (or columns) of ``node``'s pose in the stacked covariance."""
    return slice(POSE_DIM * node, POSE_DIM * (node + 1))
