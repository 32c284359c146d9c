"""A snapshot restores the map it was made of, bit for bit, on the service's own path.

The sample tour walked twice over (the second lap's relative measurements to stops of the
same lap, as a robot touring one floor again reports them) makes regions merge across
laps, so a region's accumulated evidence is the union of contents summed in another
order than its stops'; the snapshot must hold those sums, not re-derive them. Observations
arrive as the HTTP bodies do (``ObservationIn`` -> ``payload_of``), into a real SQLite
file; the restart restores the snapshot, whose digest is checked against the one recorded.
"""

from __future__ import annotations

import gc
import json
import logging
from pathlib import Path
from typing import Any

import pytest

from api.sample import TOUR_PATH
from api.service.live_maps import snapshot_due
from api.service.services import Services
from api.service.settings import Settings
from api.service.snapshots import map_digest
from api.web.bodies import payload_of
from api.web.models import ObservationIn

TOUR = json.loads(TOUR_PATH.read_text(encoding="utf-8"))["observations"]
STOPS = 130
"""Past the first lap far enough for regions of both laps to have merged."""


def lap_stop(j: int) -> dict[str, Any]:
    """Stop ``j`` of the sample tour walked again and again."""
    lap, i = divmod(j, len(TOUR))
    stop = {key: value for key, value in TOUR[i].items() if key != "label_text"}
    stop["relative"] = [dict(m, target=m["target"] + lap * len(TOUR))
                        for m in TOUR[i]["relative"]]
    return stop


def services(data: Path) -> Services:
    return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False,
                                  checkpoint_every=STOPS))


@pytest.mark.slow
def test_the_snapshot_of_a_map_walked_twice_restores_to_its_digest(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    opened = services(tmp_path)
    opened.maps.create("m", private=False, seed=0)
    for j in range(STOPS):
        opened.maps.observe("m", payload_of(ObservationIn.model_validate(lap_stop(j))), None)
    live = opened.maps.get("m").ready()
    assert len({r.id for r in live.regions()}) < live.region_map.next_id  # regions merged
    before = map_digest(live)
    opened.close()

    with caplog.at_level(logging.INFO):
        reopened = services(tmp_path)
        try:
            after = map_digest(reopened.maps.get("m").ready())
            points = reopened.store.snapshot_points("m")
        finally:
            reopened.close()
    assert "rejected" not in caplog.text
    assert list(points) == [STOPS]  # restored from it, not dropped and replayed
    assert after == before


def test_a_large_map_is_snapshotted_every_twentieth_of_its_observations() -> None:
    # checkpoint_every 25: small maps every 25 observations
    assert [n for n in range(1, 200) if snapshot_due(n, 25 * ((n - 1) // 25), 25)] == [
        25, 50, 75, 100, 125, 150, 175]
    last, points = 0, []
    for n in range(1, 2001):
        if snapshot_due(n, last, 25):
            last = n
            points.append(n)
    assert points[:20] == [25 * k for k in range(1, 21)]  # up to 500
    gaps = [b - a for a, b in zip(points, points[1:], strict=False)]
    # each the first count at which the gap reaches 25 and a twentieth of the map
    assert all(max(25, b // 20) <= gap <= max(25, b // 20) + 1
               for gap, b in zip(gaps, points[1:], strict=True))
    assert gaps[-1] >= 95
    assert points[-1] > 1900 and len(points) < 2000 // 25


def test_the_warm_maps_are_kept_out_of_later_collections(tmp_path: Path) -> None:
    opened = services(tmp_path)
    try:
        opened.maps.create("m", private=False, seed=0)
        opened.maps.observe("m", payload_of(ObservationIn.model_validate(lap_stop(0))), None)
        opened.maps.warm_up()
        live = opened.maps.get("m").ready()
        assert gc.get_freeze_count() > 0
        # the map is among the frozen: in no generation a collection walks
        assert gc.is_tracked(live)
        assert not any(o is live for generation in range(3)
                       for o in gc.get_objects(generation))
    finally:
        opened.close()
    assert gc.get_freeze_count() == 0


def test_the_checkpoint_is_recorded_with_its_snapshot(tmp_path: Path) -> None:
    opened = Services.open(Settings(data_dir=tmp_path, token="t" * 32, load_sample=False,
                                    checkpoint_every=4))
    try:
        opened.maps.create("m", private=False, seed=0)
        for j in range(9):
            opened.maps.observe("m", payload_of(ObservationIn.model_validate(lap_stop(j))),
                                None)
            if j == 7:
                digest = map_digest(opened.maps.get("m").ready())
        opened.store.wait_for_writes()  # the snapshot is committed in the writer thread
        snapshot = opened.store.snapshot("m", 8)
        assert snapshot is not None and snapshot.digest == digest
        assert opened.store.checkpoint("m") == (7, digest)  # after observation 7, the 8th
    finally:
        opened.close()


def test_an_orderly_shutdown_snapshots_the_maps_behind_their_log(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """The next start restores such a map with no tail to replay, to the same digest; a
    map with something said after its last observation is left to the log."""
    opened = services(tmp_path)
    for map_id in ("m", "said"):
        opened.maps.create(map_id, private=False, seed=0)
        for j in range(40):
            opened.maps.observe(map_id, payload_of(ObservationIn.model_validate(lap_stop(j))),
                                None)
    opened.maps.describe("said", "the kitchen is down the hall")
    before = map_digest(opened.maps.get("m").ready())
    assert opened.store.snapshot_points("m") == []  # 40 < checkpoint_every
    opened.maps.snapshot_behind()
    assert opened.store.snapshot_points("m") == [40]
    assert opened.store.snapshot_points("said") == []
    opened.maps.snapshot_behind()  # nothing new: nothing written
    opened.close()

    with caplog.at_level(logging.INFO):
        reopened = services(tmp_path)
        try:
            live = reopened.maps.get("m")
            assert live.snapshot_at == live.observations == 40  # restored, nothing replayed
            assert map_digest(live.ready()) == before
        finally:
            reopened.close()
    assert "rejected" not in caplog.text


@pytest.mark.slow
def test_restored_and_fed_the_same_observations_the_map_is_the_full_replays(
        tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """The sample tour walked again and again (loop closures on every lap): restored from
    its snapshot after a crash (the log's tail after it replayed), then fed more stops,
    the map is bit for bit the one a store without snapshots builds from all of them."""
    def opened_with(data: Path, every: int) -> Services:
        return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False,
                                      checkpoint_every=every))

    def observe(opened: Services, stops: range) -> None:
        for j in stops:
            opened.maps.observe("m", payload_of(ObservationIn.model_validate(lap_stop(j))),
                                None)

    first = opened_with(tmp_path / "snapshots", 40)
    first.maps.create("m", private=False, seed=0)
    observe(first, range(100))
    first.close()  # as a crash leaves it: snapshots at 40 and 80, 20 observations after
    with caplog.at_level(logging.INFO):
        restored = opened_with(tmp_path / "snapshots", 40)
        assert restored.maps.get("m").snapshot_at == 80
    observe(restored, range(100, STOPS))
    full = opened_with(tmp_path / "log only", 10**6)
    full.maps.create("m", private=False, seed=0)
    observe(full, range(STOPS))
    try:
        ours, theirs = restored.maps.get("m").ready(), full.maps.get("m").ready()
        assert len(theirs.loop_closures()) >= 10
        assert map_digest(ours) == map_digest(theirs)
        # Every number of the state the same (floats as their shortest repr); as text the
        # two differ only where a frame read back from the log lists its objects sorted.
        assert json.loads(ours.snapshot()) == json.loads(theirs.snapshot())
    finally:
        restored.close()
        full.close()
    assert "rejected" not in caplog.text
