"""Detections -> ObjectEvidence: the documented mapping, its monotonicity, and counts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from credal.objects import ObjectEvidence
from perception.detector import Detection
from perception.likelihoods import EvidencePolicy, counts, likelihood_interval, to_evidence

POLICY = EvidencePolicy(sure_confidence=0.7)


def _detection(concept: str, confidence: float) -> Detection:
    return Detection(concept, Path("t.png"), np.zeros((4, 2)), 20, 0.5, confidence)


def test_hand_worked_values() -> None:
    assert likelihood_interval(0.0, POLICY) == (1.0, 1.0)
    assert likelihood_interval(0.5, POLICY) == pytest.approx((1.5, 2.0))
    assert likelihood_interval(0.6, POLICY) == pytest.approx((1.75, 2.5))
    assert likelihood_interval(0.7, POLICY) is None
    assert likelihood_interval(1.0, POLICY) is None


def test_both_ends_grow_with_confidence_and_stay_ordered() -> None:
    grid = np.linspace(0.0, 0.69, 70)
    intervals = np.array([likelihood_interval(c, POLICY) for c in grid])
    lower, upper = intervals[:, 0], intervals[:, 1]
    assert np.all(np.diff(lower) > 0) and np.all(np.diff(upper) > 0)
    assert np.all(lower >= 1.0) and np.all(lower <= upper)


def test_a_doubtful_detection_is_close_to_no_information() -> None:
    low, high = likelihood_interval(0.05, POLICY)
    assert 1.0 < low < high < 1.06


def test_out_of_range_confidence_is_refused() -> None:
    with pytest.raises(ValueError, match="confidence"):
        likelihood_interval(1.2, POLICY)
    with pytest.raises(ValueError, match="sure_confidence"):
        EvidencePolicy(sure_confidence=0.0)


def test_detections_become_evidence_in_order_and_are_counted() -> None:
    detections = [_detection("Chair", 0.9), _detection("Monitor", 0.5), _detection("Chair", 0.2)]
    assert to_evidence(detections, POLICY) == [
        ObjectEvidence("Chair", None),
        ObjectEvidence("Monitor", (1.5, 2.0)),
        ObjectEvidence("Chair", pytest.approx((1.125, 1.25))),
    ]
    assert counts(detections) == {"Chair": 2, "Monitor": 1}
