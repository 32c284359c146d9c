"""A batch of observations (``MapRegistry.observe_batch``) against its oracle, the same
observations posted one by one: the same map, the same log; a refusal by a check writes
nothing, and one by the map's own step keeps what came before it and says so."""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest

from api.service.errors import BadRequest
from api.service.live_maps import RefusedByMap
from api.service.services import Services
from api.service.store import StoredObservation
from tests.api.service.test_refused_observations import logged, services, stop

STOPS = 12


def snapshot_json(data: Path, feed: str) -> str:
    """The map ``m`` after ``STOPS`` stops fed one by one or as one batch."""
    opened = services(data)
    try:
        opened.maps.create("m", private=False, seed=3)
        if feed == "one by one":
            accepted = [opened.maps.observe("m", stop(i), image=None) for i in range(STOPS)]
        else:
            accepted = opened.maps.observe_batch("m", [(stop(i), None) for i in range(STOPS)])
        assert [a.pose for a in accepted] == list(range(STOPS))
        assert [a.observations for a in accepted] == list(range(1, STOPS + 1))
        return json.dumps(opened.maps.get("m").ready().to_json(), sort_keys=True)
    finally:
        opened.close()


def test_a_batch_makes_the_map_posting_one_by_one_makes(tmp_path: Path) -> None:
    one_by_one = snapshot_json(tmp_path / "single", "one by one")
    batched = snapshot_json(tmp_path / "batch", "batch")
    assert batched == one_by_one
    assert logged(tmp_path / "batch") == logged(tmp_path / "single") == list(range(STOPS))


@pytest.fixture
def opened(tmp_path: Path) -> Iterator[Services]:
    """Services whose map ``m`` took one stop."""
    opened = services(tmp_path)
    try:
        opened.maps.create("m", private=False, seed=3)
        opened.maps.observe("m", stop(0), image=None)
        yield opened
    finally:
        opened.close()


def test_a_check_any_stop_fails_refuses_the_whole_batch(opened: Services,
                                                         tmp_path: Path) -> None:
    ahead = stop(3) | {"relative": [{"target": 9, "pose": [0.0, 0.0, 0.0],
                                      "sigmas": [0.1, 0.1, 0.05]}]}
    with pytest.raises(BadRequest, match=r"^observation 2 of the batch: relative "
                       r"measurement to pose 9: only poses 0\.\.2 exist before pose 3; "
                       r"nothing of the batch was applied$"):
        opened.maps.observe_batch("m", [(stop(1), None), (stop(2), None), (ahead, None)])
    assert logged(tmp_path) == [0]
    assert opened.maps.record("m").observations == 1
    # a measurement to an earlier stop of the same batch is a measurement like any
    inside = stop(2) | {"relative": [{"target": 1, "pose": [2.0, 0.0, 0.0],
                                       "sigmas": [0.1, 0.1, 0.05]}]}
    opened.maps.observe_batch("m", [(stop(1), None), (inside, None)])
    assert logged(tmp_path) == [0, 1, 2]


def test_a_refusal_of_the_maps_step_keeps_the_stops_before_it(opened: Services,
                                                               tmp_path: Path) -> None:
    zero_sigmas = stop(3) | {"relative": [{"target": 0, "pose": [6.0, 0.0, 0.0],
                                            "sigmas": [0.0, 0.0, 0.0]}]}
    with pytest.raises(RefusedByMap, match=r"^observation 2 of the batch: .*; "
                       r"observations 0\.\.1 of it were applied and kept, as poses "
                       r"1\.\.2$"):
        opened.maps.observe_batch("m", [(stop(1), None), (stop(2), None),
                                        (zero_sigmas, None), (stop(4), None)])
    assert logged(tmp_path) == [0, 1, 2]
    assert opened.maps.get("m").ready().node_count == 3  # rebuilt from the log


def test_a_batch_is_committed_whole_or_not_at_all(opened: Services, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """The batch's stops are committed in one transaction after they were applied: a
    failed commit leaves the log as it was, and the map is rebuilt from it."""
    store = opened.store
    with pytest.raises(sqlite3.IntegrityError):  # a duplicate seq in the middle
        store.append_observations("m", [_row(1), _row(0), _row(2)])
    assert logged(tmp_path) == [0]

    def disk_full(map_id: str, rows: object) -> None:
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(store, "append_observations", disk_full)
    with pytest.raises(sqlite3.OperationalError):
        opened.maps.observe_batch("m", [(stop(1), None), (stop(2), None)])
    monkeypatch.undo()
    assert logged(tmp_path) == [0]
    assert opened.maps.record("m").observations == 1
    assert opened.maps.get("m").ready().node_count == 1  # rebuilt from the log
    opened.maps.observe_batch("m", [(stop(1), None), (stop(2), None)])
    assert logged(tmp_path) == [0, 1, 2]


def _row(seq: int) -> StoredObservation:
    return StoredObservation(seq, 1, json.dumps({"odometry": [0.0, 0.0, 0.0]}), None, None)
