"""Reader and writer of the dataset folder format.

A folder holds ``meta.json`` (format, version, optional labels), ``frames.jsonl`` (one
frame record per line, ``mapping.frame_json``) and optional ``images/``. Frames are read
lazily (``iter_frames``), so a long recording streams; ``iter_records`` reports bad
records instead of stopping. The format: docs/datasets.md.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from mapping.dataset.errors import DatasetError
from mapping.dataset.records import Record, claimed_index, strict_frames
from mapping.frame import Frame
from mapping.frame_json import RecordError, frame_from_record, frame_to_record

FORMAT = "credalmap-tour"
VERSION = 1
META = "meta.json"
FRAMES = "frames.jsonl"


@dataclass(frozen=True)
class DatasetInfo:
    labels: tuple[str, ...] | None = None


def read_info(folder: str | os.PathLike[str]) -> DatasetInfo:
    path = Path(folder) / META
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as error:
        raise DatasetError(str(path), "missing: a dataset folder needs meta.json") from error
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DatasetError(str(path), f"not valid JSON ({error})") from error
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise DatasetError(str(path), f'"format" must be "{FORMAT}"')
    if meta.get("version") != VERSION:
        raise DatasetError(str(path), f"unsupported version {meta.get('version')!r}; "
                                      f"this reader knows version {VERSION}")
    labels = meta.get("labels")
    if labels is not None and (not isinstance(labels, list)
                               or not all(isinstance(x, str) for x in labels)):
        raise DatasetError(str(path), '"labels" must be a list of strings')
    return DatasetInfo(tuple(labels) if labels is not None else None)


def iter_records(folder: str | os.PathLike[str]) -> Iterator[Record]:
    """Every line of frames.jsonl, parsed, bad ones included (in order, no order checks).

    The strict reader (``iter_frames``) and readers that skip corrupt frames share this
    one parser; undecodable bytes become replacement characters, hence a bad record.
    """
    read_info(folder)
    path = Path(folder) / FRAMES
    try:
        handle = path.open(encoding="utf-8", errors="replace")
    except FileNotFoundError as error:
        raise DatasetError(str(path), "missing: a dataset folder needs frames.jsonl") from error
    with handle:
        for line_number, line in enumerate(handle, start=1):
            if line.strip():
                yield _parsed(f"{path}:{line_number}", line)


def _parsed(where: str, line: str) -> Record:
    try:
        record = json.loads(line)
    except json.JSONDecodeError as error:
        return Record(f"{where}:{error.colno}", None, f"not valid JSON ({error.msg})")
    try:
        frame = frame_from_record(record)
    except RecordError as error:
        return Record(where, None, str(error), claimed_index(record))
    return Record(where, frame, index=frame.index)


def iter_frames(folder: str | os.PathLike[str]) -> Iterator[Frame]:
    """The frames in order, one at a time; the first bad record raises ``DatasetError``.
    Image paths stay relative to the folder."""
    return strict_frames(iter_records(folder))


def write_folder(
    folder: str | os.PathLike[str], frames: Iterable[Frame],
    labels: Sequence[str] | None = None,
) -> None:
    """Write a dataset folder; images given as bytes are stored under images/."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    meta = {"format": FORMAT, "version": VERSION}
    if labels is not None:
        meta["labels"] = list(labels)
    (root / META).write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    with (root / FRAMES).open("w", encoding="utf-8") as handle:
        for frame in frames:
            record = frame_to_record(frame)
            if isinstance(frame.image, bytes):
                record["image"] = _store_image(root, frame.index, frame.image)
            handle.write(json.dumps(record) + "\n")


def _store_image(root: Path, index: int, data: bytes) -> str:
    extension = ".png" if data.startswith(b"\x89PNG") else ".jpg"
    relative = f"images/{index:06d}{extension}"
    (root / "images").mkdir(exist_ok=True)
    (root / relative).write_bytes(data)
    return relative
