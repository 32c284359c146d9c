"""Closed-form interval messages of deterministic AND / OR gates, O(k) per gate.

(A NOT is compiled as a one-parent CPT with exact rows, see ``plan``.)

A gate reading m iid copies of parent i (lifting) is a gate over all copies. In log space
the OR is 1 - exp(Σ m_i log(1-π_i)) and the AND exp(Σ m_i log π_i); both are monotone
in every π_i, so their bounds come from the endpoints. The message to one copy of parent
i needs the product over every other copy: a sum of the log terms with weights
``others_matrix`` (or exclusive prefix and suffix sums for wide gates) gives it without
division, so π = 0 or 1 (log = -inf) is safe.

λ to one copy of parent i, with q (r) the probability that the other copies make the
OR true (the AND true):  OR: Λ / (1 + (Λ-1) q);  AND: 1 + (Λ-1) r.
Each is increasing in Λ and monotone in q (r), so the two endpoints of each suffice.

As in ``likelihood``, log 0 = -inf is an ordinary value: the engine runs these under
``np.errstate(all="ignore")`` once per query.
"""

from __future__ import annotations

import numpy as np

from credal.inference.likelihood import log_ratio
from credal.network import FloatArray

MATRIX_UP_TO = 32
"""Gates with at most this many (padded) parents sum "the other copies" with one batched
matrix product; wider ones with prefix and suffix sums (a k x k matrix per gate would
grow quadratically)."""

LOG_ZERO = -1e300
"""Stands for log 0 inside the matrix product (0 · -inf would be NaN); exp of any sum
that contains it is exactly 0, like exp(-inf)."""


def _log_terms(pi: FloatArray, kind_or: bool) -> FloatArray:
    """log(1-π) for OR, log π for AND (-inf where that factor is zero)."""
    return np.log1p(-pi) if kind_or else np.log(pi)


def gate_pi_bounds(kind_or: bool, multiplicity: FloatArray, pi: FloatArray) -> FloatArray:
    """(G, 2) bounds of P(OR=1) or P(AND=1) from (G, k, 2) parent bounds."""
    total: FloatArray = (multiplicity[..., None] * _log_terms(pi, kind_or)).sum(axis=1)
    return -np.expm1(total) if kind_or else np.exp(total)


def others_matrix(multiplicity: FloatArray) -> FloatArray | None:
    """(G, k, k) weights W[g, i, j] = m_gj - [i = j]: row i of W @ terms sums every copy
    but one copy of parent i. None for gates wider than ``MATRIX_UP_TO``."""
    k = multiplicity.shape[1]
    if k > MATRIX_UP_TO:
        return None
    return multiplicity[:, None, :] - np.eye(k)


def _others(terms: FloatArray, multiplicity: FloatArray, matrix: FloatArray | None) -> FloatArray:
    """For each slot i (axis 1) of (G, k, 2) terms: Σ_{k≠i} m_k t_k + (m_i - 1) t_i."""
    if matrix is not None:
        return matrix @ np.maximum(terms, LOG_ZERO)
    # exclusive prefix and suffix sums: no subtraction, so -inf never meets +inf
    weighted = multiplicity[..., None] * terms
    zero = np.zeros_like(weighted[:, :1])
    before = np.cumsum(np.concatenate((zero, weighted[:, :-1]), axis=1), axis=1)
    after = np.cumsum(np.concatenate((zero, weighted[:, :0:-1]), axis=1), axis=1)[:, ::-1]
    extra = (multiplicity - 1)[..., None]
    own = extra * np.where(extra > 0, terms, 0.0)  # no 0 · -inf
    return before + after + own


def gate_lambda_bounds(
    kind_or: bool,
    multiplicity: FloatArray,
    matrix: FloatArray | None,
    lam1: FloatArray,
    lam0: FloatArray,
    pi: FloatArray,
) -> FloatArray:
    """(G, k, 2) bounds of log Λ to one copy of every parent slot.

    ``matrix`` is ``others_matrix(multiplicity)``; ``lam1``/``lam0`` are (G, 2): the split
    of the gate's Λ⁻ and Λ⁺; ``pi`` is (G, k, 2).
    """
    # log of the others' product at both π endpoints: (G, k, 1, π endpoint)
    rest = _others(_log_terms(pi, kind_or), multiplicity, matrix)[:, :, None]
    l1 = lam1[:, None, :, None]  # (G, 1, Λ endpoint, 1)
    l0 = lam0[:, None, :, None]
    # expm1 keeps q = -expm1(rest) accurate when it is tiny; the sign goes on the small λ
    if kind_or:  # message λ1 / (λ1 q + λ0 (1-q)), with 1-q = exp(rest)
        ratio = log_ratio(l1, -l1 * np.expm1(rest) + l0 * np.exp(rest))
    else:  # message (λ1 r + λ0 (1-r)) / λ0, with r = exp(rest)
        ratio = log_ratio(l1 * np.exp(rest) - l0 * np.expm1(rest), l0)
    corners = ratio.reshape(ratio.shape[0], ratio.shape[1], 4)  # (G, k, Λ x π endpoints)
    bounds = np.empty(corners.shape[:2] + (2,))
    corners.min(axis=2, out=bounds[..., 0])
    corners.max(axis=2, out=bounds[..., 1])
    return bounds
