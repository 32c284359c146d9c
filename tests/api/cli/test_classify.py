"""`credalmap classify`: one JSON object with --json, a table otherwise, errors exit 1."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from api.cli import main
from api.cli.classify import ObjectsError, parse_counts
from credal.classify import classify
from ontology import default_ontology
from tests.support import ROOT
from tests.support.small_ontologies import LAMP

OFFICE = "Chair=3,Table=1,Monitor=1,Cabinet=1,Door=1"



def test_json_is_exactly_the_classification(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["classify", "--objects", OFFICE, "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    document = json.loads(captured.out)  # one object and nothing else
    expected = classify(
        default_ontology(), {"Chair": 3, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1}
    )
    assert document == expected.to_json()
    assert max(("Office", "Classroom", "Hallway"), key=lambda c: document[c]["upper"]) == (
        "Office"
    )


def test_table_shows_every_place_and_the_engine(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["classify", "--objects", " Door=2 , Sign=2,Extinguisher=1,Switchbox=1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["place", "lower", "upper"]
    assert [line.split()[0] for line in lines[1:6]] == [
        "Environment", "Room", "Office", "Classroom", "Hallway"
    ]
    hallway = lines[5].split()
    assert 0.7 < float(hallway[2]) <= 1
    assert lines[6].startswith("engine: l2u, converged after ")


def test_an_ontology_file_and_the_exact_engine(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "lamp.cralc"
    path.write_text(LAMP)
    assert main(["classify", "--ontology", str(path), "--objects", "Lamp=1",
                 "--engine", "exact", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["Bright"]["lower"] == pytest.approx(1 - (1 - 0.1 * 0.4 * 0.2) * 0.9)
    assert document["Bright"]["upper"] == pytest.approx(1 - (1 - 0.5 * 0.7 * 0.9) * 0.5)


@pytest.mark.parametrize(
    ("objects", "message"),
    [
        ("Chair=x", "item 1 ('Chair=x'): the count must be an integer >= 0"),
        ("Table=1,Chair=-1", "item 2 ('Chair=-1'): the count must be an integer >= 0"),
        ("", "--objects is empty"),
        ("Chair", "item 1 ('Chair'): expected LABEL=COUNT"),
        ("=2", "expected LABEL=COUNT"),
        ("Chair=1,Chair=2", "Chair is listed twice"),
        ("Chair=1,Sofa=2", "unknown object concept 'Sofa'; known labels: Board, Cabinet"),
    ],
)
def test_bad_objects_go_to_stderr_with_status_1(
    objects: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["classify", "--objects", objects, "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert message in captured.err
    assert "Traceback" not in captured.err


def test_missing_objects_and_unreadable_ontology_exit_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["classify"]) == 1
    assert "no objects given" in capsys.readouterr().err
    assert main(["classify", "--ontology", str(tmp_path / "none.cralc"),
                 "--objects", "Chair=1"]) == 1
    assert "none.cralc" in capsys.readouterr().err
    broken = tmp_path / "broken.cralc"
    broken.write_text(LAMP + "Bright equiv Bright and Lamp\n")
    assert main(["classify", "--ontology", str(broken), "--objects", "Lamp=1"]) == 1
    assert "broken.cralc" in capsys.readouterr().err


def test_parse_counts_accepts_zero_and_spaces() -> None:
    assert parse_counts("Chair = 0, Door=12") == {"Chair": 0, "Door": 12}
    with pytest.raises(ObjectsError):
        parse_counts("Chair=²")


@pytest.mark.slow
def test_a_separate_process_prints_only_json() -> None:
    completed = subprocess.run(
        [sys.executable, "-m", "api.cli", "classify", "--objects", "Door=1", "--json"],
        capture_output=True, text=True, check=False, cwd=ROOT,
    )
    assert completed.returncode == 0, completed.stderr
    assert set(json.loads(completed.stdout)) == {
        "Environment", "Room", "Office", "Classroom", "Hallway"
    }


def test_exact_names_the_engine_of_every_row(capsys: pytest.CaptureFixture[str]) -> None:
    objects = "Door=3,Sign=2,Extinguisher=1,Switchbox=1"
    assert main(["classify", "--objects", objects, "--engine", "exact"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["place", "lower", "upper", "engine"]
    hallway = lines[5].split()
    assert hallway[0] == "Hallway" and hallway[3] == "exact"
    assert float(hallway[2]) == pytest.approx(0.6628, abs=1e-4)  # l2u says 0.76
    assert lines[6] == "engine: exact"
    assert main(["classify", "--objects", objects, "--engine", "exact", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert {entry["engine"] for entry in document.values()} == {"exact"}


def test_exact_past_its_time_shows_a_bracket_beside_l2u(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from credal.classify import classifier

    classifier.cache_clear()  # nothing solved before: the time limit bites
    objects = "Chair=2,Table=1,Monitor=1,Cabinet=1,Door=1"
    assert main(["classify", "--objects", objects, "--engine", "exact",
                 "--time-limit", "1e-6", "--json"]) == 0
    office = json.loads(capsys.readouterr().out)["Office"]
    assert office["engine"] == "search"
    assert office["width"] == pytest.approx(office["upper"] - office["lower"])
    assert set(office["l2u"]) == {"lower", "upper"} and "ran out of time" in office["note"]
    classifier.cache_clear()
    assert main(["classify", "--objects", objects, "--engine", "exact",
                 "--time-limit", "1e-6"]) == 0
    text = capsys.readouterr().out
    assert "search (width " in text and "exact ran out of time" in text


def test_a_time_limit_must_be_positive(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["classify", "--objects", "Door=1", "--engine", "exact",
                 "--time-limit", "0"]) == 1
    assert "--time-limit must be a positive" in capsys.readouterr().err
