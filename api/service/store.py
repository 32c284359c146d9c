"""The embedded store (SQLite, WAL): ontology versions, maps, observation logs, checkpoints,
map snapshots, and the damage found in them.

A map's observation log is its state of record; snapshots (the newest ``SNAPSHOTS_KEPT``
per map) only accelerate its replay, and each names the log prefix it summarises by its
``LogDigest``. Each write is one transaction committed (``synchronous=FULL``) before the
service answers, on one connection shared by the worker threads behind a lock; reads
use a second connection, so a read never waits for a commit's fsync (WAL readers see
the last commit). An observation's commit may run in the store's writer thread while
the map steps (``append_observation_started``; SQLite releases the interpreter lock
while it syncs), with a compensating delete if the map refuses it
(``withdraw_observation``). Why: docs/design.md §8.2-8.4, §8.9.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

SCHEMA = """
CREATE TABLE IF NOT EXISTS ontology_versions (
    version INTEGER PRIMARY KEY AUTOINCREMENT,
    text    TEXT NOT NULL,
    source  TEXT NOT NULL,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS maps (
    id              TEXT PRIMARY KEY,
    created         TEXT NOT NULL,
    private         INTEGER NOT NULL,
    read_token_hash TEXT,
    seed            INTEGER NOT NULL,
    labels          TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS observations (
    map_id           TEXT NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
    seq              INTEGER NOT NULL,
    ontology_version INTEGER NOT NULL REFERENCES ontology_versions(version),
    payload          TEXT NOT NULL,
    image            BLOB,
    image_digest     TEXT,
    created          TEXT NOT NULL,
    PRIMARY KEY (map_id, seq)
);
CREATE TABLE IF NOT EXISTS language_events (
    id       INTEGER PRIMARY KEY AUTOINCREMENT,
    map_id   TEXT NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
    after    INTEGER NOT NULL,
    kind     TEXT NOT NULL,
    payload  TEXT NOT NULL,
    created  TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS language_events_of_map ON language_events (map_id, id);
CREATE TABLE IF NOT EXISTS snapshots (
    map_id           TEXT NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
    observations     INTEGER NOT NULL,
    ontology_version INTEGER NOT NULL,
    digest           TEXT NOT NULL,
    map              BLOB NOT NULL,
    language         TEXT NOT NULL,
    created          TEXT NOT NULL,
    last_seq         INTEGER,
    log_digest       TEXT,
    PRIMARY KEY (map_id, observations)
);
CREATE TABLE IF NOT EXISTS checkpoints (
    map_id TEXT PRIMARY KEY REFERENCES maps(id) ON DELETE CASCADE,
    seq    INTEGER NOT NULL,
    digest TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS damage (
    id                  INTEGER PRIMARY KEY AUTOINCREMENT,
    detected            TEXT NOT NULL,
    kind                TEXT NOT NULL,
    map_id              TEXT,
    lost_observations   INTEGER NOT NULL,
    lost_language_events INTEGER NOT NULL,
    message             TEXT NOT NULL
);
"""

#: Columns added to tables of stores made before them: (table, column, declaration).
ADDED_COLUMNS = (
    ("observations", "image_digest", "TEXT"),
    ("snapshots", "last_seq", "INTEGER"),
    ("snapshots", "log_digest", "TEXT"),
)


SNAPSHOTS_KEPT = 2
"""Snapshots kept per map: the newest, and one to fall back on if it cannot be read."""


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


@dataclass(frozen=True)
class OntologyVersion:
    version: int
    text: str
    source: str
    created: str


@dataclass(frozen=True)
class MapRecord:
    id: str
    created: str
    private: bool
    read_token_hash: str | None
    seed: int
    labels: tuple[str, ...]
    observations: int


@dataclass(frozen=True)
class LanguageEvent:
    """Something said to a map or asked by it (``kind``: description, question, answer),
    after its first ``after`` observations: replay puts it back at the same point."""

    after: int
    kind: str
    payload: dict[str, Any]


@dataclass(frozen=True)
class StoredObservation:
    """One accepted observation: its JSON payload as stored (``text``) and parsed, the
    ontology it was classified with, its image and the image's SHA-256."""

    seq: int
    ontology_version: int
    text: str
    image: bytes | None
    image_digest: str | None

    @property
    def payload(self) -> dict[str, Any]:
        return json.loads(self.text)


class LogDigest:
    """SHA-256 of a map's log prefix, row after row (sequence number, ontology version,
    payload text, image digest): what a snapshot names the observations it summarises
    by, so a snapshot of another log, or of a log changed since, is refused on restore."""

    def __init__(self) -> None:
        self._hash = hashlib.sha256()
        self.rows = 0

    def add(self, seq: int, ontology_version: int, text: str, image_digest: str | None) -> None:
        self._hash.update(f"{seq}\x1f{ontology_version}\x1f{text}\x1f{image_digest or ''}"
                          "\x1e".encode())
        self.rows += 1

    def add_row(self, row: StoredObservation) -> None:
        self.add(row.seq, row.ontology_version, row.text, row.image_digest)

    def hexdigest(self) -> str:
        return self._hash.hexdigest()


def payload_text(payload: dict[str, Any]) -> str:
    """An observation's payload as the log stores it (and ``LogDigest`` reads it)."""
    return json.dumps(payload, sort_keys=True)


def image_digest(image: bytes | None) -> str | None:
    return None if image is None else hashlib.sha256(image).hexdigest()


@dataclass(frozen=True)
class MapSnapshot:
    """A map after its first ``observations`` observations: ``map`` is
    ``TopologicalMap.snapshot()``, ``language`` ``MapLanguage.state()``, ``digest`` the
    checkpoint digest of the map's JSON then, ``ontology_version`` that of the last
    observation it holds, ``last_seq`` that observation's sequence number and
    ``log_digest`` the ``LogDigest`` of the log up to it (all checked on restore; the two
    last are None in snapshots written before they were kept)."""

    observations: int
    ontology_version: int
    digest: str
    map: bytes
    language: dict[str, Any]
    last_seq: int | None
    log_digest: str | None


@dataclass(frozen=True)
class LogShape:
    """How many observations a map's log holds and its smallest and largest sequence
    numbers: a contiguous log has ``first == 0`` and ``last == count - 1``."""

    map_id: str
    count: int
    first: int
    last: int

    @property
    def contiguous(self) -> bool:
        return self.first == 0 and self.last == self.count - 1


@dataclass(frozen=True)
class Damage:
    """Damage found in the store at a start: ``kind`` is ``integrity`` (SQLite's check
    failed), ``gap`` (a log is not contiguous), ``lost tail`` (acknowledged writes are
    missing), ``lost map`` (an acknowledged map is missing) or ``record`` (an
    acknowledgement record was unreadable)."""

    detected: str
    kind: str
    map_id: str | None
    lost_observations: int
    lost_language_events: int
    message: str


class Store:
    """All persistent state of one service, in one SQLite file."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.RLock()
        self._db = self._connect(path)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA foreign_keys=ON")
        #: The integrity check's verdict at opening: "ok", or SQLite's first complaints.
        self.integrity = self._quick_check()
        with self.transaction():
            self._create_schema()
        self._read_lock = threading.Lock()
        self._reader = self._connect(path)
        self._writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="store commits")

    @staticmethod
    def _connect(path: Path) -> sqlite3.Connection:
        db = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        db.row_factory = sqlite3.Row
        return db

    def _quick_check(self) -> str:
        """``PRAGMA quick_check``: every page and record well-formed (O(size), no index
        cross-check). A store it fails on is still opened: what can be read is served and
        the damage is reported (``api.service.damage``)."""
        try:
            rows = self._db.execute("PRAGMA quick_check(20)").fetchall()
        except sqlite3.DatabaseError as error:
            return f"the database cannot be checked: {error}"
        verdict = "; ".join(str(r[0]) for r in rows)
        return "ok" if verdict == "ok" else verdict

    def _create_schema(self) -> None:
        for statement in SCHEMA.split(";"):
            if statement.strip():
                self._db.execute(statement)
        for table, column, declaration in ADDED_COLUMNS:
            columns = {r["name"] for r in self._db.execute(f"PRAGMA table_info({table})")}
            if column not in columns:
                self._db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {declaration}")
        for row in self._db.execute("SELECT map_id, seq, image FROM observations WHERE "
                                    "image IS NOT NULL AND image_digest IS NULL").fetchall():
            self._db.execute("UPDATE observations SET image_digest = ? WHERE map_id = ? AND "
                             "seq = ?", (image_digest(row["image"]), row["map_id"], row["seq"]))

    def close(self) -> None:
        self._writer.shutdown(wait=True)
        with self._lock, self._read_lock:
            self._reader.close()
            self._db.close()

    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        """The read connection: it sees the last commit and never waits for a writer."""
        with self._read_lock:
            yield self._reader

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """BEGIN IMMEDIATE ... COMMIT, rolled back if the block raises."""
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    # -- ontology versions ----------------------------------------------------
    def add_ontology_version(self, text: str, source: str) -> OntologyVersion:
        with self.transaction() as db:
            created = now()
            cur = db.execute(
                "INSERT INTO ontology_versions (text, source, created) VALUES (?, ?, ?)",
                (text, source, created),
            )
            return OntologyVersion(int(cur.lastrowid or 0), text, source, created)

    def latest_ontology_version(self) -> OntologyVersion | None:
        with self._read() as db:
            row = db.execute(
                "SELECT * FROM ontology_versions ORDER BY version DESC LIMIT 1"
            ).fetchone()
        return OntologyVersion(**row) if row else None

    def ontology_version(self, version: int) -> OntologyVersion | None:
        with self._read() as db:
            row = db.execute(
                "SELECT * FROM ontology_versions WHERE version = ?", (version,)
            ).fetchone()
        return OntologyVersion(**row) if row else None

    def ontology_versions(self) -> list[OntologyVersion]:
        with self._read() as db:
            rows = db.execute("SELECT * FROM ontology_versions ORDER BY version").fetchall()
        return [OntologyVersion(**r) for r in rows]

    # -- maps -----------------------------------------------------------------
    _MAP_COLUMNS = (
        "m.id, m.created, m.private, m.read_token_hash, m.seed, m.labels, "
        "(SELECT COUNT(*) FROM observations o WHERE o.map_id = m.id) AS observations"
    )

    def create_map(self, map_id: str, *, private: bool, read_token_hash: str | None,
                   seed: int, labels: tuple[str, ...]) -> MapRecord | None:
        """The new map's record, or None when the id is taken."""
        with self.transaction() as db:
            try:
                db.execute(
                    "INSERT INTO maps (id, created, private, read_token_hash, seed, labels) "
                    "VALUES (?, ?, ?, ?, ?, ?)",
                    (map_id, now(), int(private), read_token_hash, seed, json.dumps(labels)),
                )
            except sqlite3.IntegrityError:
                return None
        return self.get_map(map_id)

    def get_map(self, map_id: str) -> MapRecord | None:
        with self._read() as db:
            row = db.execute(
                f"SELECT {self._MAP_COLUMNS} FROM maps m WHERE m.id = ?", (map_id,)
            ).fetchone()
        return self._map_record(row) if row else None

    def list_maps(self) -> list[MapRecord]:
        with self._read() as db:
            rows = db.execute(f"SELECT {self._MAP_COLUMNS} FROM maps m ORDER BY m.id")
            return [self._map_record(r) for r in rows.fetchall()]

    @staticmethod
    def _map_record(row: sqlite3.Row) -> MapRecord:
        return MapRecord(
            id=row["id"], created=row["created"], private=bool(row["private"]),
            read_token_hash=row["read_token_hash"], seed=row["seed"],
            labels=tuple(json.loads(row["labels"])), observations=row["observations"],
        )

    def delete_map(self, map_id: str) -> bool:
        with self.transaction() as db:
            return db.execute("DELETE FROM maps WHERE id = ?", (map_id,)).rowcount > 0

    # -- observation logs -------------------------------------------------------
    def append_observation(self, map_id: str, observation: StoredObservation) -> None:
        """Commit an observation of a map; the primary key refuses a duplicate seq and
        the foreign key a deleted map (both ``sqlite3.IntegrityError``)."""
        self.append_observations(map_id, [observation])

    def append_observations(self, map_id: str, observations: Sequence[StoredObservation]
                            ) -> None:
        """Commit observations of a map in one transaction (one sync): all or none."""
        created = now()
        with self.transaction() as db:
            db.executemany(
                "INSERT INTO observations (map_id, seq, ontology_version, payload, image, "
                "image_digest, created) VALUES (?, ?, ?, ?, ?, ?, ?)",
                [(map_id, o.seq, o.ontology_version, o.text, o.image, o.image_digest,
                  created) for o in observations],
            )

    def append_observation_started(self, map_id: str, observation: StoredObservation
                                   ) -> Future[None]:
        """``append_observation`` in the store's writer thread, started now: the caller
        steps the map meanwhile and waits for the future before it answers (its
        exception is ``append_observation``'s)."""
        return self._writer.submit(self.append_observation, map_id, observation)

    def withdraw_observation(self, map_id: str, seq: int) -> None:
        """Delete a committed observation the map then refused: the compensating delete
        of ``append_observation_started``, committed before the refusal is answered."""
        with self.transaction() as db:
            db.execute("DELETE FROM observations WHERE map_id = ? AND seq = ?", (map_id, seq))

    def observations(self, map_id: str, after: int = -1, upto: int | None = None,
                     images: bool = True) -> list[StoredObservation]:
        """The log of a map from sequence number ``after + 1`` (to ``upto``), in order;
        ``images`` False leaves the images out (their digests stay)."""
        image = "image" if images else "NULL AS image"
        with self._read() as db:
            rows = db.execute(
                f"SELECT seq, ontology_version, payload, {image}, image_digest "
                "FROM observations WHERE map_id = ? AND seq > ? AND seq <= ? ORDER BY seq",
                (map_id, after, (1 << 62) if upto is None else upto),
            ).fetchall()
        return [StoredObservation(r["seq"], r["ontology_version"], r["payload"], r["image"],
                                  r["image_digest"]) for r in rows]

    def log_shapes(self) -> list[LogShape]:
        """The shape of every map's log that holds any observation."""
        with self._read() as db:
            rows = db.execute("SELECT map_id, COUNT(*) AS count, MIN(seq) AS first, "
                              "MAX(seq) AS last FROM observations GROUP BY map_id").fetchall()
        return [LogShape(r["map_id"], r["count"], r["first"], r["last"]) for r in rows]

    def language_event_counts(self) -> dict[str, int]:
        """How many language events each map has logged (maps with none are absent)."""
        with self._read() as db:
            rows = db.execute("SELECT map_id, COUNT(*) AS count FROM language_events "
                              "GROUP BY map_id").fetchall()
        return {r["map_id"]: r["count"] for r in rows}

    def ontology_version_of(self, map_id: str, seq: int) -> int | None:
        """The ontology version observation ``seq`` was classified with, None if no such."""
        with self._read() as db:
            row = db.execute(
                "SELECT ontology_version FROM observations WHERE map_id = ? AND seq = ?",
                (map_id, seq),
            ).fetchone()
        return row["ontology_version"] if row else None

    # -- language events ----------------------------------------------------------
    def append_language_event(self, map_id: str, event: LanguageEvent) -> None:
        """Commit one language event of a map (``sqlite3.IntegrityError`` if the map was
        deleted)."""
        with self.transaction() as db:
            db.execute(
                "INSERT INTO language_events (map_id, after, kind, payload, created) "
                "VALUES (?, ?, ?, ?, ?)",
                (map_id, event.after, event.kind, json.dumps(event.payload, sort_keys=True),
                 now()),
            )

    def language_events(self, map_id: str) -> list[LanguageEvent]:
        """The language events of a map, in the order they happened."""
        with self._read() as db:
            rows = db.execute(
                "SELECT after, kind, payload FROM language_events WHERE map_id = ? "
                "ORDER BY id", (map_id,),
            ).fetchall()
        return [LanguageEvent(r["after"], r["kind"], json.loads(r["payload"])) for r in rows]

    # -- checkpoints ------------------------------------------------------------
    def checkpoint(self, map_id: str) -> tuple[int, str] | None:
        with self._read() as db:
            row = db.execute(
                "SELECT seq, digest FROM checkpoints WHERE map_id = ?", (map_id,)
            ).fetchone()
        return (row["seq"], row["digest"]) if row else None

    # -- snapshots ----------------------------------------------------------------
    def put_snapshot(self, map_id: str, snapshot: MapSnapshot, checkpoint: bool = False
                     ) -> None:
        """Keep ``snapshot`` and drop all but the newest ``SNAPSHOTS_KEPT`` of the map; with
        ``checkpoint``, also remember its digest as what the map looked like after its last
        observation, so the next replay can prove it rebuilt the same state (one
        transaction, one fsync)."""
        with self.transaction() as db:
            if checkpoint:
                db.execute(
                    "INSERT INTO checkpoints (map_id, seq, digest) VALUES (?, ?, ?) ON "
                    "CONFLICT(map_id) DO UPDATE SET seq = excluded.seq, digest = excluded.digest",
                    (map_id, snapshot.last_seq, snapshot.digest),
                )
            db.execute(
                "INSERT OR REPLACE INTO snapshots (map_id, observations, ontology_version, "
                "digest, map, language, created, last_seq, log_digest) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (map_id, snapshot.observations, snapshot.ontology_version, snapshot.digest,
                 snapshot.map, json.dumps(snapshot.language, separators=(",", ":")), now(),
                 snapshot.last_seq, snapshot.log_digest),
            )
            db.execute(
                "DELETE FROM snapshots WHERE map_id = ? AND observations NOT IN (SELECT "
                "observations FROM snapshots WHERE map_id = ? ORDER BY observations DESC "
                "LIMIT ?)", (map_id, map_id, SNAPSHOTS_KEPT),
            )

    def put_snapshot_started(self, map_id: str, snapshot: MapSnapshot,
                             checkpoint: bool = False) -> Future[None]:
        """``put_snapshot`` in the store's writer thread, started now, after every commit
        started before it (so after the observations it summarises): a snapshot only
        accelerates a replay, so an observation is answered without waiting for its
        sync (its exception is ``put_snapshot``'s)."""
        return self._writer.submit(self.put_snapshot, map_id, snapshot, checkpoint)

    def wait_for_writes(self) -> None:
        """Return once every commit started in the writer thread so far is done (it runs
        them in order): for a reader of the file that must see them."""
        self._writer.submit(lambda: None).result()

    def delete_snapshot(self, map_id: str, observations: int) -> None:
        """Drop a snapshot found wrong, so that it is neither restored nor kept as the
        one to fall back on."""
        with self.transaction() as db:
            db.execute("DELETE FROM snapshots WHERE map_id = ? AND observations = ?",
                       (map_id, observations))

    def snapshot_points(self, map_id: str) -> list[int]:
        """The observation counts the map has snapshots at, newest first."""
        with self._read() as db:
            rows = db.execute(
                "SELECT observations FROM snapshots WHERE map_id = ? "
                "ORDER BY observations DESC", (map_id,),
            ).fetchall()
        return [r["observations"] for r in rows]

    def snapshot(self, map_id: str, observations: int) -> MapSnapshot | None:
        """The snapshot at ``observations``, None if gone; ``ValueError`` (or
        ``RecursionError``) if its language column is not JSON (the map column is checked
        by whoever restores it)."""
        with self._read() as db:
            row = db.execute(
                "SELECT observations, ontology_version, digest, map, language, last_seq, "
                "log_digest FROM snapshots WHERE map_id = ? AND observations = ?",
                (map_id, observations),
            ).fetchone()
        if row is None:
            return None
        return MapSnapshot(row["observations"], row["ontology_version"], row["digest"],
                           bytes(row["map"]), json.loads(row["language"]), row["last_seq"],
                           row["log_digest"])

    # -- damage -----------------------------------------------------------------------
    def add_damage(self, damage: Damage) -> None:
        with self.transaction() as db:
            db.execute(
                "INSERT INTO damage (detected, kind, map_id, lost_observations, "
                "lost_language_events, message) VALUES (?, ?, ?, ?, ?, ?)",
                (damage.detected, damage.kind, damage.map_id, damage.lost_observations,
                 damage.lost_language_events, damage.message),
            )

    def damage(self) -> list[Damage]:
        """Every damage found so far, oldest first."""
        with self._read() as db:
            rows = db.execute("SELECT detected, kind, map_id, lost_observations, "
                              "lost_language_events, message FROM damage ORDER BY id"
                              ).fetchall()
        return [Damage(**r) for r in rows]
