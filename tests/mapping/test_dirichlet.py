"""Credal intervals -> Dirichlet pseudo-counts: the IDM closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.dirichlet import (
    IntervalError,
    conditioned,
    dirichlet_from_counts,
    idm_intervals,
    interval_point,
    pseudo_counts,
)

LABELS = ("Office", "Classroom", "Hallway", "Room")


def as_intervals(bounds: np.ndarray) -> dict[str, tuple[float, float]]:
    return {label: (float(lo), float(hi)) for label, (lo, hi) in zip(LABELS, bounds,
                                                                      strict=True)}


def test_idm_intervals_by_hand() -> None:
    # counts (3, 1, 0, 0), s = 2: n + s = 6
    bounds = idm_intervals([3, 1, 0, 0], strength=2.0)
    np.testing.assert_allclose(bounds, [[3 / 6, 5 / 6], [1 / 6, 3 / 6], [0, 2 / 6], [0, 2 / 6]])


@settings(max_examples=60, deadline=None)
@given(
    counts=st.lists(st.integers(0, 50), min_size=4, max_size=4),
    strength=st.floats(0.5, 10.0),
)
def test_idm_intervals_map_back_to_their_dirichlet(counts: list[int], strength: float) -> None:
    """counts -> IDM intervals -> pseudo-counts is Dirichlet(n_k + s/K), exactly."""
    bounds = idm_intervals(counts, strength)
    alpha = pseudo_counts(as_intervals(bounds), LABELS, strength, floor=0.0)
    np.testing.assert_allclose(alpha, dirichlet_from_counts(counts, strength), rtol=1e-9)
    # and the equivalent sample size is n: total strength n + s
    assert alpha.sum() == pytest.approx(sum(counts) + strength)


def test_vacuous_intervals_are_the_symmetric_prior() -> None:
    alpha = pseudo_counts({}, LABELS, strength=2.0)
    np.testing.assert_allclose(alpha, [0.5, 0.5, 0.5, 0.5])


def test_narrower_intervals_are_a_stronger_prior() -> None:
    wide = pseudo_counts({"Office": (0.2, 0.8), "Hallway": (0.0, 0.6)}, ("Office", "Hallway"))
    narrow = pseudo_counts({"Office": (0.55, 0.65), "Hallway": (0.35, 0.45)},
                           ("Office", "Hallway"))
    # widths 0.6 and 0.1: total strengths s/w = 2/0.6 and 2/0.1
    assert wide.sum() == pytest.approx(2 / 0.6)
    assert narrow.sum() == pytest.approx(2 / 0.1)
    # the point is l + tau (u - l) summing to one: tau = 0.8/1.2 (wide), 0.1/0.2 (narrow)
    np.testing.assert_allclose(wide / wide.sum(), [0.6, 0.4])
    np.testing.assert_allclose(narrow / narrow.sum(), [0.6, 0.4])


def test_point_lies_inside_coherent_intervals() -> None:
    lower, upper = np.array([0.1, 0.2, 0.0]), np.array([0.5, 0.6, 0.9])
    point = interval_point(lower, upper)
    assert point.sum() == pytest.approx(1.0)
    assert np.all(point >= lower - 1e-12) and np.all(point <= upper + 1e-12)


def test_intervals_below_one_are_conditioned_on_the_labels() -> None:
    """Upper bounds summing to 0.5: divide by 0.5, ratios kept, widths doubled."""
    bounds = np.array([[0.0, 0.3], [0.0, 0.15], [0.0, 0.05]])
    lower, upper = conditioned(bounds)
    np.testing.assert_allclose(upper, [0.6, 0.3, 0.1])
    np.testing.assert_allclose(lower, 0.0)
    alpha = pseudo_counts({"A": (0.0, 0.3), "B": (0.0, 0.15), "C": (0.0, 0.05)}, "ABC", 2.0)
    # mean width 1/3 -> total strength 6, point = conditioned uppers
    np.testing.assert_allclose(alpha, 6 * np.array([0.6, 0.3, 0.1]))


@pytest.mark.parametrize("bad", [(0.6, 0.4), (-0.1, 0.5), (0.2, 1.5), (float("nan"), 0.5)])
def test_bad_intervals_are_refused_with_the_label(bad: tuple[float, float]) -> None:
    with pytest.raises(IntervalError, match="Office"):
        pseudo_counts({"Office": bad}, LABELS)
