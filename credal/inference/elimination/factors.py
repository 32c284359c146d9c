"""Credal factors: a finite set of non-negative tables over binary variables.

A ``Factor`` stands for every table its parameters can take at the vertices of their
credal sets (one table per vertex combination, a "version"). Variable elimination with
such sets multiplies and sums them version by version, and ``prune`` drops the versions
no bound can need.

Why pruning keeps the bounds exact: the posterior P(q=1 | e) of a choice of versions is
N / (N + N') with N = Σ_s m(s) R1(s) and N' = Σ_s m(s) R0(s), where m is the chosen
version of one factor and R1, R0 ≥ 0 come from the other factors' choices. For any fixed
choice of the others this is a ratio of two linear functions of m, so over the convex
cone spanned by the versions it is largest and smallest on an extreme ray: a version
that is a non-negative combination of other versions is never needed, and a version
that is a multiple of another one is that one (the scale cancels). When q itself is in
the factor's scope, the split is known: a version whose q=1 entries are all smaller and
whose q=0 entries are all larger than another's (after scaling) never gives a larger
posterior, so it is dropped for the upper bound (and the converse for the lower).
A version that is zero everywhere gives the evidence probability zero under that vertex,
where the conditional bounds are undefined: that is an error, never pruned silently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls
from scipy.spatial import ConvexHull, QhullError

from credal.inference.elimination.budget import check
from credal.inference.errors import ImpossibleEvidenceError

ROUND = 12
"""Versions equal to this many decimals (after scaling to sum one) are one version."""
RANK_TOLERANCE = 1e-10
"""Singular values below this (relative) span no direction of the versions' hull."""
HULL_DIMENSION = 6
"""Up to this affine dimension the extreme rays come from Qhull; above it from
non-negative least-squares fits."""
MAX_COMPARED = 2048
MAX_PRUNE_WORK = 2**30
"""Beyond this many versions, or versions² x table cells, the dominance test (which
compares every pair of versions) is skipped."""
IN_CONE = 1e-10
"""A version this close (Euclidean, versions scaled to sum one) to the hull of the
others is dropped: the bounds move by about as much."""


@dataclass(frozen=True)
class Factor:
    """Tables over ``scope``: ``tables[v]`` is version v, flattened in C order over the
    scope's axes (the first variable most significant)."""

    scope: tuple[int, ...]
    tables: np.ndarray

    @property
    def versions(self) -> int:
        return int(self.tables.shape[0])

    def grid(self) -> np.ndarray:
        """The tables as a (versions, 2, ..., 2) array, one axis per scope variable."""
        return self.tables.reshape((self.versions,) + (2,) * len(self.scope))


def factor(scope: tuple[int, ...], tables: np.ndarray) -> Factor:
    """A factor with its tables as a float (versions, 2**len(scope)) array."""
    return Factor(tuple(scope), np.asarray(tables, dtype=float).reshape(-1, 2 ** len(scope)))


def _aligned(f: Factor, scope: tuple[int, ...]) -> np.ndarray:
    """f's tables as (versions, ...) with one axis per variable of ``scope`` (size 1 where
    f does not depend on it)."""
    present = [v for v in scope if v in f.scope]
    grid = np.transpose(f.grid(), [0] + [1 + f.scope.index(v) for v in present])
    return grid.reshape((f.versions,) + tuple(2 if v in f.scope else 1 for v in scope))


def product(a: Factor, b: Factor) -> Factor:
    """Every version of a times every version of b."""
    scope = a.scope + tuple(v for v in b.scope if v not in a.scope)
    tables = _aligned(a, scope)[:, None] * _aligned(b, scope)[None, :]
    return Factor(scope, tables.reshape(a.versions * b.versions, 2 ** len(scope)))


def sum_out(f: Factor, variable: int) -> Factor:
    """Σ over ``variable``, version by version."""
    axis = f.scope.index(variable)
    tables = f.grid().sum(axis=axis + 1)
    return Factor(f.scope[:axis] + f.scope[axis + 1 :], tables.reshape(f.versions, -1))


def restrict(f: Factor, variable: int, value: int) -> Factor:
    """The tables at ``variable`` = ``value``."""
    axis = f.scope.index(variable)
    tables = np.take(f.grid(), value, axis=axis + 1)
    return Factor(f.scope[:axis] + f.scope[axis + 1 :], tables.reshape(f.versions, -1))


def prune(
    f: Factor,
    query: int | None = None,
    sense: str | None = None,
    hull: bool = True,
    deadline: float | None = None,
) -> Factor:
    """The versions some bound may need (module docstring), each scaled to sum one.

    ``query``/``sense`` ("lower" or "upper"): the query variable and the bound sought,
    which allow the dominance test when the query is in the scope. ``hull=False`` skips
    the search for extreme rays (for sets known to have few others, such as a
    conditional's own vertices). Past ``deadline`` (``budget.now()``) the search raises
    ``OutOfTime``.
    """
    totals = f.tables.sum(axis=1)
    if not np.all(totals > 0):
        raise ImpossibleEvidenceError(
            "the evidence has probability zero under some extreme point of the credal "
            "set, so its conditional bounds are undefined"
        )
    points = f.tables / totals[:, None]
    rounded = np.ascontiguousarray(np.round(points, ROUND) + 0.0)  # -0.0 is 0.0
    rows = rounded.view(np.dtype((np.void, rounded.itemsize * rounded.shape[1]))).ravel()
    points = points[np.sort(np.unique(rows, return_index=True)[1])]
    comparable = len(points) <= MAX_COMPARED and len(points) ** 2 * points.shape[1] <= (
        MAX_PRUNE_WORK)
    if comparable and len(points) > 1 and query in f.scope and sense is not None:
        points = points[_undominated(points, f.scope.index(query), len(f.scope), sense,
                                     deadline)]
    if hull and len(points) > 2:
        points = points[_extreme(points, deadline)]
    return Factor(f.scope, points)


def _undominated(
    points: np.ndarray, axis: int, arity: int, sense: str, deadline: float | None
) -> np.ndarray:
    """Indices of versions not dominated for ``sense`` (module docstring).

    j dominates i when some α > 0 makes α·j ≥ i on the entries that raise the bound and
    α·j ≤ i on the others: max(i/j over the first) ≤ min(i/j over the second), where 0/0
    constrains nothing. Of versions dominating each other, the first is kept.
    """
    grid = points.reshape((len(points),) + (2,) * arity)
    raising = 1 if sense == "upper" else 0
    up = np.take(grid, raising, axis=axis + 1).reshape(len(points), -1)
    down = np.take(grid, 1 - raising, axis=axis + 1).reshape(len(points), -1)
    dominated = np.zeros((len(points), len(points)), dtype=bool)  # [i, j]: j dominates i
    rows = max(1, 2**22 // (len(points) * up.shape[1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        for start in range(0, len(points), rows):
            check(deadline)
            i_up, i_down = up[start : start + rows, None], down[start : start + rows, None]
            low = np.where((i_up == 0) & (up[None] == 0), 0.0, i_up / up[None]).max(axis=2)
            high = np.where((i_down == 0) & (down[None] == 0), np.inf,
                            i_down / down[None]).min(axis=2)
            dominated[start : start + rows] = (low <= high) & (high > 0) & (low < np.inf)
    np.fill_diagonal(dominated, False)
    earlier = np.tri(len(points), k=-1, dtype=bool)  # [i, j]: j < i
    dropped = (dominated & (~dominated.T | earlier)).any(axis=1)
    return np.flatnonzero(~dropped)


def _extreme(points: np.ndarray, deadline: float | None) -> np.ndarray:
    """Indices of versions whose cone is the cone of all: the vertices of their hull on
    the simplex (the points sum to one), or a few more."""
    check(deadline)
    coordinates = _affine_coordinates(points)
    rank = coordinates.shape[1]
    if rank == 0:
        return np.array([0])
    if rank == 1:
        return np.unique([np.argmin(coordinates[:, 0]), np.argmax(coordinates[:, 0])])
    if len(points) <= rank + 1:
        return np.arange(len(points))
    if rank <= HULL_DIMENSION:
        try:
            return np.sort(ConvexHull(coordinates).vertices)
        except QhullError:
            pass  # a degenerate set Qhull cannot take: the least squares below can
    return _extreme_by_nnls(coordinates, deadline)


def _affine_coordinates(points: np.ndarray) -> np.ndarray:
    """The points' coordinates in an orthonormal basis of their affine hull, from the
    eigenvectors of the smaller of the Gram and the scatter matrix."""
    centered = points - points.mean(axis=0)
    small_gram = len(points) <= points.shape[1]
    matrix = centered @ centered.T if small_gram else centered.T @ centered
    eigenvalues, eigenvectors = np.linalg.eigh(matrix)
    eigenvalues, eigenvectors = eigenvalues[::-1], eigenvectors[:, ::-1]
    singular = np.sqrt(np.clip(eigenvalues, 0.0, None))
    rank = int(np.sum(singular > RANK_TOLERANCE * max(1.0, singular[0])))
    coordinates: np.ndarray = (
        eigenvectors[:, :rank] * singular[:rank]  # Gram eigenvectors scaled by the singulars
        if small_gram else centered @ eigenvectors[:, :rank]
    )
    return coordinates


def _extreme_by_nnls(coordinates: np.ndarray, deadline: float | None) -> np.ndarray:
    """Indices of a set of points whose hull holds every point.

    The points extreme along random directions are kept first; every other point, the
    farthest from the centre first, is kept only when a non-negative least-squares fit
    (with weights summing to one) cannot place it in the hull of those kept so far. A
    point dropped lies in the hull of points kept, so the hull never shrinks.
    """
    rng = np.random.default_rng(0)
    directions = rng.standard_normal((4 * coordinates.shape[1] + 8, coordinates.shape[1]))
    projections = coordinates @ directions.T
    keep = np.zeros(len(coordinates), dtype=bool)
    keep[projections.argmax(axis=0)] = True
    keep[projections.argmin(axis=0)] = True
    lifted = np.hstack([coordinates, np.ones((len(coordinates), 1))])  # the row Σλ = 1
    outward = np.argsort(-np.einsum("ij,ij->i", coordinates, coordinates))
    for count, i in enumerate(outward):
        if keep[i]:
            continue
        if count % 32 == 0:
            check(deadline)
        _, residual = nnls(lifted[keep].T, lifted[i])
        keep[i] = residual > IN_CONE
    return np.flatnonzero(keep)
