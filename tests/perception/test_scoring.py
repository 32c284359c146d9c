"""Scoring detections against ground truth, on hand-made cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.detector import Detection
from perception.geometry import image_corners
from perception.synthetic.scenes import Instance
from perception.synthetic.scoring import Accuracy, score_scene

SQUARE = image_corners(100, 100)


def _truth(concept: str, dx: float) -> Instance:
    return Instance(concept, f"{concept}-1", SQUARE + [dx, 0], 1.0)


def _found(concept: str, dx: float) -> Detection:
    return Detection(concept, Path("t.png"), SQUARE + [dx, 0], 30, 0.8, 0.5)


def test_overlap_and_concept_decide_true_positives() -> None:
    truth = [_truth("Chair", 0), _truth("Chair", 300), _truth("Monitor", 600)]
    detections = [
        _found("Chair", 20),  # IoU 80/120 = 0.67: a hit
        _found("Chair", 360),  # IoU 40/160 = 0.25: a miss and a false positive
        _found("Table", 600),  # right place, wrong concept
    ]
    score = score_scene(truth, detections)
    assert (score.true_positives, score.false_positives, score.false_negatives) == (1, 2, 2)
    assert score.found == (True, False, False)
    assert not score.counts_exact


def test_one_detection_matches_one_instance_only() -> None:
    truth = [_truth("Chair", 0)]
    score = score_scene(truth, [_found("Chair", 0), _found("Chair", 5)])
    assert (score.true_positives, score.false_positives) == (1, 1)


def test_counts_can_be_exact_even_with_a_poor_box() -> None:
    score = score_scene([_truth("Chair", 0)], [_found("Chair", 70)])
    assert score.counts_exact and score.true_positives == 0


def test_totals() -> None:
    scores = [
        score_scene([_truth("Chair", 0)], [_found("Chair", 0)]),
        score_scene([_truth("Chair", 0), _truth("Chair", 300)], [_found("Chair", 0)]),
        score_scene([], [_found("Chair", 0)]),
        score_scene([], []),
    ]
    totals = Accuracy.of(scores)
    assert totals.precision == 2 / 3
    assert totals.recall == 2 / 3
    assert totals.count_accuracy == 2 / 4
    assert totals.scenes_with_detections == 3
    assert np.isclose(Accuracy.of([]).recall, 1.0)
