"""The REST service over real HTTP: queries, classification, maps, auth, limits, events.

One server (with the bundled sample tour) serves the whole module. Expected numbers come
from calling the credal classifier directly in the test process, an oracle independent of
the service's plumbing (parsing, maps, JSON).
"""

from __future__ import annotations

import json
import math
import sqlite3
import threading
from collections.abc import Iterator

import httpx
import numpy as np
import pytest

import ontology
from api.sample import TOUR_PATH
from credal.classify import classify
from credal.labels import label_intervals, region_labels
from credal.objects import ObjectEvidence
from mapping.dirichlet import conditioned, interval_point, label_bounds
from tests.support.api_server import Server
from tests.support.region_evidence import robust_evidence

pytestmark = pytest.mark.server(sample=True)


def oracle(objects: dict[str, int]) -> dict[str, tuple[float, float]]:
    return classify(ontology.default_ontology(), objects).intervals


def new_map(server: Server, map_id: str, **fields: object) -> dict:
    response = server.client.post("/maps", json={"id": map_id, **fields}, headers=server.auth())
    assert response.status_code == 201, response.text
    return response.json()


def observe(server: Server, map_id: str, x: float, objects: dict[str, int],
            **extra: object) -> httpx.Response:
    body = {"odometry": {"x": x, "y": 0.0, "theta": 0.0}, "objects": objects, **extra}
    return server.client.post(f"/maps/{map_id}/observations", json=body, headers=server.auth())


def test_health(server: Server) -> None:
    body = server.client.get("/health").json()
    assert body["status"] == "ok"
    assert body["ontology_version"] == 1
    assert body["maps"] >= 1


def test_default_query_answers_from_the_sample_map(server: Server) -> None:
    answer = server.client.get("/query", params={"q": "P(Office|region 3)"}).json()
    regions = {r["id"]: r for r in server.client.get("/maps/sample/regions").json()}
    region = regions[3]
    stops = json.loads(TOUR_PATH.read_text())["observations"]
    evidence = robust_evidence([stops[pose]["objects"] for pose in region["poses"]])
    expected = label_intervals(ontology.default_ontology(), evidence).intervals["Office"]
    assert answer["map"] == "sample" and answer["region"] == 3
    assert (answer["lower"], answer["upper"]) == pytest.approx(expected, abs=1e-12)
    assert answer["posterior"] == pytest.approx(region["labels"]["Office"])
    assert answer["engine"] == "l2u" and answer["converged"] is True
    # The region view reports the same interval as the query.
    assert region["intervals"]["Office"] == {"lower": answer["lower"], "upper": answer["upper"]}


def test_sample_office_region_argues_for_office_over_hallway(server: Server) -> None:
    office = server.client.get("/query", params={"q": "P(Office | region 3) map sample"}).json()
    hallway = server.client.get("/query", params={"q": "P(Hallway | region 3)"}).json()
    assert office["upper"] > hallway["upper"]


def test_objects_query_equals_direct_classification(server: Server) -> None:
    answer = server.client.get(
        "/query", params={"q": "P(Hallway | objects Sign=1, Extinguisher=1, Switchbox=1)"}
    ).json()
    expected = oracle({"Sign": 1, "Extinguisher": 1, "Switchbox": 1})["Hallway"]
    assert (answer["lower"], answer["upper"]) == pytest.approx(expected, abs=1e-12)
    assert answer["map"] is None and answer["objects"] == {
        "Sign": 1, "Extinguisher": 1, "Switchbox": 1}


def test_pose_query_reads_the_region_of_the_pose(server: Server) -> None:
    regions = server.client.get("/maps/sample/regions").json()
    pose = regions[1]["poses"][-1]
    answer = server.client.get("/query", params={"q": f"P(Hallway | pose {pose})"}).json()
    assert answer["region"] == regions[1]["id"] and answer["pose"] == pose
    assert 0.0 <= answer["posterior"] <= 1.0


def test_expression_query_equals_the_concept_it_defines(server: Server) -> None:
    # Office ≡ Room ⊓ ∃contains.Desk ⊓ ∃contains.Cabinet ⊓ ∃contains.Monitor, so asking
    # about the definition's body must give Office's own interval.
    objects = "objects Chair=2, Table=1, Monitor=1, Cabinet=1, Door=1"
    body = "Room and some contains.Desk and some contains.Cabinet and some contains.Monitor"
    by_name = server.client.get("/query", params={"q": f"P(Office | {objects})"}).json()
    by_body = server.client.get("/query", params={"q": f"P({body} | {objects})"}).json()
    assert by_body["concept"] == body
    assert (by_body["lower"], by_body["upper"]) == pytest.approx(
        (by_name["lower"], by_name["upper"]), abs=1e-9)


def test_expression_query_on_a_region(server: Server) -> None:
    region = server.client.get("/maps/sample/regions").json()[-1]["id"]
    answer = server.client.get("/query", params={"q": f"P(some contains.Board | region {region})"})
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert body["region"] == region and body["posterior"] is None
    assert 0.0 <= body["lower"] <= body["upper"] <= 1.0


@pytest.mark.parametrize(
    ("q", "status", "words"),
    [
        ("P(Office region 3)", 400, "column 19"),
        ("P(Office | region 3) map nowhere", 404, "nowhere"),
        ("P(Office | region 99)", 404, "no region 99"),
        ("P(Office | pose 999)", 404, "no pose 999"),
        ("P(Chair | objects Chair=1)", 400, "some contains.Chair"),
        ("P(some contains.Nothing | objects Chair=1)", 400, "Nothing"),
        ("P(Office | objects Chiar=1)", 400, "unknown object concept 'Chiar'"),
    ],
)
def test_bad_queries_get_clear_4xx(server: Server, q: str, status: int, words: str) -> None:
    response = server.client.get("/query", params={"q": q})
    assert response.status_code == status, response.text
    assert words in response.json()["error"]


def test_malformed_query_points_at_the_column(server: Server) -> None:
    body = server.client.get("/query", params={"q": "P(Office | regio 3)"}).json()
    assert "column 12" in body["error"]
    assert body["details"] == ["P(Office | regio 3)", " " * 11 + "^"]


def test_classify_counts_and_detections(server: Server) -> None:
    counts = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1}
    body = server.client.post("/classify", json={"objects": counts}).json()
    expected = oracle(counts)
    assert body["intervals"].keys() == expected.keys()
    for concept, (lo, hi) in expected.items():
        assert body["intervals"][concept]["lower"] == pytest.approx(lo, abs=1e-12)
        assert body["intervals"][concept]["upper"] == pytest.approx(hi, abs=1e-12)
    # One sure detection per object is the same evidence as the counts.
    detections = [{"label": label} for label, n in counts.items() for _ in range(n)]
    again = server.client.post("/classify", json={"detections": detections}).json()
    assert again["intervals"] == body["intervals"] and again["objects"] == counts


@pytest.mark.parametrize(
    ("body", "status"),
    [
        ({"objects": {"Chiar": 1}}, 400),
        ({"objects": {"Chair": -1}}, 422),
        ({"objects": {"Chair": 1}, "detections": []}, 422),
        # Bounds out of order: a rule the schema cannot state, so a 400 (docs/service.md).
        ({"detections": [{"label": "Chair", "likelihood": [3, 1]}]}, 400),
        ({"objects": {"Chair": 1}, "extra": True}, 422),
    ],
)
def test_bad_classification_requests(server: Server, body: dict, status: int) -> None:
    response = server.client.post("/classify", json=body)
    assert response.status_code == status, response.text
    assert response.json()["error"]


def test_writes_need_the_write_token(server: Server) -> None:
    body = {"id": "nope"}
    assert server.client.post("/maps", json=body).status_code == 401
    wrong = server.client.post("/maps", json=body, headers=server.auth("not-the-token"))
    assert wrong.status_code == 403
    assert server.client.put("/ontology", content="concept A").status_code == 401
    assert server.client.delete("/maps/sample").status_code == 401
    assert observe_without_token(server).status_code == 401
    assert server.client.get("/maps/nope").status_code == 404  # nothing was created


def observe_without_token(server: Server) -> httpx.Response:
    return server.client.post("/maps/sample/observations",
                              json={"odometry": {"x": 0, "y": 0, "theta": 0}})


def test_private_map_is_readable_only_with_its_token(server: Server) -> None:
    created = new_map(server, "secret", private=True)
    token = created["read_token"]
    assert token and created["private"] is True
    # Without its token a private map is absent (tests/test_api_hostile.py: every route).
    assert server.client.get("/maps/secret").status_code == 404
    assert server.client.get("/maps/secret", headers=server.auth("guess")).status_code == 404
    assert server.client.get("/maps/secret", headers=server.auth(token)).status_code == 200
    assert server.client.get("/maps/secret/regions", headers=server.auth(token)).status_code == 200
    query = {"q": "P(Office | region 0) map secret"}
    assert server.client.get("/query", params=query).status_code == 404
    # A read token does not allow writing.
    response = server.client.post("/maps/secret/observations", headers=server.auth(token),
                                  json={"odometry": {"x": 0, "y": 0, "theta": 0}})
    assert response.status_code == 403
    listed = [m["id"] for m in server.client.get("/maps").json()]
    assert "secret" not in listed and "sample" in listed
    assert "secret" in [m["id"] for m in server.client.get("/maps", headers=server.auth()).json()]


def test_observations_build_a_map_and_refusals_write_nothing(server: Server) -> None:
    new_map(server, "office-run")
    first = observe(server, "office-run", 0.0, {"Chair": 2, "Table": 1})
    assert first.status_code == 201 and first.json()["pose"] == 0
    assert observe(server, "office-run", 1.0, {"Monitor": 1}).json()["observations"] == 2
    refused = [
        observe(server, "office-run", 2.0, {"Chiar": 1}),
        observe(server, "office-run", 2.0, {}, relative=[
            {"target": 5, "pose": {"x": 0, "y": 0, "theta": 0}}]),
        server.client.post("/maps/office-run/observations", headers=server.auth(),
                           json={"odometry": {"x": "far", "y": 0, "theta": 0}}),
        server.client.post("/maps/office-run/observations", content=b"{not json",
                           headers={**server.auth(), "Content-Type": "application/json"}),
        server.client.post("/maps/office-run/observations", headers=server.auth(),
                           content=b'{"odometry": [0, 0, 0]}'),  # no content type
    ]
    assert [r.status_code for r in refused] == [400, 400, 422, 400, 415]
    with sqlite3.connect(server.data_dir / "credalmap.sqlite3") as db:
        logged = db.execute("SELECT seq FROM observations WHERE map_id = 'office-run' "
                            "ORDER BY seq").fetchall()
    assert logged == [(0,), (1,)]  # the refusals wrote nothing
    state = server.client.get("/maps/office-run").json()
    assert state["observations"] == 2 and [p["index"] for p in state["poses"]] == [0, 1]
    assert state["edges"] == [[0, 1]]
    region = state["regions"][0]
    assert region["objects"] == {"Chair": 2, "Table": 1, "Monitor": 1}
    assert sum(region["labels"].values()) == pytest.approx(1.0)


def test_a_jump_isam2_cannot_solve_does_not_stop_the_map(server: Server) -> None:
    new_map(server, "jumpy")
    assert observe(server, "jumpy", 0.0, {}).status_code == 201
    jump = {"odometry": {"x": 1e4, "y": 1e4, "theta": 0.0}}
    back = {"odometry": {"x": -1e4, "y": -1e4, "theta": 0.0}}
    for body in (jump, back):
        last = server.client.post("/maps/jumpy/observations", json=body, headers=server.auth())
        assert last.status_code == 201
    # iSAM2 refuses the next syncs (mapping.solver); the map goes on linearly
    for x in range(1, 12):
        assert observe(server, "jumpy", float(x), {}).status_code == 201
    state = server.client.get("/maps/jumpy").json()
    assert state["observations"] == 14
    assert all(math.isfinite(p["x"]) and math.isfinite(p["y"]) for p in state["poses"])


def test_detections_in_an_observation_are_counted(server: Server) -> None:
    new_map(server, "detected")
    detections = [{"label": "Board"}, {"label": "Board", "likelihood": [1.5, 3.0]},
                  {"label": "Chair"}]
    response = server.client.post("/maps/detected/observations", headers=server.auth(), json={
        "odometry": {"x": 0, "y": 0, "theta": 0}, "detections": detections})
    assert response.status_code == 201, response.text
    region = server.client.get("/maps/detected/regions").json()[0]
    assert region["objects"] == {"Board": 2, "Chair": 1}


def test_doubtful_detections_move_a_region_less_than_sure_ones(server: Server) -> None:
    """Oracle: one stop makes one region, whose label distribution is the credal point p
    of the classifier's label intervals for those detections times the stop's likelihood
    p / p(nothing seen), normalised (docs/design.md §5.5-5.6)."""
    labels = tuple(region_labels(ontology.default_ontology()))

    def point(objects: list[ObjectEvidence]) -> np.ndarray:
        intervals = label_intervals(ontology.default_ontology(), objects).intervals
        return interval_point(*conditioned(label_bounds(intervals, labels)))

    new_map(server, "hall-sure")
    new_map(server, "hall-doubtful")
    distributions = {}
    for map_id, likelihood in (("hall-sure", None), ("hall-doubtful", (1.2, 2.0))):
        detections = [{"label": name} if likelihood is None else
                      {"label": name, "likelihood": list(likelihood)}
                      for name in ("Sign", "Extinguisher")]
        response = server.client.post(f"/maps/{map_id}/observations", headers=server.auth(),
                                      json={"odometry": {"x": 0, "y": 0, "theta": 0},
                                            "detections": detections})
        assert response.status_code == 201, response.text
        (region,) = server.client.get(f"/maps/{map_id}/regions").json()
        evidence = [ObjectEvidence(d["label"], likelihood) for d in detections]
        intervals = label_intervals(ontology.default_ontology(), evidence).intervals
        posterior = point(evidence) ** 2 / point([])
        expected = dict(zip(labels, posterior / posterior.sum(), strict=True))
        assert region["labels"] == pytest.approx(expected, rel=1e-9)
        # the intervals shown, and a query of the region, read the same likelihoods
        assert set(region["intervals"]) == set(labels)
        for label in labels:
            shown = region["intervals"][label]
            assert (shown["lower"], shown["upper"]) == pytest.approx(intervals[label], rel=1e-9)
        answer = server.client.get("/query", params={
            "q": f"P(Hallway | region {region['id']}) map {map_id}"}).json()
        assert (answer["lower"], answer["upper"]) == pytest.approx(intervals["Hallway"],
                                                                   rel=1e-9)
        distributions[map_id] = region["labels"]
    sure, doubtful = distributions["hall-sure"], distributions["hall-doubtful"]
    assert max(sure, key=sure.get) == max(doubtful, key=doubtful.get) == "Hallway"
    assert 1 / len(labels) < doubtful["Hallway"] < sure["Hallway"]


def test_map_ids_are_slugs(server: Server) -> None:
    for bad in ("Upper", "a.b", "..", "../x", "x" * 80):
        assert server.client.post("/maps", json={"id": bad}, headers=server.auth()
                                  ).status_code == 422
    # Routes match map ids as slugs: a path holding none is no route (and no map).
    for bad in ("Upper", "a.b", "x" * 80):
        answer = server.client.get(f"/maps/{bad}")
        assert answer.status_code == 404 and "nothing is served at" in answer.json()["error"]
    assert server.client.get("/maps/%2e%2e%2fwrite-token").status_code in (404, 422)
    assert new_map(server, "dup")["id"] == "dup"
    assert server.client.post("/maps", json={"id": "dup"}, headers=server.auth()
                              ).status_code == 409


def test_oversized_bodies_are_refused(server: Server) -> None:
    big = {"objects": {"Chair": 1}, "pad": "x" * (2 << 20)}
    assert server.client.post("/classify", json=big).status_code == 413

    def chunks() -> Iterator[bytes]:
        for _ in range(40):
            yield b" " * 65536

    chunked = server.client.post("/classify", content=chunks(),
                                 headers={"content-type": "application/json"})
    assert chunked.status_code == 413
    assert server.client.put("/ontology", content=b"#" * (2 << 20),
                             headers=server.auth()).status_code == 413


def test_png_and_delete(server: Server) -> None:
    png = server.client.get("/maps/sample.png")
    assert png.status_code == 200 and png.content.startswith(b"\x89PNG\r\n\x1a\n")
    new_map(server, "short-lived")
    assert server.client.delete("/maps/short-lived", headers=server.auth()).status_code == 204
    assert server.client.get("/maps/short-lived").status_code == 404
    assert server.client.delete("/maps/short-lived", headers=server.auth()).status_code == 404


def test_concurrent_clients(server: Server) -> None:
    maps = [f"robot-{i}" for i in range(4)]
    for map_id in maps:
        new_map(server, map_id)
    statuses: list[int] = []
    lock = threading.Lock()

    def robot(map_id: str) -> None:
        with httpx.Client(base_url=server.url, timeout=60) as client:
            for step in range(5):
                body = {"odometry": {"x": float(step), "y": 0.0, "theta": 0.0},
                        "objects": {"Chair": 1 + step % 2}}
                r1 = client.post(f"/maps/{map_id}/observations", json=body,
                                 headers=server.auth())
                r2 = client.get("/query", params={"q": f"P(Office | pose {step}) map {map_id}"})
                with lock:
                    statuses.extend([r1.status_code, r2.status_code])

    threads = [threading.Thread(target=robot, args=(m,)) for m in maps]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert sorted(statuses) == [200] * 20 + [201] * 20
    for map_id in maps:
        assert server.client.get(f"/maps/{map_id}").json()["observations"] == 5


def test_concurrent_writers_on_one_map_get_distinct_poses(server: Server) -> None:
    new_map(server, "shared")
    poses: list[int] = []
    lock = threading.Lock()

    def writer(offset: float) -> None:
        with httpx.Client(base_url=server.url, timeout=60) as client:
            for step in range(4):
                r = client.post("/maps/shared/observations", headers=server.auth(), json={
                    "odometry": {"x": offset + step, "y": 0.0, "theta": 0.0}, "objects": {}})
                assert r.status_code == 201
                with lock:
                    poses.append(r.json()["pose"])

    threads = [threading.Thread(target=writer, args=(10.0 * i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert sorted(poses) == list(range(12))
    state = server.client.get("/maps/shared").json()
    assert state["observations"] == 12 and len(state["poses"]) == 12


def test_events_announce_new_observations(server: Server) -> None:
    new_map(server, "watched")
    seen: list[dict] = []
    with server.client.stream("GET", "/maps/watched/events") as stream:
        assert stream.headers["content-type"].startswith("text/event-stream")
        lines = stream.iter_lines()
        for line in lines:
            if line.startswith("data: "):
                seen.append(json.loads(line[6:]))
                if len(seen) == 1:
                    assert observe(server, "watched", 0.0, {"Chair": 1}).status_code == 201
                else:
                    break
    assert seen == [{"observations": 0}, {"observations": 1}]


def test_openapi_documents_the_resources(server: Server) -> None:
    paths = server.client.get("/openapi.json").json()["paths"]
    for path in ("/health", "/ontology", "/ontology/versions", "/classify", "/maps",
                 "/maps/{map_id}", "/maps/{map_id}.png", "/maps/{map_id}/observations",
                 "/maps/{map_id}/regions", "/maps/{map_id}/events", "/query"):
        assert path in paths, path


def test_web_page_and_static_files_are_served(server: Server) -> None:
    page = server.client.get("/")
    assert page.status_code == 200 and "<svg id=\"map\"" in page.text
    # the examples name the bundled ontology's first label
    assert 'value="P(Office | region 0)"' in page.text
    assert 'placeholder="the office is down the hall"' in page.text and "{{" not in page.text
    script = server.client.get("/static/app.js")
    assert script.status_code == 200 and "EventSource" in script.text
    assert server.client.get("/static/../store.py").status_code == 404
    assert server.client.get("/static/index.html").status_code == 404  # only ever filled in
