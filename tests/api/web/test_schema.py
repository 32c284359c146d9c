"""The service against its published OpenAPI schema: ``schemathesis run --checks all``
(every check: no 5xx, statuses, content types, headers and bodies as documented,
schema-invalid data refused, schema-valid data accepted, ``Allow`` on 405, auth not
ignored, ...) on a real server, with the write token, a bounded number of examples.

The run's configuration is derived from the schema, not tuned to pass: map ids in paths
aim at a map that exists (a random id is almost never one); and an operation documents
its 400 when the schema allows a request the service refuses (a malformed query, an
unreadable sentence, an ontology that does not validate), so that status is among those
``positive_data_acceptance`` expects for it. schemathesis runs as its own command, so
nothing of it is imported when tests are collected.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.api_server import Server

#: Generated requests to every operation of the schema, in two runs.
pytestmark = pytest.mark.slow

FUZZ_MAP = "fuzz"
EXAMPLES = 15
SEED = 20
#: What positive_data_acceptance accepts by default (schemathesis' documented list).
ACCEPTED = ["2xx", "3xx", "401", "403", "404", "409", "429", "5xx"]


@pytest.fixture(scope="module")
def schema(server: Server) -> dict:
    """The published schema, once the map the runs aim at exists and has poses (so that
    descriptions and questions have a map)."""
    created = server.client.post("/maps", json={"id": FUZZ_MAP}, headers=server.auth())
    assert created.status_code == 201, created.text
    for x in (0.0, 2.0, 4.0):
        stop = {"odometry": [x, 0.0, 0.0], "objects": {"Chair": 1, "Table": 1}}
        assert server.client.post(f"/maps/{FUZZ_MAP}/observations", json=stop,
                                  headers=server.auth()).status_code == 201
    published: dict = server.client.get("/openapi.json").json()
    return published


def schemathesis_config(schema: dict, map_id: str | None) -> str:
    """The TOML configuration of a run (module docstring); ``map_id``: the map every path
    but DELETE's names, or None to leave path ids to the run."""
    lines = []
    if map_id is not None:
        # Deleting the map would leave every later request a 404.
        lines += ["[[operations]]", 'exclude-name = "DELETE /maps/{map_id}"',
                  f'parameters = {{ "path.map_id" = "{map_id}" }}', ""]
    refusing = sorted(f"{method.upper()} {path}" for path, item in schema["paths"].items()
                      for method, operation in item.items() if "400" in operation["responses"])
    expected = ", ".join(f'"{status}"' for status in [*ACCEPTED, "400"])
    lines += ["[[operations]]", f"include-name = {json.dumps(refusing)}",
              f"checks.positive_data_acceptance.expected-statuses = [{expected}]"]
    return "\n".join(lines) + "\n"


def schemathesis(server: Server, schema: dict, folder: Path, phases: str,
                 map_id: str | None) -> str:
    """Run ``schemathesis run --checks all`` for these phases; its report, once it passed."""
    folder.mkdir()
    config = folder / "schemathesis.toml"
    config.write_text(schemathesis_config(schema, map_id))
    command = [
        str(Path(sys.executable).with_name("schemathesis")), "--config-file", str(config),
        "run", f"{server.url}/openapi.json", "--checks", "all", "--phases", phases,
        "--max-examples", str(EXAMPLES), "--seed", str(SEED), "--no-color",
        "--generation-database", "none", "--request-timeout", "30",
        # The event stream never ends by design; tests/api/web/test_service.py reads it.
        "--exclude-path-regex", "/events$",
        "--header", f"Authorization: Bearer {server.token}",
    ]
    run = subprocess.run(command, capture_output=True, text=True, cwd=folder, timeout=300)
    report = run.stdout + run.stderr
    assert run.returncode == 0, report[-6000:]
    summary = report.split("SUMMARY")[-1]
    assert " passed" in summary and "Failures:" not in summary, summary
    return report


def test_the_service_is_what_its_schema_says(server: Server, schema: dict,
                                             tmp_path: Path) -> None:
    operations = sum(len(item) for item in schema["paths"].values()) - 1  # less the events
    # Generated requests aimed at a map that exists, then sequences of requests on the
    # maps the run creates itself (which a fixed map id would defeat).
    report = schemathesis(server, schema, tmp_path / "requests", "examples,coverage,fuzzing",
                          FUZZ_MAP)
    assert f"Tested: {operations}" in report, report[-2000:]
    schemathesis(server, schema, tmp_path / "sequences", "stateful", None)
