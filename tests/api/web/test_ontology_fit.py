"""Replacing the ontology under stored maps, over real HTTP: a PUT that would break a map
is a 409 that stores nothing; a forced one leaves that map answering 409 until an
ontology fits it again (a restored version); a hand edit that would break a map is not
loaded. Private maps are named to the write token's holder only.

The tests run in order on one server of the module's own (each one starts from the state
the one before it left).
"""

from __future__ import annotations

import time

import pytest

import ontology
from tests.support.api_server import Server

HOME = ontology.DEFAULT_ONTOLOGY_PATH.with_name("home.cralc").read_text(encoding="utf-8")
INDOOR = ontology.DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8")
#: What the indoor maps below use that the home ontology lacks (Hallway and Door it has).
PUBLIC_MISSING = ["Office", "Classroom", "Chair", "Table"]
PRIVATE_MISSING = ["Office", "Classroom", "Monitor"]


def put(server: Server, text: str, **params: str):
    return server.client.put("/ontology", content=text.encode(), params=params,
                             headers=server.auth())


def versions(server: Server) -> int:
    return len(server.client.get("/ontology/versions").json())


def wait_for(condition, seconds: float = 30.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "condition not reached in time"
        time.sleep(0.1)


@pytest.fixture(scope="module")
def maps(server: Server) -> dict[str, str]:
    """A public and a private map under the bundled ontology; the private one's token."""
    tokens = {}
    for map_id, private, objects in (("pub", False, {"Chair": 2, "Table": 1, "Door": 1}),
                                     ("priv", True, {"Monitor": 1, "Door": 1})):
        created = server.client.post("/maps", json={"id": map_id, "private": private},
                                     headers=server.auth())
        assert created.status_code == 201, created.text
        tokens[map_id] = created.json().get("read_token")
        observed = server.client.post(f"/maps/{map_id}/observations", headers=server.auth(),
                                      json={"odometry": [0, 0, 0], "objects": objects})
        assert observed.status_code == 201, observed.text
    return tokens


def test_an_ontology_whose_places_cannot_be_classified_is_a_400(server: Server, maps) -> None:
    rootless = HOME.split("# --- Grounding roles")[0]  # no roots, none by default
    before = versions(server)
    refused = put(server, rootless)
    assert refused.status_code == 400, refused.text
    assert "places cannot be classified until a place root is declared" in refused.text
    assert versions(server) == before


def test_a_put_that_breaks_maps_is_a_409_that_stores_nothing(server: Server, maps) -> None:
    before = versions(server)
    refused = put(server, HOME)
    assert refused.status_code == 409, refused.text
    body = refused.json()
    assert "2 stored map(s)" in body["error"] and "force=true" in body["error"]
    public, private = sorted(body["details"], key=lambda d: "priv" in d)
    assert public == "map 'pub' uses region labels Office, Classroom and objects Chair, Table"
    assert private == "map 'priv' uses region labels Office, Classroom and objects Monitor"
    assert versions(server) == before
    assert server.client.get("/ontology").text == INDOOR
    assert (server.data_dir / "ontology.cralc").read_text() == INDOOR
    assert server.client.get("/maps/pub/regions").status_code == 200


def test_a_forced_put_leaves_the_maps_refused_naming_what_they_lack(
        server: Server, maps) -> None:
    before = versions(server)
    forced = put(server, HOME, force="true")
    assert forced.status_code == 200, forced.text
    assert forced.json()["version"] == before + 1 and versions(server) == before + 1
    assert server.client.get("/ontology").text == HOME
    for path in ("/maps/pub/regions", "/maps/pub"):
        refused = server.client.get(path)
        assert refused.status_code == 409, refused.text
        assert f"version {before + 1}" in refused.json()["error"]
        assert all(c in refused.json()["error"] for c in PUBLIC_MISSING)
    query = server.client.get("/query", params={"q": "P(Office | region 0) map pub"})
    assert query.status_code == 409
    written = server.client.post("/maps/pub/observations", headers=server.auth(),
                                 json={"odometry": [1, 0, 0], "objects": {"Door": 1}})
    assert written.status_code == 409
    # the private map: 404 to a stranger as ever, 409 to its reader
    assert server.client.get("/maps/priv/regions").status_code == 404
    own = server.client.get("/maps/priv/regions", headers=server.auth(maps["priv"]))
    assert own.status_code == 409 and all(c in own.json()["error"] for c in PRIVATE_MISSING)


def test_health_names_the_maps_to_the_write_token_holder_only(server: Server, maps) -> None:
    stranger = server.client.get("/health").json()
    assert stranger["maps_not_fitting"] is None and "priv" not in str(stranger)
    writer = server.client.get("/health", headers=server.auth()).json()
    listed = {m["map"]: m["missing"] for m in writer["maps_not_fitting"]}
    assert listed == {"pub": PUBLIC_MISSING, "priv": PRIVATE_MISSING}


def test_a_new_map_under_the_forced_ontology_works(server: Server, maps) -> None:
    created = server.client.post("/maps", json={"id": "house"}, headers=server.auth())
    assert created.status_code == 201
    observed = server.client.post("/maps/house/observations", headers=server.auth(),
                                  json={"odometry": [0, 0, 0],
                                        "objects": {"Fridge": 1, "Stove": 1, "Door": 1}})
    assert observed.status_code == 201, observed.text
    regions = server.client.get("/maps/house/regions").json()
    assert set(regions[0]["labels"]) == {"Kitchen", "Bathroom", "Bedroom", "LivingRoom",
                                         "Hallway"}


def test_restoring_the_old_version_is_checked_against_the_new_map_too(
        server: Server, maps) -> None:
    assert server.client.post("/ontology/versions/1/restore").status_code == 401
    assert server.client.post("/ontology/versions/99/restore",
                              headers=server.auth()).status_code == 404
    before = versions(server)
    refused = server.client.post("/ontology/versions/1/restore", headers=server.auth())
    assert refused.status_code == 409, refused.text  # the house map uses Kitchen, Fridge...
    assert refused.json()["details"] == [
        "map 'house' uses region labels Kitchen, Bathroom, Bedroom, LivingRoom and objects "
        "Fridge, Stove"]
    assert versions(server) == before and server.client.get("/ontology").text == HOME
    assert server.client.delete("/maps/house", headers=server.auth()).status_code == 204
    restored = server.client.post("/ontology/versions/1/restore", headers=server.auth())
    assert restored.status_code == 200, restored.text
    assert restored.json()["source"] == "restore" and restored.json()["current"]
    assert server.client.get("/ontology").text == INDOOR
    assert server.client.get("/maps/pub/regions").status_code == 200
    own = server.client.get("/maps/priv/regions", headers=server.auth(maps["priv"]))
    assert own.status_code == 200
    assert server.client.get("/health", headers=server.auth()).json()["maps_not_fitting"] == []


def test_a_hand_edit_that_breaks_maps_is_not_loaded(server: Server, maps) -> None:
    version = server.client.get("/health").json()["ontology_version"]
    (server.data_dir / "ontology.cralc").write_text(HOME)
    # The watcher may catch the file half-written (a syntax error, reported the same way):
    # wait for its verdict on the whole text.
    wait_for(lambda: server.client.get("/health", headers=server.auth()).json()[
        "ontology_file_misfits"])
    stranger = server.client.get("/health").json()
    assert "not loaded" in stranger["ontology_file_error"]
    assert "priv" not in str(stranger) and stranger["ontology_file_misfits"] is None
    assert stranger["ontology_version"] == version
    writer = server.client.get("/health", headers=server.auth()).json()
    assert {m["map"] for m in writer["ontology_file_misfits"]} == {"pub", "priv"}
    assert server.client.get("/ontology").text == INDOOR
    assert server.client.get("/maps/pub/regions").status_code == 200
    assert "stored map(s) use concepts it lacks" in server.log
    # mended: the file is loaded again, and the error is gone
    (server.data_dir / "ontology.cralc").write_text(INDOOR + "\n# mended\n")
    wait_for(lambda: server.client.get("/ontology").text.endswith("# mended\n"))
    assert server.client.get("/health").json()["ontology_file_error"] is None
