"""Which topics of a bag make the tour: odometry, camera images, detections records.

``Topics`` names them (defaults: ``/odom``, the first of ``DEFAULT_IMAGE_TOPICS`` the bag
has, ``/detections``); ``BagLayout`` is what a bag offers for them, checked against its
own list of topics and types. A bag without what a tour needs raises ``BagTopicsError``,
which lists the bag's topics with their types so the right names are one look away.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mapping.dataset.bag_messages import IMAGE_TYPES, POSE_TYPES, STRING_TYPE, ImageType
from mapping.dataset.errors import DatasetError
from mapping.errors import MapInputError

DEFAULT_IMAGE_TOPICS = ("/camera/image/compressed", "/camera/image_raw/compressed",
                        "/camera/image_raw", "/camera/image")
"""Tried in this order when no image topic is named (a camera driver with image_transport
publishes ``image_raw`` and ``image_raw/compressed``)."""
WRITTEN_IMAGE_TOPICS: dict[ImageType, str] = {"compressed": "/camera/image/compressed",
                                              "raw": "/camera/image_raw"}


@dataclass(frozen=True)
class Topics:
    """The tour's topics. ``image`` None: the first of ``DEFAULT_IMAGE_TOPICS`` in the bag
    (of ``image_type`` when given); ``image_type`` None: the image topic's own type."""

    odometry: str = "/odom"
    detections: str = "/detections"
    image: str | None = None
    image_type: ImageType | None = None

    def __post_init__(self) -> None:
        if self.image_type not in (None, *IMAGE_TYPES.values()):
            raise MapInputError(f"image_type must be raw or compressed, got {self.image_type!r}")


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class BagLayout:
    """What the bag has for the tour: the odometry topic, the image topic (and its type)
    if any, the detections topic if any, every topic of the bag, and ``notes`` on what
    is left unread (image topics under other names)."""

    path: Path
    topics: tuple[TopicInfo, ...]
    odometry: TopicInfo
    image: TopicInfo | None
    image_type: ImageType | None
    detections: TopicInfo | None
    notes: tuple[str, ...] = ()

    @property
    def image_count(self) -> int:
        return self.image.count if self.image is not None else 0

    @property
    def record_count(self) -> int:
        return self.detections.count if self.detections is not None else 0

    def describe(self) -> str:
        return describe_topics(self.topics)


class BagTopicsError(DatasetError):
    """The bag lacks a topic the tour needs, or has it with the wrong type. ``problems``
    says which; ``listing`` is the bag's topics, one a line."""

    def __init__(self, path: Path, problems: Sequence[str], topics: Sequence[TopicInfo]
                 ) -> None:
        self.problems = tuple(problems)
        self.listing = describe_topics(topics)
        super().__init__(str(path), "; ".join(self.problems) + ". The bag's topics:\n"
                         + self.listing)


def describe_topics(topics: Sequence[TopicInfo]) -> str:
    if not topics:
        return "  (none)"
    width = max(len(t.name) for t in topics)
    type_width = max(len(t.msgtype) for t in topics)
    return "\n".join(f"  {t.name:<{width}}  {t.msgtype:<{type_width}}  {t.count} messages"
                     for t in sorted(topics, key=lambda t: t.name))


def bag_layout(path: Path, connections: Sequence[Any], topics: Topics) -> BagLayout:
    """The layout of an open bag (rosbags connections: ``topic``, ``msgtype``,
    ``msgcount``); ``BagTopicsError`` when it cannot make a tour."""
    found = _topics(connections)
    by_name = {t.name: t for t in found}
    problems: list[str] = []
    odometry = by_name.get(topics.odometry)
    if odometry is None:
        problems.append(f"no odometry topic {topics.odometry!r}")
    elif odometry.msgtype not in POSE_TYPES:
        problems.append(f"{odometry.name!r} is {odometry.msgtype}, not a pose "
                        f"({', '.join(POSE_TYPES)})")
    detections = by_name.get(topics.detections)
    if detections is not None and detections.msgtype != STRING_TYPE:
        problems.append(f"{detections.name!r} is {detections.msgtype}, not detections "
                        f"records ({STRING_TYPE})")
    image, image_problem, notes = _image_topic(found, by_name, topics)
    if image_problem:
        problems.append(image_problem)
    if detections is None and image is None and not image_problem:
        problems.append(f"no detections topic {topics.detections!r} and no image topic "
                        f"({', '.join(DEFAULT_IMAGE_TOPICS)} or one named)")
    if problems or odometry is None:  # no odometry is one of the problems
        raise BagTopicsError(path, problems, found)
    return BagLayout(path, found, odometry, image,
                     IMAGE_TYPES[image.msgtype] if image is not None else None, detections,
                     tuple(notes))


def _topics(connections: Sequence[Any]) -> tuple[TopicInfo, ...]:
    """One entry per topic (a ROS 1 bag may hold a topic in several connections)."""
    counts: dict[tuple[str, str], int] = {}
    for c in connections:
        counts[(c.topic, c.msgtype)] = counts.get((c.topic, c.msgtype), 0) + c.msgcount
    return tuple(TopicInfo(name, msgtype, count)
                 for (name, msgtype), count in sorted(counts.items()))


def _image_topic(
    found: Sequence[TopicInfo], by_name: dict[str, TopicInfo], topics: Topics
) -> tuple[TopicInfo | None, str, list[str]]:
    """(the image topic or None, a problem, notes)."""
    def wanted(topic: TopicInfo) -> bool:
        kind = IMAGE_TYPES.get(topic.msgtype)
        return kind is not None and topics.image_type in (None, kind)

    if topics.image is not None:
        image = by_name.get(topics.image)
        if image is None:
            return None, f"no image topic {topics.image!r}", []
        if not wanted(image):
            kind = f"{topics.image_type} image" if topics.image_type else "an image"
            return None, f"{image.name!r} is {image.msgtype}, not {kind} topic", []
        return image, "", []
    image = next((by_name[name] for name in DEFAULT_IMAGE_TOPICS
                  if name in by_name and wanted(by_name[name])), None)
    others = [t.name for t in found if wanted(t) and t is not image]
    notes = []
    if image is None and others:
        notes.append(f"images not read: the bag's image topics {others} have none of the "
                     "default names; name one to use it")
    return image, "", notes
