"""The second bundled ontology, home.cralc, end to end as the README runs it: `credalmap
classify` on it, a simulated tour of a home labelled offline with `credalmap label`, and
the service (a real server) put on it, fed that tour and queried. Expected intervals come
from calling the classifier in the test process; the tours' truth is the simulator's.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import ontology
from api.labeling.sample import write_sample_tour
from credal.classify import classify
from credal.labels import label_intervals
from mapping.simulation.ontology_furnishing import settings_of
from mapping.simulator import Tour
from tests.support import ROOT
from tests.support.api_server import Server, running

pytestmark = pytest.mark.slow

HOME_PATH = ontology.DEFAULT_ONTOLOGY_PATH.with_name("home.cralc")
HOME = ontology.parse(HOME_PATH.read_text(encoding="utf-8"), str(HOME_PATH))
LABELS = ("Kitchen", "Bathroom", "Bedroom", "LivingRoom", "Hallway")
KITCHEN = {"Fridge": 1, "Stove": 1, "Door": 1}


def credalmap(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "api.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def home_tour(folder: Path, seed: int) -> Tour:
    return write_sample_tour(folder, seed, settings_of(HOME, "Hallway", laps=1)).tour


def test_the_home_ontology_declares_its_own_roles() -> None:
    roles = HOME.grounding
    assert (roles.place_root, roles.object_root) == ("Space", "Thing")
    assert roles.region_labels == LABELS
    checked = credalmap("check", str(HOME_PATH))
    assert checked.returncode == 0
    assert checked.stdout.endswith(": ok (31 concepts, 2 roles, 56 axioms)\n")
    assert "warning" not in checked.stdout + checked.stderr


def test_classify_on_the_home_ontology() -> None:
    run = credalmap("classify", "--ontology", str(HOME_PATH), "--objects",
                    "Fridge=1,Stove=1,Door=1", "--json")
    assert run.returncode == 0, run.stderr
    answer = {c: (v["lower"], v["upper"]) for c, v in json.loads(run.stdout).items()}
    expected = classify(HOME, KITCHEN).intervals
    assert answer.keys() == expected.keys() and set(LABELS) < answer.keys()
    for concept, interval in expected.items():
        assert answer[concept] == pytest.approx(interval, abs=1e-12)
    assert max(LABELS, key=lambda label: answer[label][1]) == "Kitchen"


def test_labeling_a_simulated_home_tour(tmp_path: Path) -> None:
    tour = home_tour(tmp_path, seed=1)
    assert {p.label for p in tour.places} == set(LABELS)
    out = tmp_path / "out"
    run = credalmap("label", str(tmp_path / "tour"), "--out", str(out), "--ontology",
                    str(HOME_PATH))
    assert run.returncode == 0, run.stderr
    header = (out / "labels.csv").read_text().splitlines()[0].split(",")
    assert [f"{label}_mean" for label in LABELS] == [c for c in header if c.endswith("_mean")]
    report = json.loads((out / "accuracy.json").read_text())
    assert report["label_accuracy"] >= 0.8, report  # 0.97 measured; chance is 0.2


def test_the_service_on_the_home_ontology(tmp_path: Path) -> None:
    with running(Server(tmp_path / "data")) as server:
        put = server.client.put("/ontology", content=HOME_PATH.read_bytes(),
                                headers=server.auth())
        assert put.status_code == 200, put.text
        page = server.client.get("/").text
        assert 'value="P(Kitchen | region 0)"' in page
        assert 'placeholder="the kitchen is down the hall"' in page
        created = server.client.post("/maps", json={"id": "home"}, headers=server.auth())
        assert created.status_code == 201, created.text
        tour = home_tour(tmp_path, seed=0)
        for frame in tour.frames:
            body = {"odometry": list(frame.odometry), "objects": frame.objects,
                    "relative": [{"target": m.target, "pose": list(m.pose),
                                  "sigmas": dict(zip(["x", "y", "theta"], m.sigmas,
                                                     strict=True))}
                                 for m in frame.relative]}
            sent = server.client.post("/maps/home/observations", json=body,
                                      headers=server.auth())
            assert sent.status_code == 201, sent.text
        regions = server.client.get("/maps/home/regions").json()
        truth = {f.index: f.truth.label for f in tour.frames if f.truth is not None}
        right = sum(r["label"] == truth[pose] for r in regions for pose in r["poses"])
        assert right >= 0.7 * len(tour.frames), (right, len(tour.frames))
        query = server.client.get(
            "/query", params={"q": "P(Kitchen | objects Fridge=1,Stove=1,Door=1) map home"})
        assert query.status_code == 200, query.text
        expected = label_intervals(HOME, KITCHEN).intervals["Kitchen"]
        assert (query.json()["lower"], query.json()["upper"]) == pytest.approx(expected,
                                                                               abs=1e-12)
        refused = server.client.post("/maps/home/observations", headers=server.auth(),
                                     json={"odometry": [0, 0, 0], "objects": {"Office": 1}})
        assert refused.status_code == 400 and "Office" in refused.text
        # the map's words are the home's: a lounge is a LivingRoom, a lab is no place
        said = server.client.post("/maps/home/descriptions", headers=server.auth(),
                                  json={"text": "this is the lounge"})
        assert said.status_code == 201, said.text
        assert [g["label"] for g in said.json()["groundings"]] == ["LivingRoom"]
        lab = server.client.post("/maps/home/descriptions", headers=server.auth(),
                                 json={"text": "this is the lab"})
        assert lab.status_code == 400 and "'the kitchen', 'the bathroom'" in lab.text
