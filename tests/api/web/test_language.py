"""Language over the API, against a real server: descriptions, questions and answers
change the map, bad sentences change nothing, and a kill -9 loses none of it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from tests.support.api_server import Server

HALL = {"Sign": 1, "Extinguisher": 1, "Switchbox": 1, "Door": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
CLASSROOM = {"Chair": 4, "Table": 2, "Board": 1}
#: Chairs and a table: an office or a classroom, the objects alone leave doubt.
ROOM = {"Chair": 2, "Table": 1}
#: A corridor walked along +x with rooms off it: hall, room, hall, room, ..., two stops
#: each (the corridor one region, each room one, as the hallway stops are decisive
#: against the room stops); the robot turns round at the last stop, so every room is
#: "down the hall".
STOPS = [HALL, HALL, OFFICE, OFFICE, HALL, HALL, CLASSROOM, CLASSROOM, HALL, HALL,
         OFFICE, OFFICE, HALL, HALL, CLASSROOM, CLASSROOM, HALL, HALL]
UNREADABLE = "this is is the office"


def walk(server: Server, map_id: str, stops: list[dict[str, int]], turn_at_end: bool = True,
         label_text: dict[int, str] | None = None) -> None:
    created = server.client.post("/maps", json={"id": map_id}, headers=server.auth())
    assert created.status_code == 201, created.text
    for i, objects in enumerate(stops):
        theta = math.pi if turn_at_end and i == len(stops) - 1 else 0.0
        body: dict = {"odometry": {"x": 3.0 * i, "y": 0.0, "theta": theta}, "objects": objects}
        if label_text and i in label_text:
            body["label_text"] = label_text[i]
        posted = server.client.post(f"/maps/{map_id}/observations", json=body,
                                    headers=server.auth())
        assert posted.status_code == 201, posted.text


def region_of_last_pose(server: Server, map_id: str) -> int:
    state = server.client.get(f"/maps/{map_id}").json()
    return state["poses"][-1]["region"]


def labels_of(server: Server, map_id: str) -> dict[int, dict[str, float]]:
    return {r["id"]: r["labels"] for r in server.client.get(f"/maps/{map_id}/regions").json()}


def everything(server: Server, map_id: str) -> tuple[object, ...]:
    client = server.client
    return (client.get(f"/maps/{map_id}").json(), client.get(f"/maps/{map_id}/regions").json(),
            client.get(f"/maps/{map_id}/descriptions").json())


def test_a_description_moves_the_region_toward_its_label(server: Server) -> None:
    walk(server, "described", [HALL, HALL, ROOM, ROOM], turn_at_end=False)
    here = region_of_last_pose(server, "described")
    before = labels_of(server, "described")
    posted = server.client.post("/maps/described/descriptions",
                                json={"text": "this is the classroom"}, headers=server.auth())
    assert posted.status_code == 201, posted.text
    after = {r["id"]: r["labels"] for r in posted.json()["regions"]}
    assert after == labels_of(server, "described")
    # two stops saw into the room: the report is one of three views (docs/design.md §7.5)
    assert after[here]["Classroom"] > before[here]["Classroom"] + 0.02
    others = set(after[here]) - {"Classroom"}
    assert others  # the map has other labels, and each of them loses mass
    for label in others:
        assert after[here][label] < before[here][label]
    for region, labels in before.items():  # the hallway it was not about barely moves
        if region != here:
            assert after[region] == pytest.approx(labels, abs=0.01)
    [described] = posted.json()["descriptions"]
    assert described == {"text": "this is the classroom", "after": 4, "source": "description",
                         "speaker": "guide"}
    [grounding] = posted.json()["groundings"]
    assert grounding["label"] == "Classroom"
    assert max(grounding["regions"], key=grounding["regions"].get) == str(here)


def test_an_unreadable_sentence_is_refused_with_its_column_and_changes_nothing(
    server: Server,
) -> None:
    walk(server, "unread", STOPS[:3], turn_at_end=False)
    before = everything(server, "unread")
    refused = server.client.post("/maps/unread/descriptions", json={"text": UNREADABLE},
                                 headers=server.auth())
    assert refused.status_code == 400
    column = UNREADABLE.index("is the") + 1  # the second "is"
    assert f"column {column}" in refused.json()["details"]
    assert f"column {column}" in refused.json()["error"]
    # The same sentence as an observation's label_text refuses the whole observation.
    observation = {"odometry": {"x": 9.0, "y": 0.0, "theta": 0.0}, "objects": OFFICE,
                   "label_text": UNREADABLE}
    refused = server.client.post("/maps/unread/observations", json=observation,
                                 headers=server.auth())
    assert refused.status_code == 400 and f"column {column}" in refused.json()["details"]
    unauthorised = server.client.post("/maps/unread/descriptions",
                                      json={"text": "this is the office"})
    assert unauthorised.status_code == 401
    assert everything(server, "unread") == before


def test_a_question_and_its_answer_lower_the_grounding_entropy(server: Server) -> None:
    walk(server, "asked", STOPS)
    client = server.client
    assert client.get("/maps/asked/question").json() is None  # nothing said yet
    posted = client.post("/maps/asked/descriptions",
                         json={"text": "the kitchen is down the hall"}, headers=server.auth())
    [grounding] = posted.json()["groundings"]
    spread = [p for p in grounding["regions"].values() if p > 0]
    entropy = -sum(p * math.log2(p) for p in spread)
    assert grounding["entropy"] == pytest.approx(entropy) and entropy > 1.5
    suggested = client.get("/maps/asked/question").json()
    assert suggested is not None and suggested["referent"] == "kitchen"
    assert 0 < suggested["gain"] <= entropy and not suggested["asked"]
    # reading the question is not asking it: nothing to answer yet, nothing logged
    unasked = client.post("/maps/asked/answers", json={"question_id": suggested["id"],
                                                       "yes": True}, headers=server.auth())
    assert unasked.status_code == 400
    assert client.post("/maps/asked/question").status_code == 401  # asking is a write
    question = client.post("/maps/asked/question", headers=server.auth()).json()
    assert question["asked"]
    assert {k: question[k] for k in ("id", "text", "referent")} == \
        {k: suggested[k] for k in ("id", "text", "referent")}
    assert client.get("/maps/asked/question").json() == question  # the open one, asked once
    assert client.post("/maps/asked/question", headers=server.auth()).json() == question
    answered = client.post("/maps/asked/answers", json={"question_id": question["id"],
                                                        "yes": True}, headers=server.auth())
    assert answered.status_code == 201, answered.text
    [after] = answered.json()["groundings"]
    assert after["entropy"] < entropy - 0.5
    again = client.post("/maps/asked/answers", json={"question_id": question["id"],
                                                     "yes": False}, headers=server.auth())
    assert again.status_code == 409
    unknown = client.post("/maps/asked/answers", json={"question_id": "q99", "yes": True},
                          headers=server.auth())
    assert unknown.status_code == 400 and "q99" in unknown.json()["error"]
    assert client.get("/maps/asked/descriptions").json()["groundings"] == [after]


@pytest.mark.slow
def test_a_restart_after_kill_replays_descriptions_questions_and_answers(
    tmp_path: Path,
) -> None:
    server = Server(tmp_path / "data").start()
    try:
        walk(server, "kept", STOPS, label_text={3: "this is the office"})
        client = server.client
        client.post("/maps/kept/descriptions", json={"text": "the kitchen is down the hall"},
                    headers=server.auth())
        client.post("/maps/kept/descriptions", json={"text": "um, this is the lecture hall",
                                                     "speaker": "Ana"}, headers=server.auth())
        question = client.post("/maps/kept/question", headers=server.auth()).json()
        client.post("/maps/kept/answers", json={"question_id": question["id"], "yes": False},
                    headers=server.auth())
        # an observation after the answer: replay must put the answer before it
        more = {"odometry": {"x": 24.0, "y": 1.0, "theta": math.pi}, "objects": HALL}
        assert client.post("/maps/kept/observations", json=more,
                           headers=server.auth()).status_code == 201
        second = client.post("/maps/kept/question", headers=server.auth()).json()
        assert second is not None and second["id"] != question["id"]
        before = everything(server, "kept")
        sources = [d["source"] for d in before[2]["descriptions"]]
        assert sources == ["observation", "description", "description"]
        # each speaker's reliability is part of what a restart must give back
        assert [s["speaker"] for s in before[2]["speakers"]] == ["Ana", "guide"]
        server.kill()
        server.start()
        assert everything(server, "kept") == before
        assert client.get("/maps/kept/question").json() == second
        # the replayed model knows the question asked before the kill
        answered = client.post("/maps/kept/answers", json={
            "question_id": second["id"], "yes": True}, headers=server.auth())
        assert answered.status_code == 201, answered.text
    finally:
        server.close()
    server.assert_no_server_errors()
    for complaint in ("could not be replayed", "instead of question", "did not reproduce"):
        assert complaint not in server.log


def test_speakers_and_why_a_sentence_is_refused(server: Server) -> None:
    walk(server, "speakers", STOPS[:4], turn_at_end=False)
    client = server.client
    posted = client.post("/maps/speakers/descriptions",
                         json={"text": "so, this is Dr. Chen's lab", "speaker": "Bo"},
                         headers=server.auth())
    assert posted.status_code == 201, posted.text
    [speaker] = posted.json()["speakers"]
    assert speaker["speaker"] == "Bo" and speaker["reports"] == 1
    assert 0.0 < speaker["reliability"] < 1.0
    [grounding] = posted.json()["groundings"]
    assert (grounding["label"], grounding["speaker"]) == ("Office", "Bo")
    for text, kind in (("the library is upstairs", "floor"), ("this is it", "not-a-place"),
                       ("where is the kitchen?", "question")):
        refused = client.post("/maps/speakers/descriptions", json={"text": text},
                              headers=server.auth())
        assert refused.status_code == 400, refused.text
        assert f"kind: {kind}" in refused.json()["details"]
    # an observation whose label_text names no place is refused whole, before it is applied
    before = everything(server, "speakers")
    observation = {"odometry": {"x": 12.0, "y": 0.0, "theta": 0.0}, "objects": OFFICE,
                   "label_text": "this is Maria"}
    refused = client.post("/maps/speakers/observations", json=observation,
                          headers=server.auth())
    assert refused.status_code == 400 and "kind: not-a-place" in refused.json()["details"]
    assert everything(server, "speakers") == before
    nameless = client.post("/maps/speakers/descriptions",
                           json={"text": "this is the office", "speaker": ""},
                           headers=server.auth())
    assert nameless.status_code == 422
