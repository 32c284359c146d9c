"""Opening a recorded tour by its path: a dataset folder or a ROS bag.

The kind is decided by the path alone (a folder with ``meta.json``; a ``.bag``, a
``.db3``/``.mcap`` file or a ROS2 bag folder). Items come out in order: a ``Frame``, or a
``Skipped`` for a record that cannot be read, so one bad record never costs the rest;
only a bag message that cannot be deserialised ends the bag (docs/design.md §8.8). A
bag's frames are its images, paired with detections records and odometry by their
stamps; ``Pairing`` counts how that went, for the report.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from api.labeling.errors import LabelingError
from mapping.dataset import (
    FRAMES,
    META,
    BagLayout,
    BagReading,
    BagTopicsError,
    DatasetError,
    Record,
    iter_bag_records,
    iter_records,
    read_info,
    read_layout,
)
from mapping.frame import Frame

BAG_SUFFIXES = frozenset({".bag", ".db3", ".mcap"})
ROS2_METADATA = "metadata.yaml"


@dataclass(frozen=True)
class Skipped:
    """A frame (or a record that may have been one) left out, and why.

    ``frame`` is None when the record was too broken to tell its index.
    """

    frame: int | None
    where: str
    reason: str


Item = Frame | Skipped


TOPIC_FLAGS = ("Choose the topics with --odom-topic, --image-topic (--image-type raw or "
               "compressed picks one of a camera's streams) and --detections-topic; in "
               "Python, LabelingOptions(topics=Topics(odometry=..., image=..., "
               "detections=..., image_type=...)).")


@dataclass
class Pairing:
    """How a bag's images paired with detections records and odometry: ``images`` in
    all, ``with_record`` of them with a record, ``alone`` labelled without one (from
    their pixels), ``unpaired`` skipped (no odometry in reach, or no record to label
    from); ``records_alone``: records with no image in reach, labelled from their
    recorded objects."""

    images: int = 0
    with_record: int = 0
    alone: int = 0
    unpaired: int = 0
    records_alone: int = 0

    def count(self, record: Record, require_records: bool) -> None:
        if "image" not in record.parts:
            self.records_alone += "record" in record.parts
            return
        self.images += 1
        self.with_record += "record" in record.parts
        if "odometry" not in record.parts or (require_records
                                              and "record" not in record.parts):
            self.unpaired += 1
        elif "record" not in record.parts:
            self.alone += 1


@dataclass(frozen=True)
class Dataset:
    """A recorded tour: where it is, what kind, the labels its ground truth uses (none
    named: the ontology's region labels are the map's), how many frames are expected
    (None when a bag's images and records pair up only as they are read), and for a bag
    its layout and how it is read."""

    path: Path
    kind: str
    labels: tuple[str, ...]
    records: int | None
    layout: BagLayout | None = None
    reading: BagReading | None = None

    def items(self, pairing: Pairing | None = None) -> Iterator[Item]:
        """Frames and skipped records, in recording order; a bag's pairing is counted
        into ``pairing`` as the items are read."""
        if self.kind == "folder":
            return _folder_items(self.path)
        return _bag_items(self.path, self.reading or BagReading(), pairing)

    def data_files(self) -> list[Path]:
        """The files the frames are read from (images aside): what a resumed run must
        find unchanged."""
        if self.kind == "folder":
            return [self.path / META, self.path / FRAMES]
        if self.path.is_file():
            return [self.path]
        return sorted(p for p in self.path.iterdir() if p.is_file())

    def where(self, frame: Frame) -> str:
        """How messages name a frame: its image file, or the dataset and index."""
        if isinstance(frame.image, str):
            return str(self.path / frame.image)
        return f"{self.path}, frame {frame.index}"

    def image_bytes(self, frame: Frame) -> bytes | None:
        """The frame's encoded image: bags carry bytes, folders a path relative to the
        folder. A missing file raises ``OSError`` (the caller skips the frame)."""
        if frame.image is None or isinstance(frame.image, bytes):
            return frame.image
        return (self.path / frame.image).read_bytes()


def open_dataset(path: str | Path, reading: BagReading | None = None) -> Dataset:
    """The dataset at ``path`` (a bag read as ``reading`` says); ``LabelingError`` when it
    is neither kind, or a bag without the topics a tour needs."""
    path = Path(path)
    if not path.exists():
        raise LabelingError(f"{path}: no such file or folder")
    if path.is_dir() and (path / META).exists():
        try:
            info = read_info(path)
        except DatasetError as error:
            raise LabelingError(str(error)) from error
        return Dataset(path, "folder", info.labels or (), _count_lines(path / FRAMES))
    bag = _bag_path(path)
    if bag is None:
        raise LabelingError(
            f"{path}: not a dataset: expected a folder with {META}, a .bag file, or a ROS2 "
            f"bag (a folder with {ROS2_METADATA}, or its .db3/.mcap file)"
        )
    reading = reading or BagReading()
    layout = _bag_layout(bag, reading)
    images, records = layout.image_count, layout.record_count
    expected = None if images and records else images or records
    return Dataset(bag, "bag", (), expected, layout, reading)


def _bag_path(path: Path) -> Path | None:
    if path.is_dir():
        return path if (path / ROS2_METADATA).exists() else None
    if path.suffix == ".bag":
        return path
    if path.suffix in BAG_SUFFIXES and (path.parent / ROS2_METADATA).exists():
        return path.parent
    return None


def _count_lines(path: Path) -> int:
    try:
        with path.open("rb") as handle:
            return sum(1 for line in handle if line.strip())
    except FileNotFoundError as error:
        raise LabelingError(f"{path}: missing: a dataset folder needs {FRAMES}") from error


def _bag_layout(bag: Path, reading: BagReading) -> BagLayout:
    """The bag's layout, checked against what the run needs: images to detect objects in
    when records are not required (there are templates), records when they are."""
    try:
        layout = read_layout(bag, reading.topics)
    except BagTopicsError as error:
        raise LabelingError(f"{error}\n{TOPIC_FLAGS}") from error
    except DatasetError as error:
        raise LabelingError(str(error)) from error
    topics = reading.topics
    if not reading.require_records and layout.image is None:
        raise LabelingError(f"{bag}: no image topic to detect objects in (the templates need "
                            f"images); the bag's topics:\n{layout.describe()}\n{TOPIC_FLAGS}")
    if reading.require_records and layout.detections is None:
        raise LabelingError(f"{bag}: no detections topic {topics.detections!r}: its images "
                            "can only be labelled by detecting objects in them, with "
                            f"--templates; the bag's topics:\n{layout.describe()}\n"
                            f"{TOPIC_FLAGS}")
    return layout


def _skipping(records: Iterator[Record]) -> Iterator[Item]:
    """Frames, and a ``Skipped`` for each bad record or frame out of order."""
    last_index = -1
    for record in records:
        if record.frame is None:
            yield Skipped(record.index, record.where, record.problem)
        elif record.frame.index <= last_index:
            problem = f"frame index {record.frame.index} does not come after frame {last_index}"
            yield Skipped(record.frame.index, record.where, problem)
        else:
            last_index = record.frame.index
            yield record.frame


def _folder_items(folder: Path) -> Iterator[Item]:
    return _skipping(iter_records(folder))


def _bag_items(path: Path, reading: BagReading, pairing: Pairing | None) -> Iterator[Item]:
    def counted() -> Iterator[Record]:
        for record in iter_bag_records(path, reading):
            if pairing is not None:
                pairing.count(record, reading.require_records)
            yield record

    records = _skipping(counted())
    while True:
        try:
            item = next(records)
        except StopIteration:
            return
        except DatasetError as error:
            yield Skipped(None, error.where, f"{error.reason} (the rest of the bag is not read)")
            return
        yield item
