"""The service under hostile input, over real HTTP: absurd queries and bodies are 4xx
answers that name the limit, before they cost work; the server, limited to 2 GB of
address space, survives them all; private maps cannot be told from absent ones; writes
check the token before the body; refusals say where a body broke.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import httpx
import pytest

from api.service.limits import MAX_QUERY_LENGTH, Limits
from tests.support.api_server import Server, running

LABELS = ["Chair", "Table", "Monitor", "Cabinet", "Door", "Board", "Sign", "Printer",
          "Extinguisher", "Switchbox"]
BUDGET = Limits().max_grounding_nodes
GIB = 1 << 30


#: The module's server (tests/api/web/conftest.py) may map 2 GB of address space at most.
pytestmark = pytest.mark.server(sample=True, address_space=2 * GIB)


def query(server: Server, text: str, **headers: str) -> httpx.Response:
    return server.client.get("/query", params={"q": text}, headers=headers)


def peak_memory(server: Server) -> int:
    """The server process's largest resident set so far, in bytes (VmHWM)."""
    assert server.process is not None
    status = Path(f"/proc/{server.process.pid}/status").read_text()
    (line,) = [line for line in status.splitlines() if line.startswith("VmHWM:")]
    return int(line.split()[1]) * 1024


# -- bounded work -------------------------------------------------------------------
WIDE = " or ".join(f"some near.only near.({a} or {b})"
                   for a, b in list(itertools.permutations(LABELS, 2))[:40])
HOSTILE_QUERIES = [
    # (query, what the refusal must name)
    ("P(Office|objects Chair=999999999)", "count of Chair 999999999 is over the limit of 1000"),
    ("P(Office|objects Chair=10000000)", "count of Chair 10000000 is over the limit of 1000"),
    ("P(" + "not " * 330 + "Office|region 1)", "nested more than 32 deep"),
    ("P(" + "not some near." * 140 + "Chair|region 3)", "nested more than 32 deep"),
    (f"P({WIDE}|objects {','.join(f'{label}=1' for label in LABELS)})",
     f"over the limit max_grounding_nodes={BUDGET}"),
    ("P(Office|pose 99999999999)", "pose index 99999999999 is over the limit of 999999999"),
]


@pytest.mark.parametrize(("text", "named"), HOSTILE_QUERIES)
def test_a_hostile_query_is_a_400_naming_its_limit(server: Server, text: str, named: str
                                                   ) -> None:
    assert len(text) <= MAX_QUERY_LENGTH
    answer = query(server, text)
    assert answer.status_code == 400, answer.text
    assert named in answer.json()["error"]


def test_queries_and_bodies_over_the_limits_are_refused_and_the_server_lives(server: Server
                                                                            ) -> None:
    """After every hostile input of the module so far and these, a 2 GB server answers."""
    too_long = query(server, "P(" + "Office or " * 300 + "Office|region 1)")
    assert too_long.status_code == 422 and str(MAX_QUERY_LENGTH) in too_long.text
    distinct = [{"label": LABELS[k % 10], "likelihood": [1.0 + k / 1000, 5.0]}
                for k in range(1000)]
    soft = server.client.post("/classify", json={"detections": distinct})
    assert soft.status_code == 400, soft.text
    assert f"max_grounding_nodes={BUDGET}" in soft.json()["error"]
    counted = server.client.post("/classify", json={"objects": {"Chair": 1001}})
    assert counted.status_code == 422 and "1000" in counted.text
    # Within the limits, the same kinds of request are served.
    assert query(server, "P(" + "not some near." * 16 + "Chair|region 3)").status_code == 200
    assert query(server, "P(Office|objects Chair=1000)").status_code == 200
    assert server.client.post("/classify", json={"detections": distinct[:12]}).status_code == 200
    assert server.alive and server.client.get("/health").status_code == 200
    assert peak_memory(server) < GIB


def test_an_ontology_the_service_cannot_ground_is_refused(server: Server) -> None:
    bundled = server.client.get("/ontology").text
    names = [f"Step{k}" for k in range(201)]
    chained = bundled + "\n".join([
        f"concept Chained, {', '.join(names)}", f"P({names[-1]}) in [0.2, 0.8]",
        "Chained equiv Environment and Step0",
        *(f"{a} equiv not {b}" for a, b in zip(names, names[1:], strict=False))]) + "\n"
    refused = server.client.put("/ontology", content=chained.encode(),
                                headers={**server.auth(), "Content-Type": "text/plain"})
    assert refused.status_code == 400, refused.text
    assert "nests 40" in refused.text and "at most 128" in refused.text
    deep = bundled + "concept Deep\nDeep equiv Environment and " + "not " * 40 + "Room\n"
    refused = server.client.put("/ontology", content=deep.encode(),
                                headers={**server.auth(), "Content-Type": "text/plain"})
    assert refused.status_code == 400
    (problem,) = refused.json()["details"]
    line = deep.count("\n")
    assert problem.startswith(f"<request>:{line}:") and "nested more than 32 deep" in problem
    assert server.client.get("/ontology").text == bundled


def test_body_limits_are_the_route_s_not_the_content_type_s(server: Server) -> None:
    big = b"concept A\n" * 150_000  # 1.5 MB: over the 1 MiB of text bodies
    for content_type in ("text/plain", "multipart/form-data; boundary=x"):
        refused = server.client.put("/ontology", content=big,
                                    headers={**server.auth(), "Content-Type": content_type})
        assert refused.status_code == 413, refused.text
        assert "max_body_bytes" in refused.json()["error"]
    # An upload route takes more: a 2 MB file is read (and refused as no image).
    image = server.client.post("/classify/image", files={"image": ("x.png", b"\0" * (2 << 20))})
    assert image.status_code == 400 and "image" in image.text
    huge = server.client.post("/classify/image", files={"image": ("x.png", b"\0" * (17 << 20))})
    assert huge.status_code == 413 and "max_upload_bytes" in huge.json()["error"]


# -- private maps -------------------------------------------------------------------
def read_routes(map_id: str) -> list[tuple[str, dict[str, str]]]:
    """Every read that names a map: path and query parameters."""
    return [(f"/maps/{map_id}", {}), (f"/maps/{map_id}.png", {}),
            (f"/maps/{map_id}/regions", {}), (f"/maps/{map_id}/events", {}),
            (f"/maps/{map_id}/descriptions", {}), (f"/maps/{map_id}/question", {}),
            ("/query", {"q": f"P(Office | region 0) map {map_id}"}),
            ("/query", {"q": f"P(Office | pose 0) map {map_id}"})]


def answers(server: Server, map_id: str, token: str | None) -> list[tuple[int, str, str]]:
    headers = server.auth(token) if token else {}
    out = []
    for path, params in read_routes(map_id):
        response = server.client.get(path, params=params, headers=headers)
        out.append((response.status_code, response.headers["content-type"], response.text))
    return out


def test_a_private_map_is_an_absent_map_to_a_stranger(server: Server) -> None:
    before = {token: answers(server, "hidden", token) for token in (None, "a-guess")}
    anonymous_health = server.client.get("/health").json()["maps"]
    writer_health = server.client.get("/health", headers=server.auth()).json()["maps"]
    assert all(status == 404 for status, _, _ in before[None])

    created = server.client.post("/maps", json={"id": "hidden", "private": True},
                                 headers=server.auth()).json()
    stop = {"odometry": [0, 0, 0], "objects": {"Chair": 2, "Table": 1}}
    assert server.client.post("/maps/hidden/observations", json=stop,
                              headers=server.auth()).status_code == 201
    for token in (None, "a-guess"):
        assert answers(server, "hidden", token) == before[token]
    assert server.client.get("/health").json()["maps"] == anonymous_health
    assert server.client.get("/health", headers=server.auth()).json()["maps"] == (
        writer_health + 1)
    assert "hidden" not in [m["id"] for m in server.client.get("/maps").json()]
    # Its own token and the write token read it.
    for token in (created["read_token"], server.token):
        assert server.client.get("/maps/hidden", headers=server.auth(token)).status_code == 200
        answer = query(server, "P(Office | region 0) map hidden", **server.auth(token))
        assert answer.status_code == 200, answer.text


# -- the contract ---------------------------------------------------------------------
WRITES = [("POST", "/maps"), ("POST", "/maps/sample/observations"),
          ("POST", "/maps/sample/descriptions"), ("POST", "/maps/sample/answers"),
          ("POST", "/maps/sample/question"), ("DELETE", "/maps/sample"),
          ("PUT", "/ontology")]
BAD_BODIES = [b"{not json", b'{"id": 5, "odometry": "x"}', b"[1, 2",
              json.dumps({"text": "x" * 5000}).encode()]


@pytest.mark.parametrize(("method", "path"), WRITES)
def test_a_write_checks_the_token_before_the_body(server: Server, method: str, path: str
                                                  ) -> None:
    json_body = {"Content-Type": "application/json"}
    for body in BAD_BODIES:
        anonymous = server.client.request(method, path, content=body, headers=json_body)
        assert anonymous.status_code == 401, (body, anonymous.text)
        wrong = server.client.request(method, path, content=body,
                                      headers={**json_body, **server.auth("not-the-token")})
        assert wrong.status_code == 403, (body, wrong.text)
    assert server.client.get("/maps/sample").status_code == 200  # nothing was deleted


def test_a_body_that_is_not_json_says_where_it_broke(server: Server) -> None:
    body = b'{"odometry": [0, 0, 0],\n "objects": {"Chair": 1,}}'
    refused = server.client.post("/maps/sample/observations", content=body,
                                 headers={**server.auth(), "Content-Type": "application/json"})
    assert refused.status_code == 400
    assert refused.json()["error"] == ("the body is not JSON: line 2, column 25: Expecting "
                                       "property name enclosed in double quotes")
    unlabelled = server.client.post("/classify", content=b'{"objects": {"Chair": 1}}')
    assert unlabelled.status_code == 415 and "application/json" in unlabelled.json()["error"]


@pytest.mark.parametrize("odometry", [{"x": True, "y": 0, "theta": 0},
                                      {"x": "1.0", "y": 0, "theta": 0},
                                      [0, 0], [0, "0", 0], [True, 0, 0]])
def test_numbers_are_numbers(server: Server, odometry: object) -> None:
    refused = server.client.post("/maps/sample/observations", json={"odometry": odometry},
                                 headers=server.auth())
    assert refused.status_code == 422, refused.text


def test_odometry_is_an_object_or_a_list_and_both_mean_the_same(server: Server) -> None:
    for map_id in ("as-objects", "as-lists"):
        server.client.post("/maps", json={"id": map_id}, headers=server.auth())
    stops = [(0.0, 0.0, 0.0), (1.5, 0.2, 0.1), (0.1, 0.05, 3.0)]
    for index, (x, y, theta) in enumerate(stops):
        # The last stop is back at the first: a relative measurement to pose 0.
        back = index == len(stops) - 1
        relative = [{"target": 0, "pose": {"x": 0.1, "y": 0.05, "theta": 3.0}}] if back else []
        as_object = {"odometry": {"x": x, "y": y, "theta": theta}, "objects": {"Chair": 2},
                     "relative": relative}
        as_list = {"odometry": [x, y, theta], "objects": {"Chair": 2.0},  # 2.0: an integer
                   "relative": [{**m, "pose": [0.1, 0.05, 3.0]} for m in relative]}
        for map_id, body in (("as-objects", as_object), ("as-lists", as_list)):
            done = server.client.post(f"/maps/{map_id}/observations", json=body,
                                      headers=server.auth())
            assert done.status_code == 201, done.text
    objects, lists = (server.client.get(f"/maps/{m}").json() for m in ("as-objects", "as-lists"))
    assert objects["poses"] == lists["poses"] and objects["edges"] == lists["edges"]


@pytest.mark.parametrize(("method", "path", "allowed"), [
    ("TRACE", "/maps", "GET, POST"), ("PATCH", "/maps/sample", "GET, DELETE"),
    ("PUT", "/maps/sample.png", "GET"), ("TRACE", "/health", "GET"),
    ("DELETE", "/static/app.js", "GET, HEAD"),
])
def test_a_wrong_method_is_a_405_with_allow(server: Server, method: str, path: str,
                                            allowed: str) -> None:
    answer = server.client.request(method, path)
    assert answer.status_code == 405 and answer.headers["allow"] == allowed
    assert answer.headers["content-type"] == "application/json"


def test_the_interactive_docs_need_no_network(server: Server) -> None:
    """Every script and style sheet of /docs and /redoc is served by the service itself
    (tests/test_api_page.py renders them in a browser with no network)."""
    for page in ("/docs", "/redoc"):
        html = server.client.get(page).text
        assets = [part.split('"')[1] for part in html.split("src=")[1:]]
        assets += [part.split("'")[1] if part[0] == "'" else part.split('"')[1]
                   for part in html.split("href=")[1:]]
        assert assets and all(a.startswith("/") for a in assets), assets
        for asset in assets:
            assert server.client.get(asset).status_code == 200, asset


def test_write_routes_declare_the_bearer_scheme(server: Server) -> None:
    schema = server.client.get("/openapi.json").json()
    assert schema["components"]["securitySchemes"]["bearer"] == {
        "type": "http", "scheme": "bearer",
        "description": schema["components"]["securitySchemes"]["bearer"]["description"]}
    for path, item in schema["paths"].items():
        for method, operation in item.items():
            writes = method in ("post", "put", "delete") and not path.startswith("/classify")
            assert ("security" in operation) == writes, (method, path)
            if writes:
                assert operation["security"] == [{"bearer": []}]
                assert {"401", "403"} <= operation["responses"].keys()


# -- the rate limit ---------------------------------------------------------------------
@pytest.mark.slow
def test_a_rate_limit_answers_429_with_retry_after(tmp_path: Path) -> None:
    with running(Server(tmp_path / "data", options=["--rate-limit", "5"])) as srv:
        # /health answered once while starting: four requests are left this minute.
        statuses = [srv.client.get("/ontology/versions").status_code for _ in range(4)]
        refused = srv.client.get("/ontology/versions")
        assert statuses == [200] * 4 and refused.status_code == 429
        assert int(refused.headers["retry-after"]) >= 1
        assert "max_requests_per_minute" in refused.json()["error"]
        # The holder of the write token is never limited.
        for _ in range(8):
            assert srv.client.get("/ontology/versions", headers=srv.auth()).status_code == 200
