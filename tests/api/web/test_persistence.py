"""What the service keeps: ontology versions (edited over HTTP or in the file), map logs
across a kill -9, and the write token's file."""

from __future__ import annotations

import sqlite3
import stat
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import ontology
from credal.classify import classify
from tests.support.api_server import Server, running

#: Every test here starts, stops, kills and restarts servers of its own.
pytestmark = pytest.mark.slow

DEFAULT_TEXT = ontology.DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8")
#: The bundled ontology with a wider role interval: a change whose effect is measurable.
EDITED_TEXT = DEFAULT_TEXT.replace("P(contains) in [0.2, 0.8]", "P(contains) in [0.3, 0.9]")
QUERY = {"q": "P(Office | objects Chair=2, Table=1, Monitor=1, Cabinet=1)"}
OBJECTS = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Server]:
    """A server of the test's own: these tests stop, kill and restart it."""
    with running(Server(tmp_path / "data")) as srv:
        yield srv


def office_interval(text: str) -> tuple[float, float]:
    return classify(ontology.parse(text, "<oracle>"), OBJECTS).intervals["Office"]


def wait_for(condition, seconds: float = 10.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "condition not reached in time"
        time.sleep(0.1)


def test_the_edit_changes_the_answer() -> None:
    assert EDITED_TEXT != DEFAULT_TEXT
    assert office_interval(EDITED_TEXT) != office_interval(DEFAULT_TEXT)


def test_ontology_edit_over_http(server: Server) -> None:
    client = server.client
    assert client.get("/ontology").text == DEFAULT_TEXT
    put = client.put("/ontology", content=EDITED_TEXT.encode(), headers=server.auth())
    assert put.status_code == 200, put.text
    assert put.json()["version"] == 2 and put.json()["current"] is True
    assert client.get("/ontology").text == EDITED_TEXT
    answer = client.get("/query", params=QUERY).json()
    assert (answer["lower"], answer["upper"]) == pytest.approx(office_interval(EDITED_TEXT))
    assert answer["ontology_version"] == 2
    # The person-editable copy follows.
    assert server.data_dir.joinpath("ontology.cralc").read_text() == EDITED_TEXT

    bad = EDITED_TEXT + "\nOffice sub Nowhere\nP(Chair) in [0.9, 0.1]\n"
    refused = client.put("/ontology", content=bad.encode(), headers=server.auth())
    assert refused.status_code == 400
    details = refused.json()["details"]
    assert details and all(d.startswith("<request>:") for d in details)
    assert client.get("/ontology").text == EDITED_TEXT  # the old one stays
    assert client.put("/ontology", content=b"\xff\xfe", headers=server.auth()
                      ).status_code == 400
    versions = client.get("/ontology/versions").json()
    assert [(v["version"], v["source"], v["current"]) for v in versions] == [
        (1, "bundled", False), (2, "request", True)]
    assert client.get("/ontology/versions/1").text == DEFAULT_TEXT
    assert client.get("/ontology/versions/7").status_code == 404


def test_ontology_edit_by_file(server: Server) -> None:
    path = server.data_dir / "ontology.cralc"
    path.write_text(EDITED_TEXT)
    wait_for(lambda: server.client.get("/ontology").text == EDITED_TEXT)
    versions = server.client.get("/ontology/versions").json()
    assert versions[-1]["source"] == "file" and versions[-1]["version"] == 2
    answer = server.client.get("/query", params=QUERY).json()
    assert (answer["lower"], answer["upper"]) == pytest.approx(office_interval(EDITED_TEXT))

    path.write_text(EDITED_TEXT.replace("P(contains) in [0.3, 0.9]", "P(contains) in [0.3, 0.9"))
    wait_for(lambda: server.client.get("/health").json()["ontology_file_error"] is not None)
    error = server.client.get("/health").json()["ontology_file_error"]
    assert f"{path}:" in error  # file:line:col of the problem
    assert server.client.get("/ontology").text == EDITED_TEXT
    assert "ontology file edit rejected" in server.log
    path.write_text(EDITED_TEXT)  # back to what is in force: the error clears
    wait_for(lambda: server.client.get("/health").json()["ontology_file_error"] is None)


def test_file_edited_while_the_service_was_down_is_read_at_start(server: Server) -> None:
    server.stop()
    (server.data_dir / "ontology.cralc").write_text(EDITED_TEXT)
    server.start()
    assert server.client.get("/ontology").text == EDITED_TEXT
    assert server.client.get("/ontology/versions").json()[-1]["source"] == "file"


def test_nothing_accepted_is_lost_after_kill_9(server: Server) -> None:
    client = server.client
    assert client.post("/maps", json={"id": "tour", "seed": 3},
                       headers=server.auth()).status_code == 201
    stops = [(0.0, {"Chair": 2, "Table": 1}), (1.0, {"Monitor": 1, "Cabinet": 1}),
             (8.0, {"Sign": 1, "Extinguisher": 1}), (11.0, {"Switchbox": 1}),
             (18.0, {"Chair": 4, "Board": 1}), (18.5, {})]
    for x, objects in stops:
        response = client.post("/maps/tour/observations", headers=server.auth(), json={
            "odometry": {"x": x, "y": 0.1 * x, "theta": 0.01 * x}, "objects": objects})
        assert response.status_code == 201
    assert client.put("/ontology", content=EDITED_TEXT.encode(), headers=server.auth()
                      ).status_code == 200
    last = client.post("/maps/tour/observations", headers=server.auth(), json={
        "odometry": {"x": 19.0, "y": 2.0, "theta": 0.2}, "objects": {"Chair": 1}})
    assert last.status_code == 201
    before = client.get("/maps/tour").json()
    regions_before = client.get("/maps/tour/regions").json()
    server.kill()

    server.start()
    after = client.get("/maps/tour").json()
    assert after == before  # same poses, edges, regions and intervals, to the last bit
    assert client.get("/maps/tour/regions").json() == regions_before
    assert client.get("/ontology").text == EDITED_TEXT
    assert "did not reproduce" not in server.log


def test_write_token_is_generated_once_with_mode_0600(server: Server) -> None:
    token_file = server.data_dir / "write-token"
    assert stat.S_IMODE(token_file.stat().st_mode) == 0o600
    assert server.log.count(server.token) == 1
    server.stop()
    server.start()
    assert server.log.count(server.token) == 1  # not printed again
    assert server.client.post("/maps", json={"id": "m"}, headers=server.auth()
                              ).status_code == 201


def test_token_from_environment(tmp_path: Path) -> None:
    srv = Server(tmp_path / "data", env={"CREDALMAP_TOKEN": "robot-secret-123"}).start()
    try:
        assert not (tmp_path / "data" / "write-token").exists()
        ok = srv.client.post("/maps", json={"id": "m"}, headers=srv.auth("robot-secret-123"))
        assert ok.status_code == 201
    finally:
        srv.close()


def test_too_open_token_file_stops_the_server(tmp_path: Path) -> None:
    token_file = tmp_path / "token"
    token_file.write_text("abc\n")
    token_file.chmod(0o644)
    srv = Server(tmp_path / "data", env={"CREDALMAP_TOKEN_FILE": str(token_file)})
    with pytest.raises(RuntimeError, match="readable by others"):
        srv.start()
    srv.close()


# -- snapshots -------------------------------------------------------------------------
#: The service snapshots every ``Settings.checkpoint_every`` (25) observations.
SNAPSHOT_EVERY = 25
HALL = {"Sign": 1, "Extinguisher": 1, "Switchbox": 1, "Door": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
CLASSROOM = {"Chair": 4, "Table": 2, "Board": 1}
ROOMS = [HALL, HALL, OFFICE, OFFICE, HALL, HALL, CLASSROOM, CLASSROOM]


def observe_stops(server: Server, map_id: str, first: int, count: int) -> None:
    """Stops ``first``..``first + count - 1`` of a walk up and down a corridor."""
    for i in range(first, first + count):
        leg, step = divmod(i, 20)
        x = 2.0 * (step if leg % 2 == 0 else 19 - step)
        body = {"odometry": {"x": x, "y": 0.05 * i, "theta": 0.0 if leg % 2 == 0 else 3.14},
                "objects": ROOMS[i % len(ROOMS)]}
        posted = server.client.post(f"/maps/{map_id}/observations", json=body,
                                    headers=server.auth())
        assert posted.status_code == 201, posted.text


def map_state(server: Server, map_id: str) -> tuple[object, ...]:
    """Everything a client can read of a map, the open (asked) question included."""
    client = server.client
    return (client.get(f"/maps/{map_id}").json(), client.get(f"/maps/{map_id}/regions").json(),
            client.get(f"/maps/{map_id}/descriptions").json(),
            client.get(f"/maps/{map_id}/question").json())


def restart_after_kill(server: Server) -> None:
    server.kill()
    server.start()


def edit_database(server: Server, statement: str, parameters: tuple[object, ...]) -> None:
    """Change the store while the server is down (as a disk fault or an old build would)."""
    assert server.process is not None and server.process.poll() is not None
    with sqlite3.connect(server.data_dir / "credalmap.sqlite3") as db:
        assert db.execute(statement, parameters).rowcount == 1


def test_a_restart_restores_the_snapshot_and_replays_only_what_followed(
    server: Server,
) -> None:
    client = server.client
    assert client.post("/maps", json={"id": "long"}, headers=server.auth()).status_code == 201
    observe_stops(server, "long", 0, 20)
    # said before the snapshot point: inside the snapshot's language state
    said = client.post("/maps/long/descriptions", headers=server.auth(),
                       json={"text": "the kitchen is down the hall"})
    assert said.status_code == 201, said.text
    first = client.post("/maps/long/question",  # asked, left open across the snapshot
                        headers=server.auth()).json()
    assert first is not None
    observe_stops(server, "long", 20, SNAPSHOT_EVERY + 5 - 20)
    # said after it: replayed from the log, at its place
    assert client.post("/maps/long/descriptions", headers=server.auth(),
                       json={"text": "the lab is down the hall"}).status_code == 201
    second = client.post("/maps/long/question", headers=server.auth()).json()
    assert second is not None and second["id"] != first["id"]
    before = map_state(server, "long")
    assert [d["after"] for d in before[2]["descriptions"]] == [20, SNAPSHOT_EVERY + 5]

    restart_after_kill(server)
    assert map_state(server, "long") == before
    assert "did not reproduce" not in server.log

    # A snapshot summarises the log as it was: after a change to an observation before
    # it, the snapshot is refused and the full replay sees the change.
    server.kill()
    edit_database(server, "UPDATE observations SET payload = replace(payload, "
                  "'\"Sign\": 1', '\"Sign\": 9') WHERE map_id = ? AND seq = 0", ("long",))
    server.start()
    assert map_state(server, "long") != before
    assert f"snapshot at {SNAPSHOT_EVERY} observations rejected and dropped" in server.log
    assert "log digest mismatch" in server.log
    server.kill()
    edit_database(server, "UPDATE observations SET payload = replace(payload, "
                  "'\"Sign\": 9', '\"Sign\": 1') WHERE map_id = ? AND seq = 0", ("long",))

    # A corrupt snapshot is refused too: the full replay gives the same state. (The
    # replay above wrote a snapshot at the log's end, of the changed log.)
    with sqlite3.connect(server.data_dir / "credalmap.sqlite3") as db:
        [(points, blob)] = db.execute("SELECT observations, map FROM snapshots "
                                      "WHERE map_id = 'long'").fetchall()
    assert points == SNAPSHOT_EVERY + 5
    edit_database(server, "UPDATE snapshots SET map = ? WHERE map_id = ?",
                  (blob[: len(blob) // 2], "long"))
    server.start()
    assert map_state(server, "long") == before
    assert f"snapshot at {points} observations rejected and dropped" in server.log

    # So is a readable one that disagrees with the log on the ontology version.
    server.kill()
    edit_database(server, "UPDATE snapshots SET map = ?, ontology_version = 7 "
                  "WHERE map_id = ?", (blob, "long"))
    server.start()
    assert map_state(server, "long") == before
    assert "made with ontology version 7, the log says 1" in server.log
    # both open questions survived every restart: they can be answered, once
    for question in (first, second):
        answered = client.post("/maps/long/answers", json={"question_id": question["id"],
                               "yes": True}, headers=server.auth())
        assert answered.status_code == 201, answered.text
    assert client.post("/maps/long/answers", json={"question_id": first["id"], "yes": True},
                       headers=server.auth()).status_code == 409
    # (the replay of the changed log did not reproduce the checkpoint of the unchanged
    # one: said, and expected)
    for complaint in ("could not be replayed", "instead of question", "was not written"):
        assert complaint not in server.log


def test_a_stopped_server_leaves_a_snapshot_at_the_end_of_each_log(server: Server) -> None:
    """SIGTERM: the shutdown snapshots a map behind its log, and the restart restores it
    with nothing to replay; kill -9 leaves the tail to the replay."""
    client = server.client
    assert client.post("/maps", json={"id": "tail"}, headers=server.auth()).status_code == 201
    observe_stops(server, "tail", 0, SNAPSHOT_EVERY + 3)
    before = map_state(server, "tail")

    def snapshot_points() -> list[int]:
        with sqlite3.connect(server.data_dir / "credalmap.sqlite3") as db:
            return [n for (n,) in db.execute("SELECT observations FROM snapshots WHERE "
                                             "map_id = 'tail' ORDER BY observations")]

    server.stop()
    assert snapshot_points() == [SNAPSHOT_EVERY, SNAPSHOT_EVERY + 3]
    server.start()
    assert map_state(server, "tail") == before
    observe_stops(server, "tail", SNAPSHOT_EVERY + 3, 2)
    after = map_state(server, "tail")
    server.kill()
    assert snapshot_points() == [SNAPSHOT_EVERY, SNAPSHOT_EVERY + 3]
    server.start()
    assert map_state(server, "tail") == after
    assert "rejected" not in server.log
