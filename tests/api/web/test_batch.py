"""``POST /maps/{id}/observations/batch`` over real HTTP, against its oracle: the same
stops posted one by one to a map of the same seed give the same map."""

from __future__ import annotations

import sqlite3

from api.service.limits import MAX_BATCH
from tests.support.api_server import Server


def stop(i: int) -> dict[str, object]:
    return {"odometry": {"x": 2.0 * i, "y": 0.0, "theta": 0.0},
            "objects": {"Chair": 2, "Table": 1} if i % 3 else {"Door": 1, "Sign": 1}}


def new_map(server: Server, map_id: str) -> None:
    response = server.client.post("/maps", json={"id": map_id, "seed": 5},
                                  headers=server.auth())
    assert response.status_code == 201, response.text


def test_a_batch_makes_the_map_posting_one_by_one_makes(server: Server) -> None:
    new_map(server, "single")
    new_map(server, "batched")
    for i in range(8):
        response = server.client.post("/maps/single/observations", json=stop(i),
                                      headers=server.auth())
        assert response.status_code == 201, response.text
    response = server.client.post("/maps/batched/observations/batch",
                                  json={"observations": [stop(i) for i in range(8)]},
                                  headers=server.auth())
    assert response.status_code == 201, response.text
    body = response.json()
    assert body["map"] == "batched" and body["observations"] == 8
    assert [a["pose"] for a in body["accepted"]] == list(range(8))
    single, batched = (server.client.get(f"/maps/{m}").json() for m in ("single", "batched"))
    assert batched["regions"] == single["regions"]
    assert batched["poses"] == single["poses"] and batched["edges"] == single["edges"]
    regions = {p: r["id"] for r in single["regions"] for p in r["poses"]}
    assert [a["region"] for a in body["accepted"]] == [regions[p] for p in range(8)]


def test_refused_batches_write_nothing(server: Server) -> None:
    new_map(server, "refusals")
    bad_target = dict(stop(2), relative=[{"target": 7, "pose": {"x": 0, "y": 0, "theta": 0}}])
    refused = {
        "a bad stop": server.client.post(
            "/maps/refusals/observations/batch", headers=server.auth(),
            json={"observations": [stop(0), stop(1), bad_target]}),
        "no token": server.client.post("/maps/refusals/observations/batch",
                                       json={"observations": [stop(0)]}),
        "empty": server.client.post("/maps/refusals/observations/batch",
                                    headers=server.auth(), json={"observations": []}),
        "too many": server.client.post(
            "/maps/refusals/observations/batch", headers=server.auth(),
            json={"observations": [stop(i) for i in range(MAX_BATCH + 1)]}),
        "no map": server.client.post("/maps/nowhere/observations/batch",
                                     headers=server.auth(), json={"observations": [stop(0)]}),
    }
    assert {k: r.status_code for k, r in refused.items()} == {
        "a bad stop": 400, "no token": 401, "empty": 422, "too many": 422, "no map": 404}
    assert refused["a bad stop"].json()["error"] == (
        "observation 2 of the batch: relative measurement to pose 7: only poses 0..1 exist "
        "before pose 2; nothing of the batch was applied")
    with sqlite3.connect(server.data_dir / "credalmap.sqlite3") as db:
        rows = db.execute("SELECT COUNT(*) FROM observations WHERE map_id = 'refusals'"
                          ).fetchone()
    assert rows == (0,)
    assert server.client.get("/maps/refusals").json()["observations"] == 0
    server.assert_no_server_errors()
