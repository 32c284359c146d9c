"""The start-up check of the store on a real SQLite file and real record files: gaps in
a log, lost tails, lost maps, unreadable records and a failed integrity check are found,
logged, kept, and the service goes on with what the store holds."""

from __future__ import annotations

import logging
import sqlite3
from pathlib import Path

import pytest

from api.service.acknowledged import Acknowledged, UnreadableRecord, decoded
from api.service.errors import Conflict
from api.service.services import Services
from api.service.settings import Settings
from api.web.bodies import payload_of
from api.web.models import ObservationIn


def services(data: Path) -> Services:
    return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False))


def observe(opened: Services, map_id: str, count: int) -> None:
    for i in range(count):
        body = ObservationIn.model_validate({"odometry": {"x": 2.0 * i, "y": 0, "theta": 0},
                                             "objects": {"Chair": 1}})
        opened.maps.observe(map_id, payload_of(body), image=None)


def sql(data: Path, statement: str, parameters: tuple[object, ...] = ()) -> None:
    with sqlite3.connect(data / "credalmap.sqlite3") as db:
        db.execute(statement, parameters)


@pytest.fixture
def data(tmp_path: Path) -> Path:
    """Two maps, ``a`` with 6 observations and a description, ``b`` with 3."""
    folder = tmp_path / "data"
    opened = services(folder)
    for map_id, count in (("a", 6), ("b", 3)):
        opened.maps.create(map_id, private=map_id == "b", seed=0)
        observe(opened, map_id, count)
    opened.maps.describe("a", "this is the office")
    opened.close()
    return folder


def reopened(data: Path, caplog: pytest.LogCaptureFixture) -> Services:
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="credalmap.store"):
        return services(data)


def test_an_intact_store_reports_nothing(data: Path, caplog: pytest.LogCaptureFixture) -> None:
    opened = reopened(data, caplog)
    assert opened.store.damage() == [] and caplog.text == ""
    opened.close()


def test_a_lost_tail_is_counted(data: Path, caplog: pytest.LogCaptureFixture) -> None:
    sql(data, "DELETE FROM observations WHERE map_id = 'a' AND seq >= 4")
    sql(data, "DELETE FROM language_events WHERE map_id = 'a'")
    opened = reopened(data, caplog)
    [damage] = opened.store.damage()
    assert (damage.kind, damage.map_id, damage.lost_observations,
            damage.lost_language_events) == ("lost tail", "a", 2, 1)
    assert "store damage (lost tail, map 'a'): 6 observations and 1 language events" \
        in caplog.text
    # The map goes on from what is there; the next start finds nothing new.
    observe(opened, "a", 1)
    assert opened.maps.record("a").observations == 5
    opened.close()
    again = reopened(data, caplog)
    assert again.store.damage() == [damage] and caplog.text == ""
    again.close()


def test_a_lost_map_is_counted(data: Path, caplog: pytest.LogCaptureFixture) -> None:
    sql(data, "DELETE FROM maps WHERE id = 'b'")
    opened = reopened(data, caplog)
    [damage] = opened.store.damage()
    assert (damage.kind, damage.map_id, damage.lost_observations) == ("lost map", "b", 3)
    assert not opened.acknowledgements.path_of("b").exists()
    opened.close()


def test_a_gap_is_said_and_the_map_serves_what_precedes_it(
        data: Path, caplog: pytest.LogCaptureFixture) -> None:
    sql(data, "DELETE FROM observations WHERE map_id = 'a' AND seq = 2")
    opened = reopened(data, caplog)
    kinds = sorted(d.kind for d in opened.store.damage())
    assert kinds == ["gap", "lost tail"]  # one observation is gone from the store too
    assert "numbered 0..5: 1 are missing" in caplog.text
    _, view = opened.maps.published("a")
    assert view.observations == 2
    with pytest.raises(Conflict, match="3 observations follow a gap"):
        observe(opened, "a", 1)
    opened.close()


def test_an_unreadable_record_is_said(data: Path, caplog: pytest.LogCaptureFixture) -> None:
    path = services(data).acknowledgements.path_of("a")
    text = path.read_bytes()
    path.write_bytes(text.replace(b"000000000006", b"000000000007"))  # CRC no longer holds
    opened = reopened(data, caplog)
    [damage] = opened.store.damage()
    assert (damage.kind, damage.map_id) == ("record", "a")
    assert "checksum mismatch" in damage.message
    assert decoded(path.read_bytes()).observations == 6  # rewritten from the store
    opened.close()


def test_a_failed_integrity_check_is_said(data: Path, caplog: pytest.LogCaptureFixture) -> None:
    """A page of the checkpoints table garbled: the start says so, and serves."""
    database = data / "credalmap.sqlite3"
    with sqlite3.connect(database) as db:
        db.execute("PRAGMA journal_mode=DELETE")  # fold the WAL in: one file to damage
        page_size = db.execute("PRAGMA page_size").fetchone()[0]
        [(page,)] = db.execute("SELECT rootpage FROM sqlite_master "
                               "WHERE name = 'checkpoints'").fetchall()
    raw = bytearray(database.read_bytes())
    start = (page - 1) * page_size
    raw[start: start + 8] = b"\xff" * 8
    database.write_bytes(bytes(raw))
    opened = reopened(data, caplog)
    [damage] = opened.store.damage()
    assert damage.kind == "integrity" and damage.map_id is None
    assert "SQLite's integrity check failed" in caplog.text
    assert opened.maps.record("b").observations == 3
    opened.close()


def test_records_round_trip_and_refuse_garbage() -> None:
    record = Acknowledged("lab", "2026-12-21T12:53:26.584+00:00", 12, 3)
    assert decoded(record.encoded()) == record
    assert len(Acknowledged("lab", record.created, 10**11, 0).encoded()) == len(
        record.encoded())  # the same length whatever the counts: rewritten in place
    for garbage in (b"", b"\xff\n", record.encoded()[:-3], b"x" + record.encoded()[1:]):
        with pytest.raises(UnreadableRecord):
            decoded(garbage)
