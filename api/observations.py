"""The stored form of an observation: plain JSON that replays into the same map state.

``objects`` always holds the counts. ``detections`` (label and likelihood bounds per
detected object) is there only when some detection was doubtful: sure detections act
exactly as their counts, so observations without doubt are stored as they always were,
and logs written before detections were kept replay unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from api.evidence import evidence_of
from api.service.classifier import counts_of
from api.web.models import ObservationIn, Pose2D
from credal.objects import ObjectEvidence


def _triple(pose: Pose2D) -> list[float]:
    return [pose.x, pose.y, pose.theta]


def payload_of(body: ObservationIn) -> dict[str, Any]:
    """Everything replay needs, with defaults made explicit so that replay never depends
    on a default that a later release might change."""
    evidence = evidence_of(body)
    payload: dict[str, Any] = {
        "odometry": _triple(body.odometry),
        "objects": counts_of(evidence),
        "relative": [
            {"target": m.target, "pose": _triple(m.pose),
             "sigmas": [m.sigmas.x, m.sigmas.y, m.sigmas.theta]}
            for m in body.relative
        ],
        "timestamp": body.timestamp,
        "label_text": body.label_text,
    }
    if not isinstance(evidence, Mapping) and any(d.likelihood is not None for d in evidence):
        payload["detections"] = [
            {"label": d.label, "likelihood": None if d.likelihood is None else list(d.likelihood)}
            for d in evidence
        ]
    return payload


def map_objects_of(payload: Mapping[str, Any]) -> dict[str, int] | list[ObjectEvidence]:
    """What the map takes from a stored observation: its detections if it kept them, else
    its counts."""
    if "detections" not in payload:
        return payload["objects"]
    return [ObjectEvidence(d["label"], None if d["likelihood"] is None
                           else (float(d["likelihood"][0]), float(d["likelihood"][1])))
            for d in payload["detections"]]
