"""From credal intervals per label to Dirichlet pseudo-counts (the imprecise Dirichlet model).

The imprecise Dirichlet model (IDM) with strength ``s`` turns ``n`` observations with
counts ``n_k`` over ``K`` labels into the probability intervals

    P(k) ∈ [n_k / (n + s), (n_k + s) / (n + s)],

every interval having the same width ``w = s / (n + s)``. Going the other way gives a
principled reading of any set of intervals as evidence: narrow intervals are worth many
observations, vacuous ones none. From intervals ``[l_k, u_k]``:

* conditioning: when the upper bounds sum below one, the intervals leave mass to "none
  of these labels" (the credal classifier does this: place concepts need objects to
  hold). The map's labels are exhaustive, so the intervals are conditioned on "one of
  the labels" by dividing both bounds by ``Σ u_k`` (exact for a precise distribution;
  it keeps every ratio), before reading widths. IDM intervals have ``Σ u_k >= 1`` and
  are left alone;
* width: ``w`` is the mean width ``mean(u_k - l_k)``, so the equivalent sample size is
  ``n = s (1 - w) / w`` and the Dirichlet's total strength is ``n + s = s / w``;
* point: ``p_k = l_k + τ (u_k - l_k)`` with the single ``τ`` that makes ``Σ p_k = 1``
  (clipped to [0, 1], then normalised, for incoherent intervals whose lower bounds sum
  above one or upper bounds below one, which happens when labels are not exclusive);
  when the intervals are coherent, ``p`` lies inside every one of them;
* pseudo-counts: ``α_k = (n + s) p_k``, floored at ``floor`` so each stays positive.

For IDM intervals this is exact: ``τ = 1/K`` and ``α_k = n_k + s/K``, the Dirichlet the
IDM reaches from the symmetric prior (``dirichlet_from_counts``), so counts -> intervals
-> pseudo-counts is a closed-form round trip.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mapping.errors import MapInputError

Interval = tuple[float, float]

DEFAULT_STRENGTH = 2.0
DEFAULT_FLOOR = 1e-3
MAX_TOTAL_STRENGTH = 1e4


class IntervalError(MapInputError):
    """Intervals that cannot be read as probabilities; the message names the label."""


def idm_intervals(counts: Sequence[float], strength: float = DEFAULT_STRENGTH) -> np.ndarray:
    """The IDM's intervals after observing ``counts``: rows ``[lower, upper]`` per label."""
    n_k = np.asarray(counts, dtype=float)
    total = n_k.sum() + strength
    return np.column_stack([n_k / total, (n_k + strength) / total])


def dirichlet_from_counts(
    counts: Sequence[float], strength: float = DEFAULT_STRENGTH
) -> np.ndarray:
    """The precise centre of the IDM: Dirichlet(n_k + s/K), from the symmetric prior."""
    n_k = np.asarray(counts, dtype=float)
    return n_k + strength / len(n_k)


def pseudo_counts(
    intervals: Mapping[str, Interval],
    labels: Sequence[str],
    strength: float = DEFAULT_STRENGTH,
    floor: float = DEFAULT_FLOOR,
) -> np.ndarray:
    """Dirichlet pseudo-counts α over ``labels`` (in that order) from intervals per label.

    A label absent from ``intervals`` is vacuous, [0, 1]: nothing is known about it.
    """
    lower, upper = conditioned(_bounds(intervals, labels))
    width = float(np.mean(upper - lower))
    total_strength = MAX_TOTAL_STRENGTH if width <= 0.0 else min(strength / width,
                                                                  MAX_TOTAL_STRENGTH)
    return np.maximum(total_strength * interval_point(lower, upper), floor)


def conditioned(bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) conditioned on "one of the labels" (see the module docstring)."""
    lower, upper = bounds[:, 0], bounds[:, 1]
    total = float(upper.sum())
    if 0.0 < total < 1.0:
        return lower / total, upper / total
    return lower, upper


def interval_point(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The distribution ``l + τ (u - l)`` that sums to one (see the module docstring)."""
    spread = float(np.sum(upper - lower))
    if spread <= 0.0:
        point = lower.copy()
    else:
        tau = min(max((1.0 - float(np.sum(lower))) / spread, 0.0), 1.0)
        point = lower + tau * (upper - lower)
    total = float(point.sum())
    if total <= 0.0:
        return np.full(len(lower), 1.0 / len(lower))
    return point / total


def _bounds(intervals: Mapping[str, Interval], labels: Sequence[str]) -> np.ndarray:
    if not labels:
        raise IntervalError("no labels: a Dirichlet needs at least one label")
    rows = []
    for label in labels:
        lower, upper = intervals.get(label, (0.0, 1.0))
        if not (0.0 <= lower <= upper <= 1.0):
            raise IntervalError(
                f"label {label!r}: interval [{lower}, {upper}] is not inside [0, 1] "
                "with lower <= upper"
            )
        rows.append((float(lower), float(upper)))
    return np.asarray(rows)
