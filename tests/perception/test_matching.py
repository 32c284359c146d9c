"""RANSAC's early stop: the iteration bound, and that it still finds the models it must."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception.matching import RansacParams, fit_homography, iterations_to_find


def test_iteration_bound_by_hand() -> None:
    # 12 inliers among 20 points, 4-point samples: p = C(12,4)/C(20,4) = 495/4845;
    # (1 - p)^k <= 0.005 first at k = ceil(ln 0.005 / ln(1 - p)) = 50.
    assert iterations_to_find(20, 12, 4, 0.995) == 50
    p = 495 / 4845
    assert (1 - p) ** 50 <= 0.005 < (1 - p) ** 49
    # 2-point samples of 12 among 12: every sample is all-inlier
    assert iterations_to_find(12, 12, 2, 0.995) == 1
    # impossible asks need no search at all
    assert iterations_to_find(10, 12, 4, 0.995) == 0
    assert iterations_to_find(20, 3, 4, 0.995) == 0


def test_bound_grows_as_the_inlier_share_falls() -> None:
    bounds = [iterations_to_find(n, 12, 4, 0.995) for n in (12, 20, 40, 80)]
    assert bounds == sorted(bounds) and bounds[0] == 1
    assert bounds[-1] > 100 * bounds[1]  # 80 points: p = 495 / 1581580, ~17000 iterations


def _planar_matches(rng: np.random.Generator, inliers: int, outliers: int):
    homography = np.array([[0.9, 0.1, 30.0], [-0.05, 1.1, 12.0], [1e-4, -2e-4, 1.0]])
    source = rng.uniform(0, 300, (inliers + outliers, 2))
    ones = np.column_stack([source, np.ones(len(source))]) @ homography.T
    target = ones[:, :2] / ones[:, 2:]
    target[inliers:] = rng.uniform(0, 300, (outliers, 2))  # wrong matches
    return source, target


def test_early_stop_still_finds_a_model_with_the_needed_inliers() -> None:
    rng = np.random.default_rng(5)
    params = RansacParams()
    found = 0
    trials = 40
    for _ in range(trials):
        source, target = _planar_matches(rng, inliers=12, outliers=8)
        fit = fit_homography(source, target, params, needed=12)
        found += fit is not None and int(fit[1][:12].sum()) == 12
    # each trial misses with probability <= 0.005 (plus RANSAC's own refinement)
    assert found >= trials - 2, found


def test_too_few_points_for_the_needed_inliers_is_no_model() -> None:
    rng = np.random.default_rng(6)
    source, target = _planar_matches(rng, inliers=10, outliers=0)
    assert fit_homography(source, target, RansacParams(), needed=12) is None
    assert fit_homography(source, target, RansacParams()) is not None


@pytest.mark.parametrize("confidence", [0.9, 0.995])
def test_bound_matches_a_simulation(confidence: float) -> None:
    # Draw 4-point samples from 20 points of which 12 are inliers; the share of runs
    # of `bound` samples with no all-inlier one must stay near 1 - confidence.
    rng = np.random.default_rng(7)
    bound = iterations_to_find(20, 12, 4, confidence)
    runs = 400
    misses = 0
    for _ in range(runs):
        samples = np.argsort(rng.random((bound, 20)), axis=1)[:, :4]
        misses += not np.any(np.all(samples < 12, axis=1))
    expected = runs * (1 - math.comb(12, 4) / math.comb(20, 4)) ** bound
    assert misses <= expected + 4 * math.sqrt(expected + 1)
