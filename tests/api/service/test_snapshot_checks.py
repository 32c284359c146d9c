"""Snapshots checked against the log they summarise, on a real SQLite file: a restart
("close the services, open them again") restores the newest snapshot that passes every
check, and any failure of any kind falls back to an older one or a full replay, with a
log line naming the snapshot and why, and the rejected one is dropped."""

from __future__ import annotations

import json
import logging
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest

from api.service.services import Services
from api.service.settings import Settings
from api.service.store import LogDigest
from api.web.bodies import payload_of
from api.web.models import ObservationIn

EVERY = 5
"""Snapshot interval of these tests' services (``Settings.checkpoint_every``)."""
HALL = {"Sign": 1, "Extinguisher": 1, "Door": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1}
ROOMS = [HALL, HALL, OFFICE, OFFICE]


def services(data: Path) -> Services:
    return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False,
                                  checkpoint_every=EVERY))


def observe(opened: Services, map_id: str, stops: range) -> None:
    for i in stops:
        body = ObservationIn.model_validate({
            "odometry": {"x": 2.0 * i, "y": 0.1 * i, "theta": 0.0},
            "objects": ROOMS[i % len(ROOMS)]})
        opened.maps.observe(map_id, payload_of(body), image=None)


def state(opened: Services, map_id: str) -> dict[str, object]:
    return opened.maps.get(map_id).ready().to_json()


def sql(data: Path, statement: str, parameters: tuple[object, ...] = ()) -> list[tuple]:
    with sqlite3.connect(data / "credalmap.sqlite3") as db:
        return db.execute(statement, parameters).fetchall()


def snapshot_points(data: Path) -> list[int]:
    return [n for (n,) in sql(data, "SELECT observations FROM snapshots WHERE map_id = 'm' "
                                    "ORDER BY observations")]


@pytest.fixture
def data(tmp_path: Path) -> Iterator[Path]:
    """A store whose map ``m`` has 12 observations: snapshots at 5 and 10."""
    folder = tmp_path / "data"
    opened = services(folder)
    opened.maps.create("m", private=False, seed=0)
    observe(opened, "m", range(12))
    opened.close()
    assert snapshot_points(folder) == [5, 10]
    yield folder


@pytest.fixture
def truth(data: Path) -> dict[str, object]:
    """The map's state rebuilt by a full replay of its log (no snapshot read)."""
    copy = data.parent / "copy"
    copy.mkdir()
    with sqlite3.connect(data / "credalmap.sqlite3") as db, \
            sqlite3.connect(copy / "credalmap.sqlite3") as target:
        db.backup(target)
        target.execute("DELETE FROM snapshots")
    opened = services(copy)
    try:
        return state(opened, "m")
    finally:
        opened.close()


def restarted(data: Path, caplog: pytest.LogCaptureFixture) -> tuple[dict[str, object], str]:
    """The map's state after a restart, and what the restart logged."""
    caplog.clear()
    with caplog.at_level(logging.INFO):
        opened = services(data)
        try:
            return state(opened, "m"), caplog.text
        finally:
            opened.close()


def test_a_valid_snapshot_is_restored(data: Path, truth: dict[str, object],
                                      caplog: pytest.LogCaptureFixture) -> None:
    restored, logged = restarted(data, caplog)
    assert restored == truth
    assert "rejected" not in logged
    assert snapshot_points(data) == [5, 10]


def corrupt_newest(data: Path, column: str, value: object) -> None:
    sql(data, f"UPDATE snapshots SET {column} = ? WHERE map_id = 'm' AND observations = 10",
        (value,))


NESTED = b"[" * 200_000 + b"]" * 200_000


@pytest.mark.parametrize(("column", "value", "reason"), [
    ("map", b"{\"format\": 1", "SnapshotError: snapshot is not UTF-8 JSON"),
    ("map", NESTED, "RecursionError"),
    ("language", NESTED.decode(), "RecursionError"),
    ("language", "{}", "LanguageStateError"),
    ("ontology_version", 7, "made with ontology version 7, the log says 1"),
    ("last_seq", 8, "it holds 10 observations but ends at sequence number 8"),
    ("log_digest", "0" * 64, "log digest mismatch"),
    ("log_digest", None, "it names no log prefix"),
    ("digest", "0" * 64, "the restored map differs from the one snapshotted"),
])
def test_any_failure_falls_back_to_the_older_snapshot(
    data: Path, truth: dict[str, object], caplog: pytest.LogCaptureFixture,
    column: str, value: object, reason: str,
) -> None:
    corrupt_newest(data, column, value)
    restored, logged = restarted(data, caplog)
    assert restored == truth
    assert "map 'm': snapshot at 10 observations rejected and dropped" in logged
    assert reason in logged
    # Dropped, and never written again as if valid: the replay went back 7 observations,
    # more than the interval, so it wrote a fresh one from the log.
    assert snapshot_points(data) == [5, 12]
    again, logged = restarted(data, caplog)
    assert again == truth and "rejected" not in logged


def test_a_count_that_disagrees_with_the_map_is_refused(
    data: Path, truth: dict[str, object], caplog: pytest.LogCaptureFixture,
) -> None:
    """The snapshot of 5 observations relabelled as one of 10 whose log digest is right:
    only the map's own pose count can tell."""
    digest = LogDigest()
    for seq, version, payload, image_digest in sql(
            data, "SELECT seq, ontology_version, payload, image_digest FROM observations "
                  "WHERE map_id = 'm' AND seq < 10 ORDER BY seq"):
        digest.add(seq, version, payload, image_digest)
    sql(data, "DELETE FROM snapshots WHERE map_id = 'm' AND observations = 10")
    sql(data, "UPDATE snapshots SET observations = 10, last_seq = 9, log_digest = ? "
              "WHERE map_id = 'm' AND observations = 5", (digest.hexdigest(),))
    restored, logged = restarted(data, caplog)
    assert restored == truth
    assert "it holds 5 poses for 10 observations" in logged
    assert "falling back to an older snapshot or a full replay" in logged


def test_a_changed_log_invalidates_the_snapshots_of_it(
    data: Path, caplog: pytest.LogCaptureFixture,
) -> None:
    """The snapshots summarise the log as it was; a full replay of the log as it is wins."""
    payload = json.loads(sql(data, "SELECT payload FROM observations WHERE map_id = 'm' "
                                   "AND seq = 0")[0][0])
    payload["objects"] = {"Chair": 4, "Board": 1}
    sql(data, "UPDATE observations SET payload = ? WHERE map_id = 'm' AND seq = 0",
        (json.dumps(payload, sort_keys=True),))
    restored, logged = restarted(data, caplog)
    assert logged.count("log digest mismatch") == 2  # both snapshots
    assert snapshot_points(data) == [12]
    assert restored["regions"][0]["objects"] == {"Chair": 4, "Board": 1}
