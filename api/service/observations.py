"""The stored form of an observation: plain JSON that replays into the same map state.

``objects`` always holds the counts. ``detections`` (label and likelihood bounds per
detected object) is there only when some detection was doubtful: sure detections act
exactly as their counts, so observations without doubt are stored as they always were,
and logs written before detections were kept replay unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from api.service.classifier import Evidence, counts_of
from credal.objects import ObjectEvidence
from mapping.filter import StepInfo
from mapping.frame import Pose, RelativeMeasurement
from mapping.topological_map import TopologicalMap


def observed_evidence(objects: Mapping[str, int] | None,
                      detections: Sequence[ObjectEvidence] | None) -> Evidence:
    """What was seen, as classification takes it: counts stay counts (classification
    lifts them); detections stay one record each."""
    if detections is not None:
        return list(detections)
    return dict(objects or {})


def observation_payload(odometry: Pose, evidence: Evidence,
                        relative: Sequence[RelativeMeasurement], timestamp: float | None,
                        label_text: str | None) -> dict[str, Any]:
    """Everything replay needs, with defaults made explicit so that replay never depends
    on a default that a later release might change."""
    payload: dict[str, Any] = {
        "odometry": list(odometry),
        "objects": counts_of(evidence),
        "relative": [
            {"target": m.target, "pose": list(m.pose), "sigmas": list(m.sigmas)}
            for m in relative
        ],
        "timestamp": timestamp,
        "label_text": label_text,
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


def observe_stored(topological_map: TopologicalMap, payload: Mapping[str, Any],
                   image: bytes | None) -> StepInfo:
    """Step the map by a stored observation (``TopologicalMap.observe``'s errors)."""
    return topological_map.observe(
        tuple(payload["odometry"]),
        map_objects_of(payload),
        [RelativeMeasurement(m["target"], tuple(m["pose"]), tuple(m["sigmas"]))
         for m in payload["relative"]],
        image=image,
        timestamp=payload["timestamp"],
    )
