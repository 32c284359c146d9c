"""The embedded store (SQLite, WAL): ontology versions, maps, observation logs, checkpoints,
map snapshots.

A map's observation log is its state of record; snapshots (the newest ``SNAPSHOTS_KEPT``
per map) only accelerate its replay. Each write is one transaction committed
(``synchronous=FULL``) before the service answers; one connection is shared by the
worker threads behind a lock. Why: docs/design.md §8.2-8.4.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Iterator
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
    PRIMARY KEY (map_id, observations)
);
CREATE TABLE IF NOT EXISTS checkpoints (
    map_id TEXT PRIMARY KEY REFERENCES maps(id) ON DELETE CASCADE,
    seq    INTEGER NOT NULL,
    digest TEXT NOT NULL
);
"""


SNAPSHOTS_KEPT = 2
"""Snapshots kept per map: the newest, and one to fall back on if it cannot be read."""


def _now() -> str:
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
    """One accepted observation: its JSON payload, the ontology it was classified with."""

    seq: int
    ontology_version: int
    payload: dict[str, Any]
    image: bytes | None


@dataclass(frozen=True)
class MapSnapshot:
    """A map after its first ``observations`` observations: ``map`` is
    ``TopologicalMap.snapshot()``, ``language`` ``MapLanguage.state()``, ``digest`` the
    checkpoint digest of the map's JSON then, and ``ontology_version`` that of the last
    observation it holds (both checked on restore)."""

    observations: int
    ontology_version: int
    digest: str
    map: bytes
    language: dict[str, Any]


class Store:
    """All persistent state of one service, in one SQLite file."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.RLock()
        self._db = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA foreign_keys=ON")
        with self.transaction():
            self._create_schema()

    def _create_schema(self) -> None:
        for statement in SCHEMA.split(";"):
            if statement.strip():
                self._db.execute(statement)

    def close(self) -> None:
        with self._lock:
            self._db.close()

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
            created = _now()
            cur = db.execute(
                "INSERT INTO ontology_versions (text, source, created) VALUES (?, ?, ?)",
                (text, source, created),
            )
            return OntologyVersion(int(cur.lastrowid or 0), text, source, created)

    def latest_ontology_version(self) -> OntologyVersion | None:
        with self._lock:
            row = self._db.execute(
                "SELECT * FROM ontology_versions ORDER BY version DESC LIMIT 1"
            ).fetchone()
        return OntologyVersion(**row) if row else None

    def ontology_version(self, version: int) -> OntologyVersion | None:
        with self._lock:
            row = self._db.execute(
                "SELECT * FROM ontology_versions WHERE version = ?", (version,)
            ).fetchone()
        return OntologyVersion(**row) if row else None

    def ontology_versions(self) -> list[OntologyVersion]:
        with self._lock:
            rows = self._db.execute("SELECT * FROM ontology_versions ORDER BY version").fetchall()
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
                    (map_id, _now(), int(private), read_token_hash, seed, json.dumps(labels)),
                )
            except sqlite3.IntegrityError:
                return None
        return self.get_map(map_id)

    def get_map(self, map_id: str) -> MapRecord | None:
        with self._lock:
            row = self._db.execute(
                f"SELECT {self._MAP_COLUMNS} FROM maps m WHERE m.id = ?", (map_id,)
            ).fetchone()
        return self._map_record(row) if row else None

    def list_maps(self) -> list[MapRecord]:
        with self._lock:
            rows = self._db.execute(f"SELECT {self._MAP_COLUMNS} FROM maps m ORDER BY m.id")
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
    def append_observation(
        self, map_id: str, seq: int, ontology_version: int, payload: dict[str, Any],
        image: bytes | None,
    ) -> None:
        """Commit observation ``seq`` of a map; the primary key refuses a duplicate seq and
        the foreign key a deleted map (both ``sqlite3.IntegrityError``)."""
        with self.transaction() as db:
            db.execute(
                "INSERT INTO observations (map_id, seq, ontology_version, payload, image, "
                "created) VALUES (?, ?, ?, ?, ?, ?)",
                (map_id, seq, ontology_version, json.dumps(payload, sort_keys=True), image,
                 _now()),
            )

    def observations(self, map_id: str, after: int = -1) -> list[StoredObservation]:
        """The log of a map from sequence number ``after + 1`` on, in order."""
        with self._lock:
            rows = self._db.execute(
                "SELECT seq, ontology_version, payload, image FROM observations "
                "WHERE map_id = ? AND seq > ? ORDER BY seq",
                (map_id, after),
            ).fetchall()
        return [
            StoredObservation(r["seq"], r["ontology_version"], json.loads(r["payload"]),
                              r["image"])
            for r in rows
        ]

    def ontology_version_of(self, map_id: str, seq: int) -> int | None:
        """The ontology version observation ``seq`` was classified with, None if no such."""
        with self._lock:
            row = self._db.execute(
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
                 _now()),
            )

    def language_events(self, map_id: str) -> list[LanguageEvent]:
        """The language events of a map, in the order they happened."""
        with self._lock:
            rows = self._db.execute(
                "SELECT after, kind, payload FROM language_events WHERE map_id = ? "
                "ORDER BY id", (map_id,),
            ).fetchall()
        return [LanguageEvent(r["after"], r["kind"], json.loads(r["payload"])) for r in rows]

    # -- checkpoints ------------------------------------------------------------
    def put_checkpoint(self, map_id: str, seq: int, digest: str) -> None:
        """Remember what the map looked like after observation ``seq`` (a digest of its
        JSON), so the next replay can prove it rebuilt the same state."""
        with self.transaction() as db:
            db.execute(
                "INSERT INTO checkpoints (map_id, seq, digest) VALUES (?, ?, ?) "
                "ON CONFLICT(map_id) DO UPDATE SET seq = excluded.seq, digest = excluded.digest",
                (map_id, seq, digest),
            )

    def checkpoint(self, map_id: str) -> tuple[int, str] | None:
        with self._lock:
            row = self._db.execute(
                "SELECT seq, digest FROM checkpoints WHERE map_id = ?", (map_id,)
            ).fetchone()
        return (row["seq"], row["digest"]) if row else None

    # -- snapshots ----------------------------------------------------------------
    def put_snapshot(self, map_id: str, snapshot: MapSnapshot) -> None:
        """Keep ``snapshot`` and drop all but the newest ``SNAPSHOTS_KEPT`` of the map."""
        with self.transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO snapshots (map_id, observations, ontology_version, "
                "digest, map, language, created) VALUES (?, ?, ?, ?, ?, ?, ?)",
                (map_id, snapshot.observations, snapshot.ontology_version, snapshot.digest,
                 snapshot.map, json.dumps(snapshot.language, separators=(",", ":")), _now()),
            )
            db.execute(
                "DELETE FROM snapshots WHERE map_id = ? AND observations NOT IN (SELECT "
                "observations FROM snapshots WHERE map_id = ? ORDER BY observations DESC "
                "LIMIT ?)", (map_id, map_id, SNAPSHOTS_KEPT),
            )

    def snapshot_points(self, map_id: str) -> list[int]:
        """The observation counts the map has snapshots at, newest first."""
        with self._lock:
            rows = self._db.execute(
                "SELECT observations FROM snapshots WHERE map_id = ? "
                "ORDER BY observations DESC", (map_id,),
            ).fetchall()
        return [r["observations"] for r in rows]

    def snapshot(self, map_id: str, observations: int) -> MapSnapshot:
        """The snapshot at ``observations``; ``ValueError`` if its language column is not
        JSON (the map column is checked by whoever restores it), ``KeyError`` if gone."""
        with self._lock:
            row = self._db.execute(
                "SELECT observations, ontology_version, digest, map, language FROM snapshots "
                "WHERE map_id = ? AND observations = ?", (map_id, observations),
            ).fetchone()
        if row is None:
            raise KeyError(f"map {map_id!r} has no snapshot at {observations} observations")
        return MapSnapshot(row["observations"], row["ontology_version"], row["digest"],
                           bytes(row["map"]), json.loads(row["language"]))
