"""From request bodies to the evidence credal classification takes."""

from __future__ import annotations

from api.web.models import ObjectsIn
from credal.objects import ObjectEvidence


def evidence_of(body: ObjectsIn) -> dict[str, int] | list[ObjectEvidence]:
    """Counts stay counts (classification lifts them); detections become records."""
    if body.detections is not None:
        return [ObjectEvidence(d.label, d.likelihood) for d in body.detections]
    return dict(body.objects or {})
