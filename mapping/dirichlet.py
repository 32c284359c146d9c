"""From credal intervals per label to Dirichlet pseudo-counts (the imprecise Dirichlet model).

Intervals are conditioned on "one of the labels", their mean width gives the strength
(n + s = s / w) and the single τ with Σ (l + τ (u - l)) = 1 gives the point, so that IDM
intervals map back exactly to their counts (``dirichlet_from_counts``). The steps and the
round trip: docs/design.md §5.2-5.4.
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
    lower, upper = conditioned(label_bounds(intervals, labels))
    return np.maximum(total_strength(lower, upper, strength) * interval_point(lower, upper),
                      floor)


def total_strength(lower: np.ndarray, upper: np.ndarray,
                   strength: float = DEFAULT_STRENGTH) -> float:
    """The Dirichlet's total strength n + s = s / w the intervals are worth (w their mean
    width), capped at ``MAX_TOTAL_STRENGTH``."""
    width = float(np.mean(upper - lower))
    return MAX_TOTAL_STRENGTH if width <= 0.0 else min(strength / width, MAX_TOTAL_STRENGTH)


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


def label_bounds(intervals: Mapping[str, Interval], labels: Sequence[str]) -> np.ndarray:
    """(K, 2) [lower, upper] per label, in ``labels``' order; a label absent from
    ``intervals`` is [0, 1]; ``IntervalError`` naming a label whose interval is not a
    probability interval."""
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
