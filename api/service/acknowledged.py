"""What the service acknowledged, recorded outside SQLite: per map, how many observations
and language events it answered with success.

SQLite recovers from a damaged write-ahead log by dropping the damaged frames and all
after them, silently; only a record kept apart from the store can tell that writes
already answered 201 are gone (``api.service.damage`` compares the two at start). A
map's record is one small file, named by a digest of its id (nothing from a request
becomes a path), written after the commit and before the answer, and rewritten in place
at the same length: an update is one ``pwrite``, with no change of size or metadata.

The write is in the page cache when the answer goes out, so it survives a crash of the
process; it reaches the disk in a background thread, at most ``SYNC_INTERVAL_S`` after
it was written (one ``fdatasync`` per map per interval, however many writes), and on
``close``. Only the SQLite commit is synced before the answer: the record detects a
lost tail of the log, it holds no data, and its own sync would double the wait of every
write. After an operating-system crash a record may lag the store by the writes of its
last interval, which are then not counted if the same crash damaged the log. Why:
docs/design.md §8.9.
"""

from __future__ import annotations

import hashlib
import logging
import os
import threading
import zlib
from dataclasses import dataclass
from pathlib import Path

from api.service.errors import ServiceError
from ontology.errors import InputError

MAGIC = "credalmap-ack 1"
SUFFIX = ".ack"
SYNC_INTERVAL_S = 0.2
"""A record written reaches the disk at most this long after (module docstring)."""

log = logging.getLogger("credalmap.store")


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
    writers are serialised by the map's lock already. Each written record is synced by
    a background thread within ``sync_interval`` seconds (module docstring)."""

    def __init__(self, folder: Path, sync_interval: float = SYNC_INTERVAL_S) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.folder = folder
        self.sync_interval = sync_interval
        self._lock = threading.Lock()
        self._files: dict[str, int] = {}
        """Open descriptors of the records written since the start, by map id."""
        self._unsynced: set[str] = set()
        """The maps whose record was written since its last sync."""
        self._written = threading.Event()
        self._closed = threading.Event()
        self._syncer = threading.Thread(target=self._sync_written, daemon=True,
                                        name="acknowledgement records")
        self._syncer.start()

    def path_of(self, map_id: str) -> Path:
        return self.folder / (hashlib.sha256(map_id.encode()).hexdigest()[:32] + SUFFIX)

    def record(self, acknowledged: Acknowledged) -> None:
        """Write the record of a map, to be synced soon (``OSError`` if the disk
        refuses). A file that was longer is cut and synced at once (its size is
        metadata); a new file's name is synced when it is created (``_open``)."""
        data = acknowledged.encoded()
        with self._lock:
            fd = self._files.get(acknowledged.map_id)
            if fd is None:
                fd = self._open(acknowledged.map_id)
            os.pwrite(fd, data, 0)
            if os.fstat(fd).st_size != len(data):
                os.ftruncate(fd, len(data))
                os.fdatasync(fd)
                return
            self._unsynced.add(acknowledged.map_id)
        self._written.set()

    def sync(self) -> None:
        """Sync every record written since its last sync. Each descriptor is
        duplicated under the lock and synced outside it, so a writer never waits for
        the disk and ``forget`` may close the original meanwhile."""
        with self._lock:
            duplicates = [os.dup(self._files[map_id]) for map_id in self._unsynced
                          if map_id in self._files]
            self._unsynced.clear()
        for fd in duplicates:
            try:
                os.fdatasync(fd)
            finally:
                os.close(fd)

    def _sync_written(self) -> None:
        """The background syncs: at most one round per ``sync_interval``."""
        while True:
            self._written.wait()
            if self._closed.is_set():
                return  # ``close`` syncs the rest
            self._written.clear()
            try:
                self.sync()
            except OSError:
                log.exception("the acknowledgement records could not be synced: a lost "
                              "tail of the log after a crash of the machine may go unseen")
            self._closed.wait(self.sync_interval)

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
            self._unsynced.discard(map_id)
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
        """Stop the background syncs, sync what is left, close the files."""
        self._closed.set()
        self._written.set()
        self._syncer.join()
        self.sync()
        with self._lock:
            for fd in self._files.values():
                os.close(fd)
            self._files.clear()
