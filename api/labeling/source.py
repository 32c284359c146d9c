"""Opening a recorded tour by its path: a dataset folder or a ROS bag.

The kind is decided by the path alone (a folder with ``meta.json``; a ``.bag``, a
``.db3``/``.mcap`` file or a ROS2 bag folder). Items come out in order: a ``Frame``, or a
``Skipped`` for a record that cannot be read, so one bad record never costs the rest;
only a bag message that cannot be deserialised ends the bag (docs/design.md §8.8).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from api.labeling.errors import LabelingError
from mapping.dataset import (
    FRAMES,
    META,
    DatasetError,
    Record,
    iter_bag_records,
    iter_records,
    read_info,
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


@dataclass(frozen=True)
class Dataset:
    """A recorded tour: where it is, what kind, the labels its ground truth uses (none
    named: the ontology's region labels are the map's), how many records."""

    path: Path
    kind: str
    labels: tuple[str, ...]
    records: int

    def items(self) -> Iterator[Item]:
        """Frames and skipped records, in recording order."""
        if self.kind == "folder":
            return _folder_items(self.path)
        return _bag_items(self.path)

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


def open_dataset(path: str | Path) -> Dataset:
    """The dataset at ``path``; ``LabelingError`` when it is neither kind."""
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
    return Dataset(bag, "bag", (), _count_bag_records(bag))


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


def _count_bag_records(path: Path) -> int:
    """Detections messages in the bag (one per frame), read from its index."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    from mapping.dataset import Topics

    try:
        with AnyReader([path]) as reader:
            return sum(c.msgcount for c in reader.connections
                       if c.topic == Topics().detections)
    except (AnyReaderError, OSError) as error:
        raise LabelingError(f"{path}: not a readable ROS bag ({error})") from error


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


def _bag_items(path: Path) -> Iterator[Item]:
    records = _skipping(iter_bag_records(path))
    while True:
        try:
            item = next(records)
        except StopIteration:
            return
        except DatasetError as error:
            yield Skipped(None, error.where, f"{error.reason} (the rest of the bag is not read)")
            return
        yield item
