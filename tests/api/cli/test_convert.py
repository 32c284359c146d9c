"""`credalmap convert IN OUT`: every format pair, and failures that leave OUT untouched."""

from __future__ import annotations

from pathlib import Path

import pytest

from api.cli import main
from ontology import DEFAULT_ONTOLOGY_PATH, default_ontology, owl, text

BROKEN_TEXT = "concept A\nP(A) in [0.2, 0.8\n"


@pytest.mark.parametrize("middle", ["indoor.owl", "indoor.rdf", "indoor.ttl", "indoor.nt"])
def test_text_to_owl_and_back(middle: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    owl_path, back = tmp_path / middle, tmp_path / "back.cralc"
    assert main(["convert", str(DEFAULT_ONTOLOGY_PATH), str(owl_path)]) == 0
    assert main(["convert", str(owl_path), str(back)]) == 0
    assert owl.read(owl_path) == default_ontology()
    assert text.read(back) == default_ontology()
    out = capsys.readouterr().out
    assert f"wrote {back}: 23 concepts, 3 roles" in out


def test_owl_to_owl(tmp_path: Path) -> None:
    turtle, xml = tmp_path / "indoor.ttl", tmp_path / "indoor.owl"
    owl.write(default_ontology(), turtle)
    assert main(["convert", str(turtle), str(xml)]) == 0
    assert owl.read(xml) == default_ontology()


def test_txt_is_the_text_format(tmp_path: Path) -> None:
    plain = tmp_path / "indoor.txt"
    assert main(["convert", str(DEFAULT_ONTOLOGY_PATH), str(plain)]) == 0
    assert text.parse(plain.read_text(encoding="utf-8")) == default_ontology()


@pytest.mark.parametrize("existing", [True, False])
def test_bad_text_input_prints_diagnostics_and_leaves_out_alone(
    existing: bool, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    source, target = tmp_path / "broken.cralc", tmp_path / "out.owl"
    source.write_text(BROKEN_TEXT, encoding="utf-8")
    if existing:
        target.write_bytes(b"previous content")
    assert main(["convert", str(source), str(target)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{source}:2:")
    assert "Traceback" not in err
    if existing:
        assert target.read_bytes() == b"previous content"
    else:
        assert not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["broken.cralc", *(["out.owl"] if existing else [])]
    )


def _with_disjointness(tmp_path: Path) -> Path:
    source = tmp_path / "in.ttl"
    owl.write(default_ontology(), source)
    ns = default_ontology().iri.removesuffix("#") + "#"
    with source.open("a", encoding="utf-8") as stream:
        stream.write(f"<{ns}Office> <http://www.w3.org/2002/07/owl#disjointWith> <{ns}Hallway> .\n")
    return source


def test_strict_refuses_an_owl_input_outside_cralc_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    source, target = _with_disjointness(tmp_path), tmp_path / "out.cralc"
    assert main(["convert", "--strict", str(source), str(target)]) == 1
    err = capsys.readouterr().err
    assert err == f"{source}: not supported: disjoint classes (owl:disjointWith): 1, e.g. " \
                  "Office / Hallway\n"
    assert not target.exists()


def test_without_strict_the_alc_part_is_imported_and_what_changed_reported(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    source, target = _with_disjointness(tmp_path), tmp_path / "out.cralc"
    assert main(["convert", str(source), str(target)]) == 0
    err = capsys.readouterr().err.splitlines()
    # Office and Hallway are defined: there is no inclusion to fold the disjointness into.
    assert err == [
        f"{source}: left out: disjoint classes, neither with an inclusion to fold it into: 1, "
        "e.g. Hallway / Office",
        f"{source}: imported the ALC part: 23 concepts, 3 roles, 45 axioms; 1 construct left "
        "out and 0 changed, of 1 kind",
    ]
    assert text.read(target) == default_ontology()


def test_missing_input(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["convert", str(tmp_path / "absent.ttl"), str(tmp_path / "out.cralc")]) == 1
    assert "cannot read" in capsys.readouterr().err
    assert not (tmp_path / "out.cralc").exists()


@pytest.mark.parametrize(("source", "target"), [("in.json", "out.owl"), ("in.cralc", "out")])
def test_unknown_extension_lists_the_known_ones(
    source: str, target: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    (tmp_path / source).write_text(DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8"))
    assert main(["convert", str(tmp_path / source), str(tmp_path / target)]) == 2
    err = capsys.readouterr().err
    assert "unknown ontology file extension" in err
    assert ".cralc, .txt, .owl, .rdf, .ttl, .nt" in err
    assert not (tmp_path / target).exists()


def test_unwritable_output_is_an_error_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    target = tmp_path / "no" / "such" / "dir" / "out.ttl"
    assert main(["convert", str(DEFAULT_ONTOLOGY_PATH), str(target)]) == 1
    assert f"cannot write {target}" in capsys.readouterr().err


@pytest.mark.parametrize("how", ["same path", "another spelling", "symbolic link", "hard link"])
def test_converting_a_file_onto_itself_is_refused_and_writes_nothing(
    how: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    source = tmp_path / "house.cralc"
    original = "# my comments\n" + DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8")
    source.write_text(original, encoding="utf-8")
    target = {
        "same path": source,
        "another spelling": tmp_path / "." / "sub" / ".." / "house.cralc",
        "symbolic link": tmp_path / "link.cralc",
        "hard link": tmp_path / "hard.cralc",
    }[how]
    (tmp_path / "sub").mkdir()
    if how == "symbolic link":
        target.symlink_to(source)
    elif how == "hard link":
        target.hardlink_to(source)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["convert", str(source), str(target)]) == 2
    err = capsys.readouterr().err
    assert "is the input file" in err and "would overwrite it" in err
    assert source.read_text(encoding="utf-8") == original
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_converted_file_gets_the_umask_mode(tmp_path: Path) -> None:
    import os

    target = tmp_path / "indoor.ttl"
    previous = os.umask(0o027)
    try:
        assert main(["convert", str(DEFAULT_ONTOLOGY_PATH), str(target)]) == 0
    finally:
        os.umask(previous)
    assert target.stat().st_mode & 0o777 == 0o640


def test_replacing_a_file_keeps_its_mode(tmp_path: Path) -> None:
    target = tmp_path / "indoor.cralc"
    target.write_text("old\n", encoding="utf-8")
    target.chmod(0o604)
    assert main(["convert", str(DEFAULT_ONTOLOGY_PATH), str(target)]) == 0
    assert target.stat().st_mode & 0o777 == 0o604
    assert text.read(target) == default_ontology()
