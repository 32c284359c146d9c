"""The README's examples stay true: its ontology example is a valid ontology, the
classification it shows is what the command prints, and its curl commands run against a
real server."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from ontology import default_ontology, parse
from tests.support import ROOT
from tests.support.api_server import Server

README = (ROOT / "README.md").read_text(encoding="utf-8")


def indented_block_after(marker: str) -> str:
    """The first indented (code) block after ``marker``."""
    rest = README[README.index(marker):]
    start = rest.index("\n    ") + 1
    lines = []
    for line in rest[start:].splitlines():
        if not line.startswith("    "):
            break
        lines.append(line[4:])
    return "\n".join(lines)


def test_the_ontology_example_is_valid() -> None:
    example = parse(indented_block_after("### Ontology files"), "README.md")
    assert "Desk" in example.definitions and example.prior("Environment") is not None


def test_the_classify_example_matches_the_classifier() -> None:
    from credal.classify import classify

    shown = indented_block_after("### Classifying a place").splitlines()
    assert shown[0].startswith("$ credalmap classify --objects ")
    counts = dict(item.split("=") for item in shown[0].split("--objects ")[1].split(","))
    result = classify(default_ontology(), {k: int(v) for k, v in counts.items()})
    for line in shown[2:]:
        concept, lower, upper = line.split()
        bounds = pytest.approx((float(lower), float(upper)), abs=5e-5)
        assert result.intervals[concept] == bounds, concept


def write_camera_frame(frame: Path, library: Path) -> None:
    """A synthetic camera frame with chairs and monitors, and their template library."""
    import cv2

    from perception.synthetic.scenes import make_scene, make_template_set
    from tests.api.web.test_images import EASY

    templates = make_template_set(["Chair", "Monitor"], seed=4)
    templates.write(library)
    ok, encoded = cv2.imencode(".png", make_scene(templates, seed=15, params=EASY).image)
    assert ok
    frame.write_bytes(encoded.tobytes())


@pytest.mark.skipif(shutil.which("curl") is None, reason="the examples use curl")
@pytest.mark.slow
def test_the_service_examples_run(tmp_path: Path) -> None:
    """The Quick start query and every write example, in order, as a shell runs them,
    against ``credalmap serve`` with the sample tour; curl fails on any 4xx or 5xx. The
    shell runs where the README's files are: the ontology, a camera frame."""
    quick_start = indented_block_after("Then, with the service running:")
    writes = indented_block_after("## The service")
    server = Server(tmp_path / "data", sample=True).start()
    here = tmp_path / "here"
    (here / "ontology" / "data").mkdir(parents=True)
    shutil.copy(ROOT / "ontology" / "data" / "indoor.cralc", here / "ontology" / "data")
    write_camera_frame(here / "frame.png", server.data_dir / "templates")
    try:
        script = "\n".join(["set -euo pipefail", quick_start, writes])
        script = (script.replace("http://127.0.0.1:8000", server.url)
                  .replace("var/credalmap", str(server.data_dir))
                  .replace("curl ", "curl --fail-with-body "))
        run = subprocess.run(["bash", "-c", script], cwd=here, capture_output=True,
                             text=True, timeout=120)
        assert run.returncode == 0, run.stdout + run.stderr
        for shown in ('"map":"sample"', '"id":"lab"', '"pose":2', '"pose":3', '"pose":4',
                      '"asked":true', '"groundings"', '"current":true',
                      '"concept":"Office"', '"id":"scratch"'):
            assert shown in run.stdout, (shown, run.stdout)
        server.assert_no_server_errors()
    finally:
        server.close()
