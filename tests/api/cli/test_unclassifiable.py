"""A person's own ontology, as issue 17 tried it: without roots of the default names it
passes `check` with a warning, and classify and label refuse it with the same words
(``ontology.require_classifiable``), exit status 1, nothing written; with its roots
declared, classify uses them with no option given."""

from __future__ import annotations

from pathlib import Path

import pytest

from api.cli import main
from credal.classify import classify
from credal.labels import region_labels
from ontology import parse

HOUSE = """concept Thing, Space, Fridge, Sink, Kitchen, Bathroom
role holds
P(Thing) in [0.2, 0.8]
P(Space) in [0.2, 0.8]
P(holds) in [0.2, 0.8]
Fridge sub Thing
P(Fridge | Thing) in [0.2, 0.8]
Sink sub Thing
P(Sink | Thing) in [0.2, 0.8]
Kitchen equiv Space and some holds.Fridge
Bathroom equiv Space and some holds.Sink and not some holds.Fridge
"""
ROOTS = "place root Space\nobject root Thing\n"
WHY = "places cannot be classified until a place root is declared"


@pytest.fixture
def house(tmp_path: Path) -> Path:
    path = tmp_path / "house.cralc"
    path.write_text(HOUSE)
    return path


def test_check_warns_and_classify_refuses(house: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(house)]) == 0
    checked = capsys.readouterr()
    assert "2 warnings" in checked.out and WHY in checked.err
    assert main(["classify", "--ontology", str(house), "--objects", "Fridge=1"]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("credalmap classify: ")
    assert WHY in captured.err and "add `place root C`" in captured.err
    assert "object root is declared" in captured.err


def test_label_refuses_before_reading_a_frame(house: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    from api.labeling.sample import write_sample_tour

    sample = write_sample_tour(tmp_path / "sample", seed=0)
    out = tmp_path / "out"
    assert main(["label", str(sample.folder), "--out", str(out), "--ontology",
                 str(house)]) == 1
    assert WHY in capsys.readouterr().err
    assert not out.exists()


def test_declared_roots_are_used_with_no_option(house: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    house.write_text(HOUSE + ROOTS)
    assert main(["classify", "--ontology", str(house), "--objects", "Fridge=1"]) == 0
    places = [line.split()[0] for line in capsys.readouterr().out.splitlines()[1:4]]
    assert places == ["Space", "Kitchen", "Bathroom"]
    ontology = parse(HOUSE + ROOTS, "<house>")
    assert list(region_labels(ontology)) == ["Kitchen", "Bathroom"]
    kitchen = classify(ontology, {"Fridge": 1}).intervals
    assert kitchen["Kitchen"][1] > kitchen["Bathroom"][1] and kitchen["Space"] == (1.0, 1.0)


def test_an_owl_file_outside_cralc_is_refused_with_the_way_in(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A Protégé-style file (a disjointness CRALC cannot say) is read strictly by
    classify, which names what it refused and then the lenient import that takes it."""
    from ontology import owl

    source = tmp_path / "house.ttl"
    header = "ontology <https://example.org/house#>\n"
    owl.write(parse(header + HOUSE + ROOTS, "<house>"), source)
    ns = "https://example.org/house#"
    with source.open("a", encoding="utf-8") as stream:
        stream.write(f"<{ns}Fridge> <http://www.w3.org/2002/07/owl#disjointWith> <{ns}Sink> .\n")
    assert main(["classify", "--ontology", str(source), "--objects", "Fridge=1"]) == 1
    err = capsys.readouterr().err
    assert f"{source}: not supported: disjoint classes" in err
    assert f"`credalmap convert {source} house.cralc` imports the ALC part" in err
    target = tmp_path / "house.cralc"
    assert main(["convert", str(source), str(target)]) == 0
    assert main(["classify", "--ontology", str(target), "--objects", "Fridge=1"]) == 0
