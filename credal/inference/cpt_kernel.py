"""Interval messages of interval-CPT nodes, batched over nodes with the same parent count.

Both messages are extremised over a box: every CPT row in [l, h], every parent's π in
[π⁻, π⁺] and the node's Λ in [Λ⁻, Λ⁺]. In each coordinate they are linear or
linear-fractional, hence monotone, so the extremes sit at vertices of the box, and the
kernels evaluate them at every vertex.

The work is evaluating multilinear polynomials Σ_u t(u) Π_i π_i(u_i) at all 2^k vertices
of the π box. A product transform does it in O(k 2^k) rather than the 4^k of a
(vertex × configuration) weight matrix: substitute one parent at a time, replacing its
value axis (u_i = 0/1) by an endpoint axis (π_i = π⁻/π⁺); after k substitutions the
array holds the polynomial at every vertex. That is still exact vertex enumeration, so
any parent count is handled: the 11 parents of the largest UAI benchmark node cost about
10^4 operations for π and 10^5 for its λ messages. (A dense weight matrix was measured
too: only for a handful of nodes with at most 3 parents is it faster, by tens of µs.)
"""

from __future__ import annotations

from functools import cache

import numpy as np
import numpy.typing as npt

from credal.inference.likelihood import log_ratio
from credal.network import FloatArray


def pi_bounds(rows: FloatArray, pi: FloatArray) -> FloatArray:
    """(G, 2) bounds of P(X=1 | evidence above) = Σ_u p(u) Π_i π_i(u_i).

    The coefficients of p(u) are non-negative, so the minimum takes every row at l and the
    maximum at h; what is left is a multilinear function of the π_i, extreme at a vertex.
    ``rows`` is (G, 2, 2^k): lower and upper CPT rows; ``pi`` is (G, k, 2): the bounds of
    the parents' π messages.
    """
    values = at_vertices(rows, pi)
    bounds = np.empty((rows.shape[0], 2))
    values[:, 0].min(axis=1, out=bounds[:, 0])
    values[:, 1].max(axis=1, out=bounds[:, 1])
    return np.clip(bounds, 0.0, 1.0, out=bounds)


def lambda_bounds(
    slot_rows: FloatArray, lam1: FloatArray, lam0: FloatArray, pi: FloatArray
) -> FloatArray:
    """(G, k, 2) bounds of log Λ_{X→U_i} for every parent slot i.

    With a = P(X=1 | U_i=1, other parents) and b = P(X=1 | U_i=0, ...), both multilinear in
    the other π_k, the message is (λ0 + (λ1-λ0) a) / (λ0 + (λ1-λ0) b). a and b read
    disjoint rows, so the extremes pair (a at l, b at h) or (a at h, b at l), depending on
    the sign of Λ-1; both pairs are feasible points, so taking min/max over both pairs,
    both Λ endpoints and all vertices of the other parents is exact without any sign test.
    ``slot_rows`` are the CPT rows laid out per slot (``slot_tables``); ``lam1``/``lam0``
    are (G, 2): the split of Λ⁻ and Λ⁺; ``pi`` is (G, k, 2).
    """
    a, b = _slot_polynomials(slot_rows, pi)
    lam1 = lam1[:, None, :, None, None]  # (G, slot, Λ endpoint, pair, vertex)
    lam0 = lam0[:, None, :, None, None]
    slope = lam1 - lam0
    ratio = log_ratio(lam0 + slope * a[:, :, None], lam0 + slope * b[:, :, None])
    ratio = ratio.reshape(ratio.shape[0], ratio.shape[1], -1)
    bounds = np.empty(ratio.shape[:2] + (2,))
    ratio.min(axis=2, out=bounds[..., 0])
    ratio.max(axis=2, out=bounds[..., 1])
    return bounds


def slot_tables(rows: FloatArray) -> FloatArray:
    """The (G, 2, 2^k) rows as (G, slot i, l/h, U_i, 2^(k-1)): for each parent slot, the
    rows reordered so that U_i's bit comes first and the other parents follow in order.

    Computed once per plan, so that a λ message needs the vertex transform over the other
    parents only, and a and b are the two halves of the U_i axis.
    """
    groups, _, size = rows.shape
    k = size.bit_length() - 1
    order, _ = _slot_layout(k)
    per_slot = rows[:, :, order]  # (G, l/h, slot, 2^k)
    return per_slot.transpose(0, 2, 1, 3).reshape(groups, k, 2, 2, size // 2)


NODES_LAST_FROM = 1024
"""Table size from which ``at_vertices`` moves the node axes last (measured crossover)."""


def at_vertices(table: FloatArray, ends: FloatArray) -> FloatArray:
    """Multilinear polynomials at every vertex of a box of parent probabilities.

    ``table`` is (..., R, 2^m): R polynomials, coefficients over the m parents'
    configurations (parent 0 most significant, the last fastest); ``ends`` is (..., m, 2):
    each parent's lower and upper probability, with the table's leading axes. The result
    has the table's shape, the bit of parent i in the last index now meaning π⁻ (0) or
    π⁺ (1).

    Each step replaces one parent's value axis (u_i = 0/1) by its endpoint axis. Large
    tables are transformed with the node axes last, so that numpy's inner loops run over
    whole groups of nodes: with the nodes first they are a few elements long and cost
    several times more. Small tables skip the two transposes, which cost more than that.
    """
    if table.size < NODES_LAST_FROM:
        return _transform_nodes_first(table, ends)
    return _transform_nodes_last(table, ends)


def _transform_nodes_first(table: FloatArray, ends: FloatArray) -> FloatArray:
    """``at_vertices`` in the table's own layout."""
    *lead, size = table.shape
    parents = ends.shape[-2]
    # endpoint weights of every parent, shaped to broadcast against (..., 2^i, 2, rest)
    weights = ends.reshape(
        ends.shape[:-2] + (1,) * (len(lead) - ends.ndim + 2) + (parents, 1, 2, 1)
    )
    complements = 1.0 - weights
    values = table
    for i in range(parents):
        split = values.reshape(*lead, 2**i, 2, 1, size >> (i + 1))
        w, c = weights[..., i, :, :, :], complements[..., i, :, :, :]
        values = (split[..., 0, :, :] * c + split[..., 1, :, :] * w).reshape(table.shape)
    return values


def _transform_nodes_last(table: FloatArray, ends: FloatArray) -> FloatArray:
    """``at_vertices`` on a copy with the configuration axis first and the node axes last."""
    *lead, size = table.shape
    parents = ends.shape[-2]
    shared = ends.ndim - 2  # leading axes that ``ends`` has too; the table's R axes follow
    axes = (len(lead), *range(shared, len(lead)), *range(shared))
    values = np.ascontiguousarray(table.transpose(axes))  # (2^m, R axes, shared axes)
    shape = values.shape
    first = np.moveaxis(ends, (-2, -1), (0, 1))  # (m, endpoint, shared axes)
    first = first.reshape((parents, 2, 1) + (1,) * (len(lead) - shared) + ends.shape[:-2])
    for i in range(parents):
        split = values.reshape((2**i, 2, size >> (i + 1)) + shape[1:])
        values = (split[:, :1] * (1.0 - first[i]) + split[:, 1:] * first[i]).reshape(shape)
    return values.transpose(np.argsort(axes))


@cache
def _slot_layout(k: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """For each slot i of k: the row order putting parent i's bit first, (k, 2^k), and
    the other parents in order, (k, k-1). Bits are row-major, parent 0 most significant."""
    bits = (np.arange(2**k)[:, None] >> np.arange(k - 1, -1, -1)[None, :]) & 1  # (2^k, k)
    others = np.array([[j for j in range(k) if j != i] for i in range(k)], dtype=np.intp)
    others = others.reshape(k, k - 1)
    weights = 2 ** np.arange(k - 2, -1, -1)  # of the others' bits in the new row index
    order = np.stack(
        [np.argsort(bits[:, i] * 2 ** (k - 1) + bits[:, others[i]] @ weights) for i in range(k)]
    )
    order.setflags(write=False)
    others.setflags(write=False)
    return order, others


def _slot_polynomials(slot_rows: FloatArray, pi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a and b of every slot at every vertex of the other parents, as (G, k, pair, 2^(k-1)).

    Pair 0 is (a at l, b at h), pair 1 (a at h, b at l). One vertex transform over the
    other parents' axes of every slot's table at once.
    """
    _, others = _slot_layout(pi.shape[1])
    values = at_vertices(slot_rows, pi[:, others])
    a = values[:, :, :, 1]  # a at l, a at h
    b = values[:, :, ::-1, 0]  # b at h, b at l
    return a, b
