"""What is promised about crashes and disks (docs/service.md, "What survives a crash"),
tested on a real server process: kill -9 under concurrent writers loses nothing that was
acknowledged; a damaged write-ahead log of a killed server is detected at the next start,
logged, and shown in /health to writers with the number of acknowledged observations it
destroyed."""

from __future__ import annotations

import random
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import httpx
import pytest

from tests.support.api_server import Server, running

#: Every test here kills and restarts servers of its own.
pytestmark = pytest.mark.slow

WRITERS = 4
MAPS = ("left", "right")
"""Two writers per map: they contend for one map's lock and for the store."""


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Server]:
    with running(Server(tmp_path / "data")) as srv:
        for map_id in MAPS:
            assert srv.client.post("/maps", json={"id": map_id},
                                   headers=srv.auth()).status_code == 201
        yield srv


def body(writer: int, n: int) -> dict[str, object]:
    """Stop ``n`` of ``writer``: its odometry names both, so the log can be checked."""
    return {"odometry": {"x": writer * 100.0 + n, "y": 0.0, "theta": 0.0},
            "objects": {"Chair": 1 + n % 3}}


def write_until_killed(server: Server, writer: int, acknowledged: list[tuple[str, int, float]],
                       stop: threading.Event) -> None:
    """Post observations until the server dies; keep (map, pose, x) of each 201."""
    map_id = MAPS[writer % len(MAPS)]
    with httpx.Client(base_url=server.url, headers=server.auth(), timeout=30.0) as client:
        for n in range(10_000):
            if stop.is_set():
                return
            sent = body(writer, n)
            try:
                response = client.post(f"/maps/{map_id}/observations", json=sent)
            except httpx.TransportError:
                return  # killed: this one is in flight, unacknowledged
            assert response.status_code == 201, response.text
            acknowledged.append((map_id, response.json()["pose"],
                                 sent["odometry"]["x"]))  # type: ignore[index]


def logged_x(data_dir: Path) -> dict[tuple[str, int], float]:
    """(map, seq) -> odometry x of every observation in the stopped server's store."""
    with sqlite3.connect(data_dir / "credalmap.sqlite3") as db:
        rows = db.execute("SELECT map_id, seq, json_extract(payload, '$.odometry[0]') "
                          "FROM observations").fetchall()
    return {(map_id, seq): x for map_id, seq, x in rows}


def test_kill_9_under_concurrent_writers_loses_nothing_acknowledged(server: Server) -> None:
    rng = random.Random(20)
    for round_ in range(3):
        acknowledged: list[tuple[str, int, float]] = []
        stop = threading.Event()
        writers = [threading.Thread(target=write_until_killed,
                                    args=(server, w, acknowledged, stop))
                   for w in range(WRITERS)]
        for thread in writers:
            thread.start()
        deadline = time.monotonic() + 60
        while len(acknowledged) < 8 + rng.randrange(12) and time.monotonic() < deadline:
            time.sleep(0.01)
        server.kill()
        stop.set()
        for thread in writers:
            thread.join(timeout=30)
        assert acknowledged, f"round {round_}: no write was acknowledged"
        stored = logged_x(server.data_dir)
        for map_id, pose, x in acknowledged:
            assert stored.get((map_id, pose)) == x, (round_, map_id, pose)
        server.start()
        health = server.client.get("/health", headers=server.auth()).json()
        assert health["damage"] == []
        served = {m["id"]: m["observations"] for m in server.client.get("/maps").json()}
        for map_id in MAPS:
            poses = [pose for m, pose, _ in acknowledged if m == map_id]
            assert served[map_id] >= max(poses, default=-1) + 1
            # at most one unacknowledged observation in flight per writer
            assert served[map_id] <= len({(m, p) for m, p in stored if m == map_id})
    assert "store damage" not in server.log


def truncate_half(wal: Path) -> None:
    data = wal.read_bytes()
    wal.write_bytes(data[: len(data) // 2])


def truncate_all(wal: Path) -> None:
    wal.write_bytes(b"")


def garble_header(wal: Path) -> None:
    data = bytearray(wal.read_bytes())
    data[8:16] = bytes(b ^ 0xFF for b in data[8:16])  # page size and checkpoint sequence
    wal.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", [truncate_half, truncate_all, garble_header],
                         ids=["half", "zero", "header"])
def test_a_damaged_write_ahead_log_is_detected_and_reported(
    server: Server, damage: Callable[[Path], None],
) -> None:
    acknowledged: dict[str, int] = {}
    for i in range(30):
        map_id = MAPS[i % 2]
        response = server.client.post(f"/maps/{map_id}/observations", json=body(i % 2, i),
                                      headers=server.auth())
        assert response.status_code == 201
        acknowledged[map_id] = response.json()["observations"]
    server.kill()  # the log's tail is still in the write-ahead log
    wal = server.data_dir / "credalmap.sqlite3-wal"
    assert wal.stat().st_size > 0
    damage(wal)
    server.start()

    served = {m["id"]: m["observations"] for m in server.client.get("/maps").json()}
    lost = {map_id: count - served.get(map_id, 0) for map_id, count in acknowledged.items()}
    assert sum(lost.values()) > 0, "the damage destroyed nothing: the test tests nothing"
    reported = server.client.get("/health", headers=server.auth()).json()["damage"]
    by_map = {d["map_id"]: d for d in reported}
    for map_id, count in lost.items():
        if count == 0:
            assert map_id not in by_map
            continue
        assert by_map[map_id]["lost_observations"] == count
        assert by_map[map_id]["kind"] == ("lost tail" if map_id in served else "lost map")
    assert server.client.get("/health").json()["damage"] is None  # readers are not told
    assert "store damage" in server.log

    # The map goes on from what is there, and the report stays (it is not re-detected).
    server.stop()
    server.start()
    again = server.client.get("/health", headers=server.auth()).json()["damage"]
    assert again == reported
