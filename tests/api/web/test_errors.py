"""What the service answers when something fails: the project's input errors are a 4xx
with their message; a broken invariant, or any error that is not refused input, is a 500
whose error id is in the body and in the server's log line with the traceback.

The app runs behind a real uvicorn server on loopback, in this process, so a failure can
be injected into the request path with ``monkeypatch``; requests go over real HTTP.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import httpx
import pytest
import uvicorn

from api.service.classifier import Classifier
from api.service.settings import Settings
from api.web.app import create_app
from mapping.errors import MapInputError
from mapping.filter import ParticleFilter
from ontology.errors import InternalError
from tests.support.api_server import free_port

STARTUP_SECONDS = 30.0


class Service:
    def __init__(self, client: httpx.Client, token: str) -> None:
        self.client = client
        self.auth = {"Authorization": f"Bearer {token}"}

    def observe(self, map_id: str, x: float, objects: dict[str, int],
                **extra: object) -> httpx.Response:
        body = {"odometry": {"x": x, "y": 0.0, "theta": 0.0}, "objects": objects, **extra}
        return self.client.post(f"/maps/{map_id}/observations", json=body, headers=self.auth)

    def observations(self, map_id: str) -> int:
        response = self.client.get(f"/maps/{map_id}")
        assert response.status_code == 200, response.text
        return int(response.json()["observations"])


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    app = create_app(Settings(data_dir=tmp_path / "data", load_sample=False))
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port,
                                           log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + STARTUP_SECONDS
    while not server.started:
        assert time.monotonic() < deadline, "uvicorn did not start"
        time.sleep(0.05)
    # No kept-alive connections: the server closes one after a 500 (Starlette re-raises
    # the error to uvicorn once the answer is sent).
    no_reuse = httpx.Limits(max_keepalive_connections=0)
    with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30.0,
                      limits=no_reuse) as client:
        service = Service(client, app.state.services.write_token)
        response = client.post("/maps", json={"id": "lab"}, headers=service.auth)
        assert response.status_code == 201, response.text
        assert service.observe("lab", 0.0, {"Chair": 1, "Table": 1}).status_code == 201
        yield service
    server.should_exit = True
    thread.join(timeout=10)
    app.state.services.close()


def _raising(error: Exception) -> Callable[..., object]:
    def fail(*args: object, **kwargs: object) -> object:
        raise error

    return fail


def _logged_errors(caplog: pytest.LogCaptureFixture) -> list[logging.LogRecord]:
    return [r for r in caplog.records
            if r.name == "credalmap.api" and r.levelno >= logging.ERROR]


@pytest.mark.parametrize("error", [
    InternalError("the pose bookkeeping lost node 1"),
    ValueError("operands could not be broadcast together"),  # a bug deep in a library
], ids=["internal", "library-value-error"])
def test_a_bug_in_the_map_is_a_500_with_an_error_id_in_the_log(
        service: Service, monkeypatch: pytest.MonkeyPatch,
        caplog: pytest.LogCaptureFixture, error: Exception) -> None:
    monkeypatch.setattr(ParticleFilter, "step", _raising(error))
    with caplog.at_level(logging.ERROR, logger="credalmap.api"):
        response = service.observe("lab", 1.0, {"Chair": 1})
    assert response.status_code == 500, response.text
    body = response.json()
    error_id = body["error_id"]
    assert len(error_id) == 12 and int(error_id, 16) >= 0
    assert body["error"] == f"internal error {error_id} (logged on the server)"
    assert str(error) not in response.text  # the reason stays in the log
    [record] = _logged_errors(caplog)
    assert error_id in record.getMessage()
    assert "POST /maps/lab/observations" in record.getMessage()
    assert record.exc_info is not None and record.exc_info[1] is error
    assert "Traceback" in caplog.text and str(error) in caplog.text
    monkeypatch.undo()
    assert service.observations("lab") == 1  # the failed observation changed nothing
    assert service.observe("lab", 1.0, {"Chair": 1}).status_code == 201


def test_two_failures_get_two_error_ids(service: Service, monkeypatch: pytest.MonkeyPatch,
                                        caplog: pytest.LogCaptureFixture) -> None:
    monkeypatch.setattr(Classifier, "label_intervals", _raising(InternalError("no intervals")))
    with caplog.at_level(logging.ERROR, logger="credalmap.api"):
        first = service.client.get("/maps/lab/regions")
        second = service.client.get("/maps/lab/regions")
    assert first.status_code == second.status_code == 500
    ids = [first.json()["error_id"], second.json()["error_id"]]
    assert ids[0] != ids[1]
    logged = [r.getMessage() for r in _logged_errors(caplog)]
    assert len(logged) == 2 and all(i in m for i, m in zip(ids, logged, strict=True))


def test_the_maps_input_error_is_a_400_with_its_message(
        service: Service, monkeypatch: pytest.MonkeyPatch) -> None:
    refused = MapInputError("frame 1: detections ['Chair'] do not count as its objects {}")
    monkeypatch.setattr(ParticleFilter, "step", _raising(refused))
    response = service.observe("lab", 1.0, {"Chair": 1})
    assert response.status_code == 400, response.text
    assert response.json() == {"error": str(refused), "details": []}
    monkeypatch.undo()
    assert service.observations("lab") == 1


def test_the_pose_solvers_refusal_is_a_400(service: Service,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """gtsam raises a plain ``RuntimeError`` for an ill-posed pose problem: the observation
    is refused, the map stays."""
    ill_posed = RuntimeError("Indeterminant linear system detected while working near "
                             "variable 1")
    monkeypatch.setattr(ParticleFilter, "step", _raising(ill_posed))
    response = service.observe("lab", 1.0, {"Chair": 1})
    assert response.status_code == 400, response.text
    assert "the pose solver failed (Indeterminant linear system" in response.json()["error"]


@pytest.mark.parametrize(("body", "message"), [
    ({"objects": {"Sofa": 1}}, "unknown object concept 'Sofa'; known labels: Board"),
    ({"objects": {"Chair": 1},
      "relative": [{"target": 9, "pose": {"x": 0.0, "y": 0.0, "theta": 0.0}}]},
     "relative measurement to pose 9: only poses 0..0 exist before pose 1"),
    ({"objects": {}, "label_text": "this is is the office"},
     "cannot read the description: column 9: unexpected 'is'"),
], ids=["unknown-object", "relative-target", "description"])
def test_input_errors_still_answer_400_with_their_messages(
        service: Service, body: dict[str, object], message: str) -> None:
    response = service.client.post(
        "/maps/lab/observations", headers=service.auth,
        json={"odometry": {"x": 1.0, "y": 0.0, "theta": 0.0}, **body})
    assert response.status_code == 400, response.text
    assert message in response.json()["error"]
    assert service.observations("lab") == 1
