"""The distributable part of labeling: objects and place intervals of each frame.

A ``FrameTask`` is what a worker needs about one frame (its recorded objects and, when
there are templates, its encoded image); ``FramePerceiver`` turns a batch of tasks into
``FrameResult``s. Both are plain picklable data, so the same code runs in-process or in
any Dask worker. A frame that cannot be used gives a result with ``error`` set, so one
bad frame never loses its batch. Classification runs under a lock, detection in
parallel (docs/design.md §8.8).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from credal.classify import GroundingError, classify
from credal.inference import InferenceError
from credal.labels import label_intervals
from credal.objects import ObjectEvidence
from ontology.model import Ontology
from perception.detector import Detector
from perception.errors import PerceptionInputError
from perception.images import decode_gray
from perception.library import TemplateLibrary
from perception.likelihoods import counts, to_evidence

Intervals = dict[str, tuple[float, float]]

_CLASSIFY_LOCK = threading.Lock()


@dataclass(frozen=True)
class FrameTask:
    index: int
    objects: dict[str, int]
    image: bytes | None = None
    image_name: str = ""


@dataclass(frozen=True)
class FrameResult:
    """What perception and classification made of one frame.

    ``objects`` are the counts (detected, or recorded when the frame was not detected
    in); ``detections`` the detected objects with their likelihoods when some were
    doubtful (the map then takes them instead of the counts, so a doubtful detection
    moves a region's label less), else None; ``intervals`` are [lower, upper] per place
    concept; ``labels`` per region label (``credal.labels``: exclusive, what the map's
    Dirichlets range over); ``error`` says why the frame is unusable (then the other
    fields are empty).
    """

    index: int
    objects: dict[str, int]
    intervals: Intervals
    detected: bool = False
    error: str | None = None
    labels: Intervals = field(default_factory=dict)
    detections: tuple[ObjectEvidence, ...] | None = None

    @property
    def map_objects(self) -> dict[str, int] | tuple[ObjectEvidence, ...]:
        """What the map takes for this frame: its detections if kept, else its counts."""
        return self.objects if self.detections is None else self.detections

    def to_json(self) -> dict[str, Any]:
        record: dict[str, Any] = {"frame": self.index, "objects": self.objects,
                                  "intervals": {c: list(b) for c, b in self.intervals.items()},
                                  "labels": {c: list(b) for c, b in self.labels.items()},
                                  "detected": self.detected}
        if self.detections is not None:  # only when some detection was doubtful
            record["detections"] = [[d.label, None if d.likelihood is None
                                     else list(d.likelihood)] for d in self.detections]
        if self.error is not None:
            record["error"] = self.error
        return record

    @classmethod
    def from_json(cls, record: dict[str, Any]) -> FrameResult:
        return cls(
            index=int(record["frame"]),
            objects={str(k): int(v) for k, v in record["objects"].items()},
            intervals={str(c): (float(b[0]), float(b[1]))
                       for c, b in record["intervals"].items()},
            detected=bool(record.get("detected", False)),
            error=record.get("error"),
            labels={str(c): (float(b[0]), float(b[1]))
                    for c, b in record.get("labels", {}).items()},
            detections=None if "detections" not in record else tuple(
                ObjectEvidence(str(label), None if bounds is None
                               else (float(bounds[0]), float(bounds[1])))
                for label, bounds in record["detections"]),
        )


class FramePerceiver:
    """Detects (with a template library) or reads (without) objects, then classifies.

    The detector, whose FLANN index costs time to build, is made on first use in each
    process and is not pickled: a Dask worker builds its own once.
    """

    def __init__(self, ontology: Ontology, library: TemplateLibrary | None) -> None:
        self.ontology = ontology
        self.library = library
        self._detector: Detector | None = None
        self._detector_lock = threading.Lock()

    def __getstate__(self) -> dict[str, Any]:
        return {"ontology": self.ontology, "library": self.library}

    def __setstate__(self, state: dict[str, Any]) -> None:
        FramePerceiver.__init__(self, state["ontology"], state["library"])

    def perceive(self, tasks: Sequence[FrameTask]) -> list[FrameResult]:
        return [self.perceive_one(task) for task in tasks]

    def perceive_one(self, task: FrameTask) -> FrameResult:
        try:
            evidence, objects, detected = self._objects(task)
            with _CLASSIFY_LOCK:
                intervals = classify(self.ontology, evidence).intervals
                labels = label_intervals(self.ontology, evidence).intervals
        except (PerceptionInputError, GroundingError, InferenceError) as error:
            return FrameResult(task.index, {}, {}, error=str(error))
        doubtful = None
        if not isinstance(evidence, dict) and any(d.likelihood is not None for d in evidence):
            doubtful = tuple(evidence)
        return FrameResult(task.index, objects, intervals, detected, labels=labels,
                           detections=doubtful)

    def _objects(
        self, task: FrameTask
    ) -> tuple[list[ObjectEvidence] | dict[str, int], dict[str, int], bool]:
        """(evidence for classification, counts for the map, whether it was detected)."""
        if self.library is None or task.image is None:
            return task.objects, task.objects, False
        gray = decode_gray(task.image, task.image_name or f"frame {task.index}")
        detections = self._detector_built(self.library).detect(gray)
        return to_evidence(detections), dict(sorted(counts(detections).items())), True

    def _detector_built(self, library: TemplateLibrary) -> Detector:
        with self._detector_lock:
            if self._detector is None:
                self._detector = Detector(library)
            return self._detector


def perceive_batch(perceiver: FramePerceiver, tasks: Sequence[FrameTask]) -> list[FrameResult]:
    """Module-level entry point for Dask (tasks must be importable functions)."""
    return perceiver.perceive(tasks)
