"""From detections to what classification consumes: counts and ``ObjectEvidence``.

A detection with confidence c below ``sure_confidence`` is soft evidence with the
likelihood-ratio interval [(1 + u) / 2, u], u = 1 / (1 - c); from it on, hard evidence
(``likelihood=None``). Why this interval: docs/design.md §4.4.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from credal.objects import ObjectEvidence
from perception.detector import Detection, Detector, DetectorParams
from perception.errors import PerceptionInputError
from perception.library import TemplateLibrary


@dataclass(frozen=True)
class EvidencePolicy:
    """``sure_confidence``: the confidence from which a detection is hard evidence.
    0.7 is reached by clean, unoccluded views with dozens of inliers (see the
    confidence formula in ``perception.detector``)."""

    sure_confidence: float = 0.7

    def __post_init__(self) -> None:
        if not 0.0 < self.sure_confidence <= 1.0:
            raise PerceptionInputError(
                f"sure_confidence must be in (0, 1], got {self.sure_confidence}")


def likelihood_interval(confidence: float, policy: EvidencePolicy) -> tuple[float, float] | None:
    """The likelihood-ratio interval of a detection, or None for hard evidence."""
    if not 0.0 <= confidence <= 1.0:
        raise PerceptionInputError(f"confidence must be in [0, 1], got {confidence}")
    if confidence >= policy.sure_confidence:
        return None
    upper = 1.0 / (1.0 - confidence)
    return ((1.0 + upper) / 2.0, upper)


def to_evidence(
    detections: Iterable[Detection], policy: EvidencePolicy | None = None
) -> list[ObjectEvidence]:
    """One ``ObjectEvidence`` per detection, in the same order."""
    policy = policy or EvidencePolicy()
    return [
        ObjectEvidence(d.concept, likelihood_interval(d.confidence, policy)) for d in detections
    ]


def counts(detections: Iterable[Detection]) -> Counter[str]:
    """How many instances of each concept were detected."""
    return Counter(d.concept for d in detections)


def objects_from_image(
    library: TemplateLibrary,
    image_path: str | Path,
    *,
    params: DetectorParams | None = None,
    policy: EvidencePolicy | None = None,
) -> list[ObjectEvidence]:
    """The objects detected in one image file, as evidence for classification.

    Raises a specific ``perception.errors.ImageError`` for a bad image file.
    """
    return to_evidence(Detector(library, params).detect_file(image_path), policy)
