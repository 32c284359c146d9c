"""Frames as JSON objects: the one encoding of the dataset folder format, the bag topics
and the map snapshots (``mapping.snapshot``).

A frame record has ``index``, ``timestamp``, ``odometry``, ``objects`` and optionally
``relative``, ``image`` (a path only: where image bytes travel is the writer's choice)
and ``truth``; in a bag, odometry and image come from their own topics. The record:
docs/datasets.md, "frames.jsonl".
"""

from __future__ import annotations

import math
from typing import Any

from mapping.errors import MappingError
from mapping.frame import Frame, FrameTruth, Pose, RelativeMeasurement
from ontology.errors import InputError


class RecordError(MappingError, InputError):
    """A record that is not a valid frame; the message names the field."""


def frame_to_record(frame: Frame, with_odometry: bool = True) -> dict[str, Any]:
    record: dict[str, Any] = {"index": frame.index, "timestamp": frame.timestamp}
    if with_odometry:
        record["odometry"] = list(frame.odometry)
    record["objects"] = dict(frame.objects)
    if frame.relative:
        record["relative"] = [
            {"target": m.target, "pose": list(m.pose), "sigmas": list(m.sigmas)}
            for m in frame.relative
        ]
    if isinstance(frame.image, str):
        record["image"] = frame.image
    if frame.truth is not None:
        truth: dict[str, Any] = {"region": frame.truth.region, "label": frame.truth.label,
                                 "place": frame.truth.place}
        if frame.truth.pose is not None:
            truth["pose"] = list(frame.truth.pose)
        record["truth"] = truth
    return record


def frame_from_record(
    record: Any, odometry: Pose | None = None, image: str | bytes | None = None
) -> Frame:
    """The frame of ``record``; ``odometry``/``image`` supply what a bag keeps elsewhere."""
    if not isinstance(record, dict):
        raise RecordError(f"a frame record is a JSON object, got {type(record).__name__}")
    index = _integer(record, "index")
    if index < 0:
        raise RecordError(f"index: must be >= 0, got {index}")
    return Frame(
        index=index,
        timestamp=_number(record.get("timestamp", index), "timestamp"),
        odometry=odometry if odometry is not None else _pose(record.get("odometry"),
                                                               "odometry"),
        objects=_objects(record.get("objects", {})),
        relative=tuple(_relative(m, index, i) for i, m in enumerate(record.get("relative", []))),
        image=image if image is not None else _optional_string(record.get("image"), "image"),
        truth=_truth(record["truth"]) if record.get("truth") is not None else None,
    )


def _integer(record: dict, key: str) -> int:
    value = record.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise RecordError(f"{key}: must be an integer, got {value!r}")
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise RecordError(f"{where}: must be a finite number, got {value!r}")
    return float(value)


def _pose(value: Any, where: str) -> Pose:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise RecordError(f"{where}: must be [x, y, theta], got {value!r}")
    x, y, theta = (_number(v, where) for v in value)
    return (x, y, theta)


def _objects(value: Any) -> dict[str, int]:
    if not isinstance(value, dict):
        raise RecordError(f"objects: must be an object of counts, got {value!r}")
    for name, count in value.items():
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise RecordError(f"objects.{name}: count must be an integer >= 0, got {count!r}")
    return dict(value)


def _relative(value: Any, index: int, position: int) -> RelativeMeasurement:
    where = f"relative[{position}]"
    if not isinstance(value, dict):
        raise RecordError(f"{where}: must be an object, got {value!r}")
    target = _integer(value, "target") if "target" in value else None
    if target is None or not 0 <= target < index:
        raise RecordError(f"{where}.target: must be an earlier frame 0..{index - 1}, "
                          f"got {value.get('target')!r}")
    sigmas = _pose(value.get("sigmas", [0.1, 0.1, 0.05]), f"{where}.sigmas")
    if min(sigmas) <= 0:
        raise RecordError(f"{where}.sigmas: must be positive, got {list(sigmas)}")
    return RelativeMeasurement(target, _pose(value.get("pose"), f"{where}.pose"), sigmas)


def _optional_string(value: Any, where: str) -> str | None:
    if value is not None and not isinstance(value, str):
        raise RecordError(f"{where}: must be a string, got {value!r}")
    return value


def _truth(value: Any) -> FrameTruth:
    if not isinstance(value, dict):
        raise RecordError(f"truth: must be an object, got {value!r}")
    label = value.get("label")
    if not isinstance(label, str):
        raise RecordError(f"truth.label: must be a string, got {label!r}")
    pose = _pose(value["pose"], "truth.pose") if value.get("pose") is not None else None
    return FrameTruth(_integer(value, "region"), label, _integer(value, "place"), pose)
