"""Map quality measures on hand-worked cases."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.frame import Frame, FrameTruth
from mapping.metrics import (
    absolute_trajectory_error,
    label_accuracy,
    region_jaccard,
    topological_accuracy,
    true_topology,
)


def test_true_topology_from_places() -> None:
    places = [7, 3, 7, 5, 3]
    frames = [Frame(i, float(i), (0.0, 0.0, 0.0), truth=FrameTruth(0, "Hallway", p))
              for i, p in enumerate(places)]
    assert true_topology(frames) == (0, 1, 0, 3, 1)


def test_topological_accuracy_counts_stops_whose_place_is_exactly_right() -> None:
    truth = (0, 1, 0, 3, 1)
    # node 4 not joined to node 1: nodes 1 and 4 are both wrong, 0, 2, 3 right
    assert topological_accuracy((0, 1, 0, 3, 4), truth) == pytest.approx(3 / 5)
    assert topological_accuracy(truth, truth) == 1.0


def test_region_jaccard_by_hand() -> None:
    true_regions = [0, 0, 0, 1, 1, 2]
    # region 0 found as {0, 1}: J = 2/3; region 1 as {3, 4, 5}: J = 2/3; region 2: J = 1/3
    found = [[0, 1], [2], [3, 4, 5]]
    expected = (3 * 2 / 3 + 2 * 2 / 3 + 1 * 1 / 3) / 6
    assert region_jaccard(found, true_regions) == pytest.approx(expected)
    assert region_jaccard([[0, 1, 2], [3, 4], [5]], true_regions) == 1.0


def test_label_accuracy() -> None:
    assert label_accuracy(["Office", "Hallway", "Office"], ["Office", "Office", "Office"]) == \
        pytest.approx(2 / 3)


def test_ate_ignores_a_rigid_motion_of_the_whole_map() -> None:
    rng = np.random.default_rng(4)
    actual = np.column_stack([rng.normal(size=(20, 2)) * 5, np.zeros(20)])
    angle = 0.7
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = actual.copy()
    moved[:, :2] = actual[:, :2] @ rotation.T + [3.0, -2.0]
    assert absolute_trajectory_error(moved, actual) == pytest.approx(0.0, abs=1e-9)


def test_ate_of_a_known_offset_pattern() -> None:
    actual = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [2.0, 2.0, 0.0]])
    # corners pushed outwards by 0.1 along the diagonals: no rigid motion undoes that
    centre = actual[:, :2].mean(axis=0)
    estimated = actual.copy()
    offsets = actual[:, :2] - centre
    estimated[:, :2] += 0.1 * offsets / np.linalg.norm(offsets, axis=1, keepdims=True)
    assert absolute_trajectory_error(estimated, actual) == pytest.approx(0.1)
