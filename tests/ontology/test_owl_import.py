"""Importing the ALC part of OWL files written elsewhere (tests/ontology/data/owl/): what is
kept, what is weakened, what is left out, how it is reported, and what --strict refuses.

owlready2 reads the RDF/XML fixture independently: its classes, told superclasses and
disjoint pairs are the oracle for what the import must keep or report.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

import owlready2
import pytest

from api.cli import main
from ontology import owl, parse, read
from ontology.errors import OntologyError, OntologyFormatError
from ontology.syntax import And, ConceptName, Definition, Inclusion, Not
from tests.ontology.data.owl import generate

FIXTURES = Path(__file__).parent / "data" / "owl"
PIZZERIA = FIXTURES / "pizzeria.owl"
ROBOTS = FIXTURES / "robots" / "robot-core.ttl"
CONSTRUCTS = FIXTURES / "constructs.ttl"
ROOT = Path(__file__).parents[2]


def conjuncts(concept) -> list:
    return list(concept.operands) if isinstance(concept, And) else [concept]


def text_of(ontology, name: str) -> str:
    """The statements about ``name`` in the canonical text, one per line."""
    from ontology import dumps

    lines = dumps(ontology).split("\n")
    return "\n".join(line for line in lines if line.startswith((f"{name} sub", f"{name} equiv")))


def test_the_fixtures_are_what_their_generator_writes() -> None:
    for path, text in generate.files().items():
        assert path.read_text(encoding="utf-8") == text, path


# ---------------------------------------------------------------------------
# `credalmap convert X.owl X.cralc`: the ALC part, a short report, a valid result
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("source", [PIZZERIA, ROBOTS, CONSTRUCTS],
                         ids=["pizzeria", "robots", "constructs"])
def test_convert_imports_the_alc_part_with_a_short_report_and_the_result_checks(
    source: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    target = tmp_path / "imported.cralc"
    assert main(["convert", str(source), str(target)]) == 0
    report = capsys.readouterr().err.splitlines()
    assert 3 <= len(report) < 40
    assert all(line.startswith(f"{source}: ") for line in report)
    assert report[-1].startswith(f"{source}: imported the ALC part: ")
    kinds = [line.split(": ")[2] for line in report[:-1]]
    assert len(kinds) == len(set(kinds))  # one line per kind
    assert main(["check", str(target)]) == 0
    assert read(target) == owl.import_file(source).ontology


def test_check_reads_an_owl_file_leniently_and_says_what_it_left_out(
    capsys: pytest.CaptureFixture
) -> None:
    assert main(["check", str(PIZZERIA)]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith(f"{PIZZERIA}: ok (116 concepts, 8 roles, ")
    warnings = captured.err.splitlines()
    assert len(warnings) < 40
    assert f"{PIZZERIA}: warning: left out: owl:hasValue restriction (individuals): 8, " \
           "e.g. the superclass of Amatriciana; the superclass of Capricciosa; the " \
           "superclass of Margherita" in warnings


@pytest.mark.parametrize("source", [PIZZERIA, ROBOTS, CONSTRUCTS],
                         ids=["pizzeria", "robots", "constructs"])
def test_strict_refuses_with_one_line_per_kind(source: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture) -> None:
    target = tmp_path / "out.cralc"
    assert main(["convert", "--strict", str(source), str(target)]) == 1
    errors = capsys.readouterr().err.splitlines()
    assert 1 <= len(errors) < 40
    assert all(line.startswith(f"{source}: not supported: ") for line in errors)
    assert not target.exists()
    assert main(["check", "--strict", str(source)]) == 1


# ---------------------------------------------------------------------------
# The pizzeria against owlready2
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pizzeria():
    return owl.import_file(PIZZERIA)


@pytest.fixture(scope="module")
def oracle():
    world = owlready2.World()
    onto = world.get_ontology(PIZZERIA.as_uri()).load()
    yield world, onto
    world.close()


def test_every_class_is_imported(pizzeria, oracle) -> None:
    _, onto = oracle
    assert set(pizzeria.ontology.concepts) == {c.name for c in onto.classes()}
    assert set(pizzeria.ontology.roles) == {p.name for p in onto.object_properties()}


def test_every_told_named_superclass_is_kept_or_reported(pizzeria, oracle) -> None:
    _, onto = oracle
    ontology = pizzeria.ontology
    lines = pizzeria.report.lines()
    for cls in onto.classes():
        told = {s.name for s in cls.is_a if isinstance(s, owlready2.ThingClass)} - {"Thing"}
        if not told:
            continue
        if cls.name in ontology.definitions:
            # a defined class keeps its definition; its superclasses are reported
            assert any(f"{cls.name} sub " in line for line in lines) or cls.name == "Heat"
            continue
        inclusion = ontology.inclusions.get(cls.name)
        kept = {c.name for c in conjuncts(inclusion.superconcept)
                if isinstance(c, ConceptName)} if inclusion else set()
        for name in told - kept:
            assert any(f"{cls.name} sub {name} (" in line for line in lines), (cls.name, name)


def test_every_disjoint_pair_is_folded_or_reported(pizzeria, oracle) -> None:
    world, onto = oracle
    pairs = {frozenset((a.name, b.name)) for d in world.disjoint_classes()
             for a, b in itertools.combinations(d.entities, 2)}
    assert len(pairs) == 640
    ontology = pizzeria.ontology
    folded = {
        frozenset((name, c.operand.name))
        for name, inclusion in ontology.inclusions.items()
        for c in conjuncts(inclusion.superconcept)
        if isinstance(c, Not) and isinstance(c.operand, ConceptName)
    }
    left_out = {frozenset(("Hot", "Medium")), frozenset(("Hot", "Mild")),
                frozenset(("Medium", "Mild"))}
    assert folded | left_out == pairs and not folded & left_out
    lines = pizzeria.report.lines()
    assert "changed: disjoint classes, folded into an inclusion (A sub ... and not B): 637, " \
           "e.g. Amatriciana / Bianca; Amatriciana / Boscaiola; Amatriciana / Bufalina" in lines
    assert "left out: disjoint classes, neither with an inclusion to fold it into: 3, e.g. " \
           "Hot / Medium; Hot / Mild; Medium / Mild" in lines


def test_definitions_are_exact_or_weakened_to_inclusions(pizzeria) -> None:
    ontology = pizzeria.ontology
    assert text_of(ontology, "VegetarianPizza") == (
        "VegetarianPizza equiv Pizza and not some hasTopping.(MeatTopping or FishTopping)")
    assert text_of(ontology, "SpicyPizza") == (
        "SpicyPizza equiv Pizza and some hasTopping.(Topping and some hasHeat.Hot)")
    assert text_of(ontology, "ClassicMargherita") == "ClassicMargherita equiv Margherita"
    # min 5 hasTopping: a GenerousPizza has at least one topping
    assert text_of(ontology, "GenerousPizza") == "GenerousPizza sub Pizza and some hasTopping.top"
    assert text_of(ontology, "LightPizza") == "LightPizza sub Pizza"  # a data restriction
    assert "Country" not in ontology.definitions and "Country" not in ontology.inclusions
    assert ontology.prior("Country") is not None  # an enumeration: a primitive now
    assert "Heat" in ontology.definitions


def test_a_named_pizza_keeps_its_toppings_closure_and_disjointness(pizzeria) -> None:
    inclusion = pizzeria.ontology.inclusions["Margherita"]
    parts = {str(c) for c in conjuncts(inclusion.superconcept)}
    from ontology.printer import format_concept

    texts = {format_concept(c) for c in conjuncts(inclusion.superconcept)}
    assert {"NamedPizza", "some hasTopping.MozzarellaTopping", "some hasTopping.TomatoTopping",
            "some hasTopping.BasilTopping", "some hasBase.ThinBase",
            "only hasTopping.(MozzarellaTopping or TomatoTopping or BasilTopping)"} <= texts
    assert len(parts) == len(texts)
    assert isinstance(inclusion, Inclusion)


def test_no_definition_is_circular_and_classes_without_intervals_get_the_default(
    pizzeria
) -> None:
    ontology = pizzeria.ontology
    for name in ("Food", "ValuePartition", "Hot", "Country"):
        assert ontology.prior(name) == owl.DEFAULT_INTERVAL
    assert all(ontology.role_intervals[r] == owl.DEFAULT_INTERVAL for r in ontology.roles)


@pytest.mark.slow
def test_the_import_is_the_same_whatever_the_hash_seed(tmp_path: Path) -> None:
    script = ("import sys; from ontology import dumps, owl\n"
              "sys.stdout.write(dumps(owl.import_file(sys.argv[1]).ontology))\n"
              "sys.stdout.write('\\n'.join(owl.import_file(sys.argv[1]).report.lines()))\n")
    outputs = []
    for seed in ("1", "2"):
        environment = {**os.environ, "PYTHONHASHSEED": seed}
        outputs.append(subprocess.run(
            [sys.executable, "-c", script, str(PIZZERIA)], check=True, env=environment,
            cwd=ROOT, capture_output=True, text=True, timeout=120).stdout)
    assert outputs[0] == outputs[1]


# ---------------------------------------------------------------------------
# Imports and names
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def robots():
    return owl.import_file(ROBOTS)


def test_imports_are_found_by_file_name_catalog_and_ontology_iri(robots) -> None:
    lines = robots.report.lines()
    assert ("changed: owl:imports, read from the file beside it: 3, e.g. "
            "<http://example.org/robots/positions/1.0> from positions.ttl; "
            "<http://example.org/robots/robot-parts> from robot-parts.owl; "
            "<http://example.org/robots/tasks> from task-vocabulary.ttl") in lines
    assert ("left out: owl:imports that no file beside it provides: 1, e.g. "
            "<http://example.org/upper/essentials>") in lines
    ontology = robots.ontology
    assert {"Pose", "Position", "Camera", "Wheel", "Navigation", "Inspection"} <= set(
        ontology.concepts)


def test_foreign_classes_are_named_by_their_local_names_and_clashes_renamed(robots) -> None:
    ontology = robots.ontology
    assert "Device" in ontology.concepts and "parts_Device" in ontology.concepts
    assert text_of(ontology, "Processor") == "Processor sub Part and parts_Device"
    assert text_of(ontology, "Device") == "Device sub Artifact"  # upper:Artifact, not there
    lines = robots.report.lines()
    assert ("changed: local names that clash, renamed with its namespace's prefix: 1, e.g. "
            "<http://example.org/robots/parts#Device> as parts_Device") in lines


def test_cardinalities_become_some_where_that_is_implied(robots) -> None:
    ontology = robots.ontology
    robot = {c for c in conjuncts(ontology.inclusions["Robot"].superconcept)}
    from ontology.printer import format_concept

    assert {format_concept(c) for c in robot} == {
        "Agent", "Device", "some hasPart.Processor", "some hasPart.Actuator",
        "some hasPose.Pose"}  # min 1 Actuator is exactly some; the data cardinality left out
    assert text_of(ontology, "LeggedRobot") == "LeggedRobot sub Robot and some hasPart.Leg"
    assert text_of(ontology, "Warehouse") == (
        "Warehouse equiv Room and some contains.MobileRobot and only contains.not LeggedRobot")


def test_an_import_that_fails_to_parse_is_an_error_naming_its_file(tmp_path: Path) -> None:
    (tmp_path / "main.ttl").write_text(
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "<http://x.org/main> a owl:Ontology ; owl:imports <http://x.org/broken> .\n",
        encoding="utf-8")
    (tmp_path / "broken.ttl").write_text("this is not turtle\n", encoding="utf-8")
    with pytest.raises(OntologyFormatError) as caught:
        owl.import_file(tmp_path / "main.ttl")
    assert str(tmp_path / "broken.ttl") in str(caught.value)


def test_imports_that_import_each_other_are_read_once(tmp_path: Path) -> None:
    head = "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n@prefix : <http://x.org/{0}#> .\n"
    for name, other in (("a", "b"), ("b", "a")):
        (tmp_path / f"{name}.ttl").write_text(
            head.format(name) + f"<http://x.org/{name}> a owl:Ontology ; "
            f"owl:imports <http://x.org/{other}> .\n:{name.upper()} a owl:Class .\n",
            encoding="utf-8")
    imported = owl.import_file(tmp_path / "a.ttl")
    assert set(imported.ontology.concepts) == {"A", "B"}
    assert [line for line in imported.report.lines() if "owl:imports" in line] == [
        "changed: owl:imports, read from the file beside it: 1, e.g. <http://x.org/b> from b.ttl"
    ]


# ---------------------------------------------------------------------------
# The rarer constructs
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def constructs():
    return owl.import_file(CONSTRUCTS)


def test_exact_translations_of_cardinalities(constructs) -> None:
    ontology = constructs.ontology
    assert text_of(ontology, "Childless") == "Childless equiv Person and only parentOf.bottom"
    assert text_of(ontology, "Parent") == "Parent equiv Person and some parentOf.Person"


def test_what_has_no_alc_reading_is_weakened_soundly(constructs) -> None:
    ontology = constructs.ontology
    assert text_of(ontology, "Narcissist") == "Narcissist sub Person"  # hasSelf
    assert text_of(ontology, "Child") == "Child sub Person"  # an inverse property
    assert text_of(ontology, "OnlyChild") == "OnlyChild sub Child"
    assert text_of(ontology, "Companion") == "Companion equiv Pet"
    assert {text_of(ontology, "Cat"), text_of(ontology, "Dog")} & {
        "Cat sub Animal and not Dog", "Dog sub Animal and not Cat"}
    assert ("Loop" in ontology.inclusions) != ("Cycle" in ontology.inclusions)  # one is left out
    assert "Weekday" not in ontology.concepts  # a datatype, not a class


def test_polarity_decides_what_a_construct_becomes(tmp_path: Path) -> None:
    cases = {
        # positive: replaced by what it implies
        "[ a owl:Restriction ; owl:onProperty :r ; owl:minCardinality 3 ]": "A sub some r.top",
        # under a complement: what implies it, here nothing but bottom, so the negation
        # says nothing and the whole superclass is dropped
        "[ owl:complementOf [ a owl:Restriction ; owl:onProperty :r ; "
        "owl:minCardinality 3 ] ]": "",
        "[ owl:complementOf [ owl:unionOf ( :B [ a owl:Restriction ; owl:onProperty :r ; "
        "owl:hasValue :x ] ) ] ]": "A sub not B",
        "[ owl:unionOf ( :B [ a owl:Restriction ; owl:onProperty :r ; "
        "owl:hasValue :x ] ) ]": "",
        "[ a owl:Restriction ; owl:onProperty :r ; owl:someValuesFrom "
        "[ a owl:Restriction ; owl:onProperty :r ; owl:hasValue :x ] ]": "A sub some r.top",
        "[ a owl:Restriction ; owl:onProperty :r ; owl:allValuesFrom "
        "[ a owl:Restriction ; owl:onProperty :r ; owl:hasValue :x ] ]": "",
        "[ owl:complementOf [ a owl:Restriction ; owl:onProperty :r ; owl:allValuesFrom "
        "[ a owl:Restriction ; owl:onProperty :r ; owl:hasValue :x ] ] ]":
            "A sub not only r.bottom",
        "[ a owl:Restriction ; owl:onProperty :r ; owl:maxQualifiedCardinality 0 ; "
        "owl:onClass :B ]": "A sub only r.not B",
    }
    for index, (superclass, expected) in enumerate(cases.items()):
        path = tmp_path / f"case{index}.ttl"
        path.write_text(
            "@prefix : <http://x.org/t#> .\n@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
            "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"
            "<http://x.org/t> a owl:Ontology .\n:r a owl:ObjectProperty .\n"
            f":A a owl:Class ; rdfs:subClassOf {superclass} .\n:B a owl:Class .\n",
            encoding="utf-8")
        assert text_of(owl.import_file(path).ontology, "A") == expected, superclass


def test_a_definition_that_reads_exactly_is_never_weakened(tmp_path: Path) -> None:
    path = tmp_path / "exact.ttl"
    path.write_text(
        "@prefix : <http://x.org/t#> .\n@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "<http://x.org/t> a owl:Ontology .\n:r a owl:ObjectProperty .\n:B a owl:Class .\n"
        ":A a owl:Class ; owl:equivalentClass [ a owl:Restriction ; owl:onProperty :r ; "
        "owl:minQualifiedCardinality 1 ; owl:onClass :B ] .\n", encoding="utf-8")
    imported = owl.import_file(path)
    assert imported.ontology.definitions["A"] == Definition("A", parse(
        "concept B\nrole r\nP(r) in [0, 1]\nP(B) in [0, 1]\nA2 equiv some r.B\n"
        "concept A2").definitions["A2"].body)
    assert not any("weakened" in line for line in imported.report.lines())


def test_our_own_files_import_leniently_as_they_do_strictly(tmp_path: Path) -> None:
    from ontology import default_ontology

    for suffix in (".owl", ".ttl", ".nt"):
        path = tmp_path / f"indoor{suffix}"
        owl.write(default_ontology(), path)
        imported = owl.import_file(path)
        assert imported.ontology == default_ontology()
        assert not imported.report  # nothing to say


def test_a_malformed_owl_file_changes_nothing(tmp_path: Path,
                                              capsys: pytest.CaptureFixture) -> None:
    source, target = tmp_path / "bad.owl", tmp_path / "out.cralc"
    source.write_text("<rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-syntax-ns#'>",
                      encoding="utf-8")
    target.write_text("previous\n", encoding="utf-8")
    assert main(["convert", str(source), str(target)]) == 1
    assert f"{source}:" in capsys.readouterr().err
    assert target.read_text(encoding="utf-8") == "previous\n"
    with pytest.raises(OntologyError):
        owl.import_file(source)


def _ttl(tmp_path: Path, body: str, name: str = "t.ttl") -> Path:
    path = tmp_path / name
    path.write_text(
        "@prefix : <http://x.org/t#> .\n@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n" + body, encoding="utf-8")
    return path


def test_a_file_without_an_ontology_header_is_named_by_its_classes(tmp_path: Path) -> None:
    path = _ttl(tmp_path, ":A a owl:Class .\n:B a owl:Class ; rdfs:subClassOf :A .\n"
                          "<http://y.org/other#C> a owl:Class .\n")
    imported = owl.import_file(path)
    assert imported.ontology.iri == "http://x.org/t#"
    assert text_of(imported.ontology, "B") == "B sub A"
    assert "changed: no owl:Ontology header, named by the namespace of most of its " \
           "classes: 1, e.g. <http://x.org/t#>" in imported.report.lines()
    with pytest.raises(OntologyFormatError, match="expected one owl:Ontology"):
        owl.read(path)


def test_of_several_headers_the_one_nobody_imports_is_the_file_s(tmp_path: Path) -> None:
    path = _ttl(tmp_path, "<http://x.org/t> a owl:Ontology ; owl:imports <http://x.org/u> .\n"
                          "<http://x.org/u> a owl:Ontology .\n:A a owl:Class .\n")
    imported = owl.import_file(path)
    assert imported.ontology.iri == "http://x.org/t"
    assert imported.ontology.concepts == ("A",)


@pytest.mark.parametrize(("text", "syntax"), [
    ("Prefix: : <http://x.org/t#>\nOntology: <http://x.org/t>\nClass: A\n", "Manchester"),
    ("# a comment\nPrefix(:=<http://x.org/t#>)\nOntology(<http://x.org/t>)\n", "functional"),
])
def test_other_owl_syntaxes_are_named_with_a_hint(text: str, syntax: str,
                                                  tmp_path: Path) -> None:
    path = tmp_path / "t.owl"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(OntologyFormatError,
                       match=f"this is OWL {syntax} syntax, which is not supported: save it as"):
        owl.import_file(path)


def test_owl_thing_as_the_only_superclass_makes_a_primitive(tmp_path: Path) -> None:
    path = _ttl(tmp_path, "<http://x.org/t> a owl:Ontology .\n"
                          ":A a owl:Class ; rdfs:subClassOf owl:Thing .\n")
    imported = owl.import_file(path)
    assert imported.ontology.prior("A") == owl.DEFAULT_INTERVAL
    assert "A" not in imported.ontology.inclusions
    # our own `A sub top` with P(A | top) comes back as it was
    ours = parse("concept A\nA sub top\nP(A | top) in [0.2, 0.4]\n")
    written = tmp_path / "ours.ttl"
    owl.write(ours, written)
    assert owl.import_file(written).ontology == ours


def test_names_that_are_not_cralc_names_are_made_into_ones(tmp_path: Path) -> None:
    path = _ttl(tmp_path, "<http://x.org/t> a owl:Ontology .\n"
                          ":has-part a owl:ObjectProperty .\n:3DPrinter a owl:Class .\n"
                          ":and a owl:Class .\n:Café a owl:Class .\n"
                          ":Shop a owl:Class ; rdfs:subClassOf [ a owl:Restriction ; "
                          "owl:onProperty :has-part ; owl:someValuesFrom :3DPrinter ] .\n")
    imported = owl.import_file(path)
    assert set(imported.ontology.concepts) == {"_3DPrinter", "and_", "Caf_", "Shop"}
    assert text_of(imported.ontology, "Shop") == "Shop sub some has_part._3DPrinter"
    assert any(line.startswith("changed: name that is not a CRALC name, renamed: 4, e.g. ")
               for line in imported.report.lines())
    assert main(["check", str(path)]) == 0
