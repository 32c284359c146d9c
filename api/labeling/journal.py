"""Results of a run, appended to a file in the output folder as they come.

One JSON object per line: a header with the run's fingerprint, then one result per line,
flushed as it is written; ``Journal`` (the per-frame results) also fsyncs each batch
before the run goes on. Opening a journal again keeps the complete lines, cuts a
half-written last one and hands back the results; a journal of other inputs is refused
(docs/design.md §8.8).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Generic, TypeVar

from api.labeling.errors import LabelingError
from api.labeling.perceive import FrameResult

JOURNAL_NAME = "frames.jsonl"
T = TypeVar("T")


class JsonLines(Generic[T]):
    """The file: the records read back (``loaded``, by ``decode``; a line it cannot decode
    ends what is kept) and appending to it."""

    def __init__(self, path: Path, fingerprint: str, decode: Callable[[dict], T]) -> None:
        self.path = path
        self.loaded: list[T] = []
        good_length = self._load(fingerprint, decode)
        self._handle = path.open("r+b" if path.exists() else "wb")
        self._handle.truncate(good_length)
        self._handle.seek(good_length)
        if good_length == 0:
            self.write([{"fingerprint": fingerprint}], sync=True)

    def write(self, records: list[dict], sync: bool) -> None:
        """Append and flush; with ``sync`` also fsync (the data survives a power cut)."""
        data = "".join(json.dumps(r) + "\n" for r in records)
        self._handle.write(data.encode("utf-8"))
        self._handle.flush()
        if sync:
            os.fsync(self._handle.fileno())

    def close(self) -> None:
        if not self._handle.closed:
            os.fsync(self._handle.fileno())
            self._handle.close()

    def _load(self, fingerprint: str, decode: Callable[[dict], T]) -> int:
        """Read the complete, valid lines; returns the byte length they take."""
        if not self.path.exists():
            return 0
        data = self.path.read_bytes()
        length = 0
        for number, line in enumerate(data.splitlines(keepends=True), start=1):
            record = _record(line)
            if record is None:
                break
            if number == 1:
                if record.get("fingerprint") != fingerprint:
                    raise LabelingError(
                        f"{self.path}: holds results of a run with other inputs (dataset, "
                        "ontology, templates or settings); use another --out folder or "
                        "delete this file"
                    )
            else:
                try:
                    self.loaded.append(decode(record))
                except (KeyError, TypeError, ValueError, AttributeError):
                    break
            length += len(line)
        return length


class Journal:
    """Frame results already computed (``results``) and an append-only file for new ones."""

    def __init__(self, path: Path, fingerprint: str) -> None:
        self._lines = JsonLines(path, fingerprint, FrameResult.from_json)
        self.results: dict[int, FrameResult] = {r.index: r for r in self._lines.loaded}

    def append(self, results: Iterable[FrameResult]) -> None:
        batch = list(results)
        self._lines.write([r.to_json() for r in batch], sync=True)
        self.results.update((r.index, r) for r in batch)

    def close(self) -> None:
        self._lines.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def _record(line: bytes) -> dict | None:
    """The JSON object of a complete line, or None for a cut-off or garbled one."""
    if not line.endswith(b"\n"):
        return None
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    return record if isinstance(record, dict) else None
