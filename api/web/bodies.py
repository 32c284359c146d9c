"""From request bodies (``api.web.models``) to the plain data the service takes."""

from __future__ import annotations

from typing import Any

from api.service.classifier import Evidence
from api.service.errors import BadRequest
from api.service.observations import observation_payload, observed_evidence
from api.web.models import ObjectsIn, ObservationIn, Pose2D, PoseIn
from credal.objects import ObjectEvidence
from mapping.frame import Pose, RelativeMeasurement


def evidence_of(body: ObjectsIn) -> Evidence:
    """The counts, or one ``ObjectEvidence`` per detection, of ``body``; ``BadRequest``
    naming a detection whose likelihood bounds are out of order."""
    for index, detection in enumerate(body.detections or ()):
        if detection.likelihood is not None and detection.likelihood[0] > detection.likelihood[1]:
            raise BadRequest(f"detections[{index}]: likelihood {list(detection.likelihood)} "
                             "must be [lower, upper] with lower <= upper")
    detections = (None if body.detections is None
                  else [ObjectEvidence(d.label, d.likelihood) for d in body.detections])
    return observed_evidence(body.objects, detections)


def payload_of(body: ObservationIn) -> dict[str, Any]:
    """The stored form of the observation ``body`` (``api.service.observations``)."""
    relative = [RelativeMeasurement(m.target, _pose(m.pose),
                                    (m.sigmas.x, m.sigmas.y, m.sigmas.theta))
                for m in body.relative]
    return observation_payload(_pose(body.odometry), evidence_of(body), relative,
                               body.timestamp, body.label_text)


def _pose(pose: PoseIn) -> Pose:
    """A pose in either form of the contract, as the map takes it."""
    if isinstance(pose, Pose2D):
        return (pose.x, pose.y, pose.theta)
    x, y, theta = pose
    return (x, y, theta)
