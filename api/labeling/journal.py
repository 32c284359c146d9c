"""The per-frame results of a run, appended to a file in the output folder as they come.

One JSON object per line: a header with the run's fingerprint, then one ``FrameResult``
per line, each batch written, flushed and fsynced before the run goes on. Opening it again
keeps the complete lines, cuts a half-written last one and hands back the results; a
journal of other inputs is refused (docs/design.md §8.8).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path

from api.labeling.errors import LabelingError
from api.labeling.perceive import FrameResult

JOURNAL_NAME = "frames.jsonl"


class Journal:
    """Results already computed (``results``) and an append-only file for new ones."""

    def __init__(self, path: Path, fingerprint: str) -> None:
        self.path = path
        self.results: dict[int, FrameResult] = {}
        good_length = self._load(fingerprint)
        self._handle = path.open("r+b" if path.exists() else "wb")
        self._handle.truncate(good_length)
        self._handle.seek(good_length)
        if good_length == 0:
            self._write([{"fingerprint": fingerprint}])

    def append(self, results: Iterable[FrameResult]) -> None:
        batch = list(results)
        self._write([r.to_json() for r in batch])
        self.results.update((r.index, r) for r in batch)

    def close(self) -> None:
        self._handle.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _write(self, records: list[dict]) -> None:
        data = "".join(json.dumps(r) + "\n" for r in records)
        self._handle.write(data.encode("utf-8"))
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def _load(self, fingerprint: str) -> int:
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
                        "ontology or templates); use another --out folder or delete this file"
                    )
            else:
                try:
                    result = FrameResult.from_json(record)
                except (KeyError, TypeError, ValueError, AttributeError):
                    break
                self.results[result.index] = result
            length += len(line)
        return length


def _record(line: bytes) -> dict | None:
    """The JSON object of a complete line, or None for a cut-off or garbled one."""
    if not line.endswith(b"\n"):
        return None
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    return record if isinstance(record, dict) else None
