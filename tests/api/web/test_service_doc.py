"""docs/service.md's examples stay true: every ``$ curl`` command it shows runs, in order,
against a fresh ``credalmap serve``, and answers with the status it shows (200 where it
shows none), an error with the very message shown, a success with the fields shown.
Numbers depend on the map, so only the fields of a success are compared."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from ontology import DEFAULT_ONTOLOGY_PATH
from tests.support import ROOT
from tests.support.api_server import Server, running
from tests.test_readme import write_camera_frame

DOC = (ROOT / "docs" / "service.md").read_text(encoding="utf-8")
STATUS = re.compile(r"\s+\((\d{3})[^)]*\)$")


def examples() -> list[tuple[str, str]]:
    """(command, the response shown) for each ``$ curl`` of the page, in order. A command
    goes on while a quote is open or a line ends in a backslash; its response is the
    lines after it, up to a blank line."""
    found = []
    lines = iter(DOC.splitlines())
    for line in lines:
        if not line.startswith("    $ curl"):
            continue
        command = [line[6:]]
        while command[-1].endswith("\\") or "\n".join(command).count("'") % 2:
            command.append(next(lines))
        response = []
        for follow in lines:
            if not follow.strip():
                break
            response.append(follow.strip())
        found.append(("\n".join(command), "\n".join(response)))
    return found


def shown(response: str) -> tuple[int, object | None]:
    """The status shown with a response (200 if none) and its JSON when it is whole."""
    match = STATUS.search(response)
    status = int(match.group(1)) if match else 200
    body = STATUS.sub("", response)
    try:
        return status, json.loads(body)
    except ValueError:  # trimmed with … or not JSON
        return status, None


def test_the_page_shows_examples_of_every_write() -> None:
    commands = " ".join(command for command, _ in examples())
    for write in ("-X POST $B/maps ", "/observations ", "/observations/image", "/descriptions",
                  "-X POST $B/maps/lab/question", "/answers", "-X PUT $B/ontology",
                  "-X POST $B/classify "):
        assert write in commands, write


@pytest.mark.skipif(shutil.which("curl") is None, reason="the examples use curl")
@pytest.mark.slow
def test_the_examples_answer_as_shown(tmp_path: Path) -> None:
    here = tmp_path / "here"
    here.mkdir()
    bad = DOC.split("With `bad.cralc`\n\n")[1].split("\n\n")[0]
    (here / "bad.cralc").write_text("\n".join(line[4:] for line in bad.splitlines()) + "\n")
    (here / "indoor.cralc").write_text(DEFAULT_ONTOLOGY_PATH.read_text().replace(
        "P(contains) in [0.2, 0.8]", "P(contains) in [0.3, 0.8]"))
    shutil.copy(DEFAULT_ONTOLOGY_PATH.with_name("home.cralc"), here / "home.cralc")
    ran = 0
    with running(Server(tmp_path / "data")) as server:
        write_camera_frame(here / "frame.png", server.data_dir / "templates")
        shutil.copy(next((server.data_dir / "templates" / "Chair").iterdir()),
                    here / "Chair-1.png")
        environment = (f'B={server.url}; A="Authorization: Bearer {server.token}"; '
                       "J='Content-Type: application/json'; ")
        for command, response in examples():
            if "…" in command or "-sN" in command:  # a placeholder; an endless stream
                continue
            ran += 1
            status, body = shown(response)
            with_status = command.replace("curl -s", "curl -s -w '\\n%{http_code}'", 1)
            run = subprocess.run(["bash", "-c", environment + with_status], cwd=here,
                                 capture_output=True, text=True, timeout=60)
            answer, _, code = run.stdout.rpartition("\n")
            assert int(code) == status, (command, run.stdout)
            if isinstance(body, dict) and "error" in body:
                assert json.loads(answer)["error"] == body["error"], command
            elif isinstance(body, dict):
                assert set(json.loads(answer)) == set(body), command
    assert ran >= 25
