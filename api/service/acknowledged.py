"""What the service acknowledged, recorded outside SQLite: per map, how many observations
and language events it answered with success.

SQLite recovers from a damaged write-ahead log by dropping the damaged frames and all
after them, silently; only a record kept apart from the store can tell that writes
already answered 201 are gone (``api.service.damage`` compares the two at start). A
map's record is one small file, named by a digest of its id (nothing from a request
becomes a path), written after the commit and before the answer, and rewritten in place
at the same length: an update is one ``pwrite`` and one ``fdatasync``, with no change of
size or metadata to flush. Why: docs/design.md §8.9.
"""

from __future__ import annotations

import hashlib
import os
import threading
import zlib
from dataclasses import dataclass
from pathlib import Path

from api.service.errors import ServiceError
from ontology.errors import InputError

MAGIC = "credalmap-ack 1"
SUFFIX = ".ack"


@dataclass(frozen=True)
class Acknowledged:
    """A map (by id and creation time) and the writes to it answered with success."""

    map_id: str
    created: str
    observations: int
    language_events: int

    def encoded(self) -> bytes:
        """One line whose length depends on the id and creation time only, so the file
        of a map keeps its size; a CRC-32 at the end tells a torn or garbled record."""
        body = (f"{MAGIC} {self.observations:012d} {self.language_events:012d} "
                f"{self.created} {self.map_id}")
        return f"{body} {zlib.crc32(body.encode()):08x}\n".encode()


class UnreadableRecord(ServiceError, InputError):  # noqa: N818 - what reading found
    """A record file that is not a well-formed record: it cannot say what was
    acknowledged."""


def decoded(data: bytes) -> Acknowledged:
    """The record in ``data``; ``UnreadableRecord`` if it is torn, garbled or another
    format."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as error:
        raise UnreadableRecord("not ASCII") from error
    body, _, crc = text.rstrip("\n").rpartition(" ")
    if not text.endswith("\n") or f"{zlib.crc32(body.encode()):08x}" != crc:
        raise UnreadableRecord("checksum mismatch (torn or garbled)")
    parts = body.split(" ")
    if len(parts) != 6 or " ".join(parts[:2]) != MAGIC:
        raise UnreadableRecord("not a record of this format")
    return Acknowledged(parts[5], parts[4], int(parts[2]), int(parts[3]))


class Acknowledgements:
    """The records of one service, one file per map in ``folder``. Thread-safe; a map's
    writers are serialised by the map's lock already."""

    def __init__(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.folder = folder
        self._lock = threading.Lock()
        self._files: dict[str, int] = {}
        """Open descriptors of the records written since the start, by map id."""

    def path_of(self, map_id: str) -> Path:
        return self.folder / (hashlib.sha256(map_id.encode()).hexdigest()[:32] + SUFFIX)

    def record(self, acknowledged: Acknowledged) -> None:
        """Write and flush the record of a map (``OSError`` if the disk refuses)."""
        data = acknowledged.encoded()
        with self._lock:
            fd = self._files.get(acknowledged.map_id)
            if fd is None:
                fd = self._open(acknowledged.map_id)
            os.pwrite(fd, data, 0)
            if os.fstat(fd).st_size != len(data):  # a new file, or one of another length
                os.ftruncate(fd, len(data))
            os.fdatasync(fd)

    def _open(self, map_id: str) -> int:
        path = self.path_of(map_id)
        created = not path.exists()
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
        if created:  # the new name must survive a crash too
            self._sync_folder()
        self._files[map_id] = fd
        return fd

    def read(self, path: Path) -> Acknowledged:
        """The record in a file (``UnreadableRecord``, ``OSError``)."""
        return decoded(path.read_bytes())

    def paths(self) -> list[Path]:
        return sorted(self.folder.glob("*" + SUFFIX))

    def forget(self, map_id: str) -> None:
        """Remove a map's record (before the map is deleted from the store: a crash in
        between leaves a map without a record, which the next start writes again)."""
        with self._lock:
            fd = self._files.pop(map_id, None)
            if fd is not None:
                os.close(fd)
            self.path_of(map_id).unlink(missing_ok=True)
            self._sync_folder()

    def remove(self, path: Path) -> None:
        """Remove a record file that names no map of the store."""
        with self._lock:
            path.unlink(missing_ok=True)
            self._sync_folder()

    def _sync_folder(self) -> None:
        fd = os.open(self.folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    def close(self) -> None:
        with self._lock:
            for fd in self._files.values():
                os.close(fd)
            self._files.clear()
