"""The stored form of an observation keeps doubtful detections and nothing else new."""

from __future__ import annotations

import json

from api.service.observations import map_objects_of
from api.web.bodies import payload_of
from api.web.models import ObservationIn
from credal.objects import ObjectEvidence

ODOMETRY = {"x": 1.0, "y": 2.0, "theta": 0.5}


def stored(body: dict) -> dict:
    """The payload as the log holds it (JSON), read back."""
    return json.loads(json.dumps(payload_of(ObservationIn.model_validate(body))))


def test_counts_are_stored_as_they_always_were() -> None:
    payload = stored({"odometry": ODOMETRY, "objects": {"Chair": 2}})
    assert payload == {"odometry": [1.0, 2.0, 0.5], "objects": {"Chair": 2}, "relative": [],
                       "timestamp": None, "label_text": None}
    assert map_objects_of(payload) == {"Chair": 2}


def test_sure_detections_are_stored_as_their_counts() -> None:
    payload = stored({"odometry": ODOMETRY, "detections": [{"label": "Chair"}] * 2})
    assert "detections" not in payload
    assert map_objects_of(payload) == {"Chair": 2}


def test_doubtful_detections_replay_as_the_same_evidence() -> None:
    detections = [{"label": "Chair", "likelihood": [1.5, 3.0]}, {"label": "Board"}]
    payload = stored({"odometry": ODOMETRY, "detections": detections})
    assert payload["objects"] == {"Chair": 1, "Board": 1}
    assert map_objects_of(payload) == [ObjectEvidence("Chair", (1.5, 3.0)),
                                       ObjectEvidence("Board")]
