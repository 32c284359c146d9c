"""`credalmap check`: one line per valid file, every diagnostic of an invalid one, exit 0/1."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from api.cli import main
from ontology import DEFAULT_ONTOLOGY_PATH, default_ontology

# docs/design.md section 1: 3 primitives + 14 included + 6 defined concepts; 3 roles;
# 3 priors + 3 role assessments + 14 inclusions with 14 conditionals + 6 definitions.
DEFAULT_SUMMARY = "ok (23 concepts, 3 roles, 40 axioms)"

CYCLIC = (
    "concept Room, Office, Door\n"
    "role contains\n"
    "P(contains) in [0.2, 0.8]\n"
    "P(Door) in [0.2, 0.8]\n"
    "Office equiv Room and some contains.Door\n"
    "Room equiv Office\n"
)


def test_the_bundled_ontology_passes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(DEFAULT_ONTOLOGY_PATH)]) == 0
    captured = capsys.readouterr()
    assert captured.out == f"{DEFAULT_ONTOLOGY_PATH}: {DEFAULT_SUMMARY}\n"
    assert captured.err == ""


def test_a_cyclic_file_prints_the_cycle_and_fails(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "cyclic.cralc"
    path.write_text(CYCLIC)
    assert main(["check", str(path)]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (f"{path}:6:1: cycle: Room -> Office -> Room\n"
                            "check: 1 error, 0 warnings; 1 of 1 file invalid\n")


def test_every_file_is_reported_and_any_failure_fails(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.cralc"
    bad.write_text("concept A, B\nP(A) in [0.2, 1.2]\nB sub C\n")
    missing = tmp_path / "missing.cralc"
    assert main(["check", str(bad), str(missing), str(tmp_path), str(DEFAULT_ONTOLOGY_PATH)]) == 1
    captured = capsys.readouterr()
    assert captured.out == f"{DEFAULT_ONTOLOGY_PATH}: {DEFAULT_SUMMARY}\n"
    assert captured.err.splitlines() == [
        f"{bad}:2:9: interval [0.2, 1.2] is not a probability interval: "
        "need 0 <= lower <= upper <= 1",
        f"{bad}:3:7: unknown concept 'C'",
        f"{missing}: no such file",
        f"{tmp_path}: is a directory",
        "check: 4 errors, 0 warnings; 3 of 4 files invalid",
    ]


def test_every_syntax_error_is_a_diagnostic_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "broken.txt"
    path.write_text("concept A, B\nP(A) in [0.2 0.8]\nB sub A AND not A\nP(B | A) in [0.2, 0.8\n")
    assert main(["check", str(path)]) == 1
    assert capsys.readouterr().err.splitlines() == [
        f"{path}:2:14: unexpected `0.8`; expected `,`",
        f"{path}:3:9: `AND` is not a keyword: keywords are lowercase: write `and`",
        f"{path}:4:22: unexpected end of input; expected `]`",
        "check: 3 errors, 0 warnings; 1 of 1 file invalid",
    ]


def test_warnings_come_with_the_ok_line_and_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "house.cralc"
    path.write_text("concept Room, Bed\nrole contains\nP(contains) in [0.2, 0.8]\n"
                    "P(Bed) in [0.2, 0.8]\nRoom equiv some contains.Bed\n")
    assert main(["check", str(path)]) == 0
    captured = capsys.readouterr()
    assert captured.out == f"{path}: ok (2 concepts, 1 roles, 3 axioms, 2 warnings)\n"
    assert captured.err.splitlines() == [
        f"{path}: warning: places cannot be classified until a place root is declared: add "
        "`place root C` naming the concept every place is (there is no concept Environment "
        "to take by default)",
        f"{path}: warning: places cannot be classified until an object root is declared: add "
        "`object root C` naming the concept every detected object is (there is no concept "
        "Object to take by default)",
        "check: 0 errors, 2 warnings; 0 of 1 file invalid",
    ]


def test_owl_files_go_through_the_owl_reader(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    from ontology import owl

    path = tmp_path / "indoor.ttl"
    owl.write(default_ontology(), path)
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().out == f"{path}: {DEFAULT_SUMMARY}\n"


def test_the_installed_command(tmp_path: Path) -> None:
    command = Path(sys.executable).parent / "credalmap"
    cyclic = tmp_path / "cyclic.cralc"
    cyclic.write_text(CYCLIC)
    result = subprocess.run([str(command), "check", str(DEFAULT_ONTOLOGY_PATH), str(cyclic)],
                            capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 1
    assert result.stdout == f"{DEFAULT_ONTOLOGY_PATH}: {DEFAULT_SUMMARY}\n"
    assert result.stderr == (f"{cyclic}:6:1: cycle: Room -> Office -> Room\n"
                             "check: 1 error, 0 warnings; 1 of 2 files invalid\n")
