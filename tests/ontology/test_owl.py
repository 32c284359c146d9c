"""OWL 2 import/export: lossless round trips, what other OWL tools see, and clear errors."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import owlready2
import pytest
from hypothesis import HealthCheck, given, settings
from rdflib import Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from ontology import DEFAULT_ONTOLOGY_PATH, Ontology, default_ontology, dumps, owl, parse
from ontology.errors import OntologyError, OntologyFormatError
from ontology.owl_vocabulary import CONDITIONED_ON, LOWER, UPPER
from ontology.syntax import ConceptName, Interval, Not, ProbabilisticInclusion
from tests.support import ROOT
from tests.support.ontology_strategies import ontologies

FORMATS = (".owl", ".ttl", ".nt")
XSD_DECIMAL = URIRef("http://www.w3.org/2001/XMLSchema#decimal")


def _round_trip(ontology: Ontology, suffix: str, directory: Path) -> Ontology:
    path = directory / f"onto{suffix}"
    owl.write(ontology, path)
    return owl.read(path)


def _conditionals(ontology: Ontology) -> list[ProbabilisticInclusion]:
    return [a for a in ontology.axioms if isinstance(a, ProbabilisticInclusion) and not a.is_prior]


# ---------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", FORMATS)
def test_default_ontology_round_trips_in_every_format(suffix: str, tmp_path: Path) -> None:
    original = default_ontology()
    back = _round_trip(original, suffix, tmp_path)
    assert back == original
    assert back.iri == original.iri.removesuffix("#")


@pytest.mark.slow
def test_graph_round_trip_of_random_ontologies() -> None:
    @settings(max_examples=100, deadline=None)
    @given(ontologies())
    def check(ontology: Ontology) -> None:
        assert owl.from_graph(owl.to_graph(ontology), "<graph>") == ontology

    check()


@pytest.mark.parametrize(("suffix", "examples"), [(".ttl", 50), (".nt", 50), (".owl", 40)])
@pytest.mark.slow
def test_file_round_trip_of_random_ontologies(suffix: str, examples: int) -> None:
    # owlready2 rewrites the .owl file from its own quadstore: fewer, slower examples.
    @settings(max_examples=examples, deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(ontologies(max_concepts=6))
    def check(ontology: Ontology) -> None:
        with tempfile.TemporaryDirectory() as directory:
            back = _round_trip(ontology, suffix, Path(directory))
        assert back == ontology
        assert parse(dumps(back)) == ontology  # and on to the text format

    check()


AWKWARD = parse("""
concept A, B
P(A) in [0.30000000000000004, 0.9999999999999999]
P(B | A) in [5e-324, 1e-05]
P(B | not A) in [0.0, 0.3333333333333333]
""")


@pytest.mark.parametrize("suffix", FORMATS)
def test_awkward_floats_come_back_bit_for_bit(suffix: str, tmp_path: Path) -> None:
    back = _round_trip(AWKWARD, suffix, tmp_path)
    assert (back.prior("A").lower, back.prior("A").upper) == (0.1 + 0.2, 1 - 2**-53)
    by_condition = {a.given: a.interval for a in _conditionals(back)}
    given_a, given_not_a = by_condition[ConceptName("A")], by_condition[Not(ConceptName("A"))]
    assert (given_a.lower, given_a.upper) == (5e-324, 1e-05)
    assert (given_not_a.lower, given_not_a.upper) == (0.0, 1 / 3)


EDGE_CASES = {
    "subclass of owl:Thing": "concept A\nA sub top\nP(A | top) in [0.2, 0.8]\n",
    "equivalent to owl:Thing": "concept A\nA equiv top\n",
    "equivalent to owl:Nothing": "concept A\nA equiv bottom\n",
    "named equivalence keeps its direction": "concept A, B\nP(A) in [0.1, 0.2]\nB equiv A\n",
    "nested and repeated operands": (
        "concept A, B, D\nP(A) in [0.1, 0.2]\nP(B) in [0.1, 0.2]\nD equiv A and (A and B)\n"
    ),
    "conditioned on owl:Nothing": "concept D\nP(D | bottom) in [0.1, 0.2]\n",
    "type named like a concept": "concept A\nP(A) in [0.1, 0.2]\ntype A: A\n",
}


@pytest.mark.parametrize("suffix", FORMATS)
@pytest.mark.parametrize("case", sorted(EDGE_CASES))
def test_edge_cases_round_trip(case: str, suffix: str, tmp_path: Path) -> None:
    ontology = parse(EDGE_CASES[case])
    assert _round_trip(ontology, suffix, tmp_path) == ontology


# ---------------------------------------------------------------------------
# What other tools see
# ---------------------------------------------------------------------------


def test_owlready2_sees_classes_subclasses_and_intervals(tmp_path: Path) -> None:
    ontology = default_ontology()
    path = tmp_path / "indoor.owl"
    owl.write(ontology, path)

    world = owlready2.World()
    onto = world.get_ontology(path.as_uri()).load()
    namespace = world.get_namespace(onto.base_iri)
    classes = {c.name for c in onto.classes() if c.iri.startswith(onto.base_iri)}
    assert classes == set(ontology.concepts)
    assert {p.name for p in onto.object_properties()} == set(ontology.roles)

    assert namespace.InteriorObject in namespace.Table.is_a
    conjunctions = [c for c in namespace.Cabinet.is_a if isinstance(c, owlready2.And)]
    assert [set(c.Classes) for c in conjunctions] == [{namespace.InteriorObject,
                                                       namespace.OfficeObject}]
    (room,) = namespace.Room.equivalent_to
    assert namespace.Environment in room.Classes
    assert any(isinstance(c, owlready2.Not) for c in room.Classes)

    lower, upper = world[str(LOWER)], world[str(UPPER)]
    assert (lower[namespace.Object], upper[namespace.Object]) == ([0.2], [0.8])
    assert (lower[namespace.near], upper[namespace.near]) == ([0.2], [0.8])
    # P(Table | InteriorObject) is an annotation of the axiom Table rdfs:subClassOf InteriorObject.
    subclass = owlready2.rdfs_subclassof
    assert lower[namespace.Table, subclass, namespace.InteriorObject] == [0.2]
    assert upper[namespace.Table, subclass, namespace.InteriorObject] == [0.8]


def test_owlready2_keeps_conditionals_without_crisp_inclusion(tmp_path: Path) -> None:
    path = tmp_path / "awkward.owl"
    owl.write(AWKWARD, path)
    world = owlready2.World()
    onto = world.get_ontology(path.as_uri()).load()
    rows = world.sparql(f"""
        SELECT ?source ?low WHERE {{
            ?axiom <{OWL.annotatedProperty}> <{CONDITIONED_ON}> ;
                   <{OWL.annotatedSource}> ?source ; <{LOWER}> ?low . }}""")
    assert sorted((source.name, low) for source, low in rows) == [("B", 0.0), ("B", 5e-324)]
    # No crisp subclass relation was invented for a probabilistic statement.
    assert world.get_namespace(onto.base_iri).B.is_a == [owlready2.Thing]


@pytest.mark.parametrize(("suffix", "rdf_format"), [(".ttl", "turtle"), (".nt", "nt")])
def test_rdflib_parses_turtle_and_ntriples_independently(
    suffix: str, rdf_format: str, tmp_path: Path
) -> None:
    ontology = default_ontology()
    path = tmp_path / f"indoor{suffix}"
    owl.write(ontology, path)
    graph = Graph().parse(path, format=rdf_format)
    ns = ontology.iri.removesuffix("#") + "#"

    def name(local: str) -> URIRef:
        return URIRef(ns + local)

    assert (name("Table"), RDFS.subClassOf, name("InteriorObject")) in graph
    assert (name("Object"), LOWER, Literal("0.2", datatype=XSD_DECIMAL)) in graph
    assert set(graph.subjects(RDF.type, OWL.Class)) >= {name(c) for c in ontology.concepts}
    annotated = list(graph.subjects(OWL.annotatedProperty, RDFS.subClassOf))
    assert len(annotated) == len(_conditionals(ontology))
    assert not list(graph.subjects(OWL.annotatedProperty, CONDITIONED_ON))


def test_shipped_owl_file_says_what_the_text_file_says() -> None:
    assert owl.read(DEFAULT_ONTOLOGY_PATH.with_suffix(".owl")) == default_ontology()


# ---------------------------------------------------------------------------
# Hand-written files, as a Protégé user would write them
# ---------------------------------------------------------------------------

PREFIXES = """\
@prefix : <http://example.org/house#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix cm: <https://credalmap.org/vocab#> .
"""

HOUSE = PREFIXES + """\
<http://example.org/house> a owl:Ontology ; rdfs:comment "A tiny house." .
cm:lower a owl:AnnotationProperty .
cm:upper a owl:AnnotationProperty .

:contains a owl:ObjectProperty ; cm:lower 0.1 ; cm:upper "0.9"^^xsd:double .
:Object a owl:Class ; rdfs:label "object"@en ; cm:lower "0.2"^^xsd:decimal ; cm:upper "0.8" .
:Place a owl:Class ; cm:lower 5e-1 ; cm:upper 1 .
:Chair a owl:Class ; rdfs:subClassOf :Object .
[] a owl:Axiom ; owl:annotatedSource :Chair ; owl:annotatedProperty rdfs:subClassOf ;
   owl:annotatedTarget :Object ; cm:lower 0.3 ; cm:upper 0.7 ; rdfs:comment "few are chairs" .
:Room a owl:Class ; owl:equivalentClass [
    owl:intersectionOf ( :Place [ a owl:Restriction ; owl:onProperty :contains ;
                                  owl:allValuesFrom :Object ] ) ] .
:Kitchen a owl:Class .
[] a owl:Axiom ; owl:annotatedSource :Kitchen ; owl:annotatedProperty cm:conditionedOn ;
   owl:annotatedTarget [ a owl:Restriction ; owl:onProperty :contains ;
                         owl:someValuesFrom :Chair ] ;
   cm:lower 0.1 ; cm:upper 0.6 .
[] a owl:Axiom ; owl:annotatedSource :Kitchen ; owl:annotatedProperty cm:conditionedOn ;
   owl:annotatedTarget [ owl:complementOf [ a owl:Restriction ; owl:onProperty :contains ;
                                            owl:someValuesFrom :Chair ] ] ;
   cm:lower 0 ; cm:upper 0.05 .
"""

HOUSE_TEXT = """
ontology <http://example.org/house>
concept Object, Place, Chair, Room, Kitchen
role contains
P(contains) in [0.1, 0.9]
P(Object) in [0.2, 0.8]
P(Place) in [0.5, 1.0]
Chair sub Object
P(Chair | Object) in [0.3, 0.7]
Room equiv Place and only contains.Object
P(Kitchen | some contains.Chair) in [0.1, 0.6]
P(Kitchen | not some contains.Chair) in [0.0, 0.05]
"""


def _turtle(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "house.ttl"
    path.write_text(text, encoding="utf-8")
    return path


def test_hand_written_turtle_imports(tmp_path: Path) -> None:
    imported = owl.read(_turtle(tmp_path, HOUSE))
    assert imported == parse(HOUSE_TEXT)
    assert imported.iri == "http://example.org/house"


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("addition", "expected"),
    [
        (":Room rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :contains ; "
         "owl:minCardinality 2 ] .", ["superclass of Room", "owl:minCardinality"]),
        (":Hall a owl:Class ; owl:equivalentClass [ a owl:Restriction ; "
         "owl:onProperty :contains ; owl:hasValue :chair1 ] .",
         ["definition of Hall", "owl:hasValue"]),
        (":kitchen1 a :Kitchen .", ["individual", "kitchen1 (a Kitchen)"]),
        (":area a owl:DatatypeProperty .", ["area", "data property"]),
        (":Room owl:disjointWith :Object .", ["Room / Object", "owl:disjointWith"]),
        ("[ owl:unionOf ( :Room :Kitchen ) ] rdfs:subClassOf :Place .", ["general class axiom"]),
        (":Room rdfs:subClassOf <http://other.org/Thing> .",
         ["<http://other.org/Thing>", "outside the ontology's namespace"]),
        (":Place cm:lowr 0.2 .", ["unknown CredalMap term", "Place: cm:lowr"]),
        ("[] a owl:Axiom ; owl:annotatedSource :Kitchen ; owl:annotatedProperty rdfs:subClassOf ;"
         " owl:annotatedTarget :Place ; cm:lower 0.1 ; cm:upper 0.2 .",
         ["P(Kitchen | Place)", "subclass axiom the ontology does not have", "cm:conditionedOn"]),
        (":contains a owl:TransitiveProperty .", ["contains: transitive", "characteristic"]),
        (":Hall a owl:Class ; rdfs:subClassOf [ a owl:Restriction ; owl:onProperty "
         "[ owl:inverseOf :contains ] ; owl:someValuesFrom :Object ] .",
         ["superclass of Hall", "owl:inverseOf"]),
        ("[] a owl:AllDisjointClasses ; owl:members ( :Room :Kitchen ) .",
         ["Room / Kitchen", "owl:AllDisjointClasses"]),
        ("<http://example.org/house> owl:imports <http://example.org/garden> .",
         ["<http://example.org/house>", "owl:imports"]),
        (":Room rdfs:subClassOf [ owl:intersectionOf ( :Place ) ] .",
         ["superclass of Room", "owl:intersectionOf needs at least 2 classes"]),
    ],
)
def test_unsupported_constructs_are_named_with_where_they_are(
    addition: str, expected: list[str], tmp_path: Path
) -> None:
    with pytest.raises(OntologyFormatError) as caught:
        owl.read(_turtle(tmp_path, HOUSE + addition + "\n"))
    (diagnostic,) = caught.value.diagnostics  # one construct, one message, no noise
    assert diagnostic.message.startswith(f"{tmp_path / 'house.ttl'}: not supported: ")
    assert ": 1, e.g. " in diagnostic.message
    for fragment in expected:
        assert fragment in diagnostic.message


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ('cm:upper "0.8"', 'cm:upper "lots"', ["class Object", "is not a number"]),
        ('cm:upper "0.8"', 'cm:upper "0.8", "0.9"', ["class Object", "2 cm:upper"]),
        ("cm:lower 0.1 ; cm:upper", "cm:upper", ["object property contains", "0 cm:lower"]),
        ("<http://example.org/house> a owl:Ontology", "<http://example.org/house> a owl:Thing",
         ["expected one owl:Ontology"]),
    ],
)
def test_bad_annotations_are_reported(
    old: str, new: str, expected: list[str], tmp_path: Path
) -> None:
    assert old in HOUSE
    with pytest.raises(OntologyFormatError) as caught:
        owl.read(_turtle(tmp_path, HOUSE.replace(old, new, 1)))
    message = str(caught.value)
    for fragment in expected:
        assert fragment in message


def test_invalid_ontology_gets_validation_errors_with_the_file(tmp_path: Path) -> None:
    cyclic = HOUSE + ":Place rdfs:subClassOf :Room .\n"
    with pytest.raises(OntologyError) as caught:
        owl.read(_turtle(tmp_path, cyclic))
    assert not isinstance(caught.value, OntologyFormatError)
    assert "cycle" in str(caught.value)
    assert str(tmp_path / "house.ttl") in str(caught.value)


@pytest.mark.parametrize(
    ("name", "content", "line", "column"),
    [
        ("bad.ttl", PREFIXES + "<http://example.org/house> a owl:Ontology .\n:A a \n :B :C .\n",
         8, 5),
        ("bad.nt", "<http://x/o> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> "
         "<http://www.w3.org/2002/07/owl#Ontology> .\n<http://x/o#a> oops .\n", 2, 1),
        ("bad.owl", "<?xml version='1.0'?>\n<rdf:RDF xmlns:rdf="
         "'http://www.w3.org/1999/02/22-rdf-syntax-ns#'>\n<rdf:Description>\n</rdf:RDF>\n", 4, 3),
    ],
)
def test_malformed_rdf_reports_file_line_and_column(
    name: str, content: str, line: int, column: int, tmp_path: Path
) -> None:
    path = tmp_path / name
    path.write_text(content, encoding="utf-8")
    with pytest.raises(OntologyFormatError) as caught:
        owl.read(path)
    (diagnostic,) = caught.value.diagnostics
    assert (diagnostic.span.source, diagnostic.span.line, diagnostic.span.column) == (
        str(path), line, column
    )


def test_owl_xml_syntax_is_refused_with_a_hint(tmp_path: Path) -> None:
    path = tmp_path / "house.owl"
    path.write_text('<?xml version="1.0"?>\n<Ontology xmlns="http://www.w3.org/2002/07/owl#" '
                    'ontologyIRI="http://example.org/house"/>\n', encoding="utf-8")
    with pytest.raises(OntologyFormatError, match="OWL/XML syntax.*save it as RDF/XML"):
        owl.read(path)


def test_rdfxml_names_resolve_under_a_urn_iri(tmp_path: Path) -> None:
    # owlready2 writes rdf:about="#A" under xml:base="urn:..."; Python's urljoin cannot
    # resolve that, so the reader must.
    ontology = parse("ontology <urn:x-test:house>\nconcept A\nP(A) in [0.2, 0.8]\n")
    back = _round_trip(ontology, ".owl", tmp_path)
    assert back == ontology
    assert back.iri == "urn:x-test:house"


def test_missing_file_is_a_format_error(tmp_path: Path) -> None:
    with pytest.raises(OntologyFormatError, match="cannot read"):
        owl.read(tmp_path / "absent.ttl")


def test_unknown_extension_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.owl, \.rdf, \.ttl, \.nt"):
        owl.write(default_ontology(), tmp_path / "indoor.json")


def test_a_failed_write_leaves_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "indoor.ttl"
    path.write_text("old", encoding="utf-8")

    def fail(*_: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(owl.os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        owl.write(default_ontology(), path)
    assert path.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["indoor.ttl"]


def test_default_iri_comes_from_the_file_name(tmp_path: Path) -> None:
    anonymous = parse("concept A\nP(A) in [0.2, 0.8]\n")
    back = _round_trip(anonymous, ".ttl", tmp_path)
    assert back.iri == "https://credalmap.org/ontology/onto"
    assert back == anonymous


def test_prior_is_an_annotation_not_an_axiom_node() -> None:
    graph = owl.to_graph(parse("concept A\nP(A) in [0.25, 0.5]\n"))
    (subject,) = graph.subjects(LOWER, Literal("0.25", datatype=XSD_DECIMAL))
    assert str(subject) == "https://credalmap.org/ontology/ontology#A"
    assert not list(graph.subjects(RDF.type, OWL.Axiom))
    assert owl.from_graph(graph, "<graph>").prior("A") == Interval(0.25, 0.5)


@pytest.mark.slow
def test_one_ontology_always_gives_one_file(tmp_path: Path) -> None:
    """Files that live in git must not change when regenerated: no hash-order output."""
    script = (
        "import sys; from ontology import default_ontology, owl\n"
        "for suffix in ('.owl', '.ttl', '.nt'):\n"
        "    owl.write(default_ontology(), sys.argv[1] + suffix)\n"
    )
    for seed in ("1", "2"):
        environment = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run([sys.executable, "-c", script, str(tmp_path / f"seed{seed}")],
                       check=True, env=environment, cwd=ROOT)
    for suffix in FORMATS:
        first = (tmp_path / f"seed1{suffix}").read_bytes()
        assert first == (tmp_path / f"seed2{suffix}").read_bytes()


def test_the_documented_example_means_what_the_documentation_says(tmp_path: Path) -> None:
    document = (ROOT / "docs" / "owl-annotations.md").read_text("utf-8")
    turtle = document.split("```turtle\n", 1)[1].split("```", 1)[0]
    cralc = document.split("is the text\n\n```\n", 1)[1].split("```", 1)[0]
    assert owl.read(_turtle(tmp_path, turtle)) == parse(cralc)
