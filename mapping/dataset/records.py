"""A reader's view of frame records: each one's frame, or why it holds none.

The records are JSON frames (``mapping.frame_json``): lines of ``frames.jsonl`` or the
detections messages of a bag.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from mapping.dataset.errors import DatasetError
from mapping.frame import Frame


@dataclass(frozen=True)
class Record:
    """One frame record as a reader found it: the frame it holds, or why it holds none.

    ``where`` is the file and line (or bag and time stamp); ``index`` is the index the
    record claims even when the rest of it is invalid, so a reader that skips bad frames
    can still say which frame it skipped.
    """

    where: str
    frame: Frame | None
    problem: str = ""
    index: int | None = None


def claimed_index(record: object) -> int | None:
    """The frame index a (possibly invalid) record claims, if it claims a usable one."""
    index = record.get("index") if isinstance(record, dict) else None
    return index if isinstance(index, int) and not isinstance(index, bool) else None


def strict_frames(records: Iterable[Record]) -> Iterator[Frame]:
    """The frames of ``records``, which must be numbered 0, 1, 2, ... in order; the first
    bad record raises ``DatasetError`` (readers that skip bad records read ``records``)."""
    for expected, record in enumerate(records):
        if record.frame is None:
            raise DatasetError(record.where, record.problem)
        if record.frame.index != expected:
            raise DatasetError(record.where, f"frame index {record.frame.index}, expected "
                                             f"{expected} (frames must be numbered 0, 1, 2, "
                                             "... in order)")
        yield record.frame
