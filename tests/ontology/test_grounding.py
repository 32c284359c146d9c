"""Grounding declarations: place and object roots, detector and region labels, negative
labels; their defaults, their checks, their warnings, and their way through OWL."""

from __future__ import annotations

from pathlib import Path

import pytest

from ontology import (
    DEFAULT_ONTOLOGY_PATH,
    NotClassifiableError,
    OntologyError,
    default_ontology,
    dumps,
    owl,
    parse,
    require_classifiable,
)

HOUSE = """
concept Place, Thing, Appliance, Stove, Fridge, Bed, Sofa, Board, Kitchen, Bedroom, Lounge
role contains
P(contains) in [0.2, 0.8]
P(Place) in [0.2, 0.8]
P(Thing) in [0.2, 0.8]
Appliance sub Thing
P(Appliance | Thing) in [0.2, 0.8]
Stove sub Appliance
P(Stove | Appliance) in [0.2, 0.8]
Fridge sub Appliance
P(Fridge | Appliance) in [0.2, 0.8]
Bed sub Thing
P(Bed | Thing) in [0.2, 0.8]
Sofa sub Thing
P(Sofa | Thing) in [0.2, 0.8]
Board sub Thing
P(Board | Thing) in [0.2, 0.8]
Kitchen equiv Place and some contains.Stove and not some contains.Bed
Bedroom equiv Place and some contains.Bed and not some contains.Appliance
Lounge equiv Place and some contains.Sofa and not some contains.Bed
    and not some contains.Stove
"""

ROOTS = "place root Place\nobject root Thing\n"


def errors(text: str) -> list[str]:
    with pytest.raises(OntologyError) as caught:
        parse(text, "g.cralc")
    return str(caught.value).splitlines()


def line_of(text: str, fragment: str) -> int:
    """The 1-based line of ``text`` that contains ``fragment``."""
    return next(n for n, line in enumerate(text.splitlines(), 1) if fragment in line)


# ---------------------------------------------------------------------------
# Declared and defaulted roles
# ---------------------------------------------------------------------------


def test_the_bundled_ontology_declares_what_the_defaults_would_give() -> None:
    declared = default_ontology()
    text = DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8")
    undeclared = parse(text.split("# --- Grounding roles")[0])
    assert declared.grounding.declared == {"place_root", "object_root", "detector_labels",
                                           "region_labels", "negatives"}
    assert undeclared.grounding.declared == frozenset()
    for field in ("place_root", "object_root", "detector_labels", "region_labels", "negatives"):
        assert getattr(declared.grounding, field) == getattr(undeclared.grounding, field)
    assert declared.grounding.region_labels == ("Office", "Classroom", "Hallway")
    assert declared.grounding.place_root == "Environment"
    assert declared.grounding.object_root == "Object"
    assert declared.warnings == () and undeclared.warnings == ()


def test_declared_roots_and_labels() -> None:
    house = parse(HOUSE + ROOTS + "detector labels Stove, Fridge, Bed, Sofa\n")
    roles = house.grounding
    assert (roles.place_root, roles.object_root) == ("Place", "Thing")
    assert roles.detector_labels == ("Stove", "Fridge", "Bed", "Sofa")
    # region labels default to the leaves under the declared place root
    assert roles.region_labels == ("Kitchen", "Bedroom", "Lounge")
    assert roles.sets_false("Stove") == {"Fridge", "Bed", "Sofa"}
    assert house.warnings == ()
    assert require_classifiable(house) is roles


def test_defaulted_detector_labels_are_the_leaves_under_the_object_root() -> None:
    roles = parse(HOUSE + ROOTS).grounding
    assert roles.detector_labels == ("Stove", "Fridge", "Bed", "Sofa", "Board")
    assert roles.declared == {"place_root", "object_root"}


@pytest.mark.parametrize(("rules", "expected"), [
    ("", {"Stove": {"Fridge", "Bed", "Board"}, "Board": {"Stove", "Fridge", "Bed"}}),
    # the CRALC paper's convention: a detection never sets Board false
    ("detection sets false other labels except Board\n",
     {"Stove": {"Fridge", "Bed"}, "Board": {"Stove", "Fridge", "Bed"}}),
    ("detection sets false nothing\n", {"Stove": set(), "Board": set()}),
    ("detection sets false Bed, Stove\n", {"Stove": {"Bed"}, "Board": {"Bed", "Stove"}}),
    ("detection sets false other labels except Board\ndetection of Board sets false nothing\n",
     {"Stove": {"Fridge", "Bed"}, "Board": set(), "Fridge": {"Stove", "Bed"}}),
    ("detection of Stove, Fridge sets false Bed\n",
     {"Stove": {"Bed"}, "Fridge": {"Bed"}, "Bed": {"Stove", "Fridge", "Board"}}),
    ("detection of Stove sets false other labels except Fridge\n",
     {"Stove": {"Bed", "Board"}, "Bed": {"Stove", "Fridge", "Board"}}),
])
def test_what_a_detection_sets_false(rules: str, expected: dict[str, set[str]]) -> None:
    ontology = parse(HOUSE + ROOTS + "detector labels Stove, Fridge, Bed, Board\n" + rules)
    for label, negated in expected.items():
        assert ontology.grounding.sets_false(label) == negated, label
    assert set(ontology.grounding.negative_map) == {"Stove", "Fridge", "Bed", "Board"}
    with pytest.raises(KeyError, match="not a detector label"):
        ontology.grounding.sets_false("Sofa")


def test_declarations_print_canonically_and_read_back() -> None:
    text = (HOUSE + "detection of Sofa sets false nothing\nregion labels Lounge, Kitchen\n"
            + "detection sets false other labels except Board, Sofa\n" + ROOTS
            + "detector labels Stove, Fridge,\n    Bed, Sofa, Board\n"
            + "detection of Bed sets false Stove, Fridge\n")
    ontology = parse(text)
    printed = dumps(ontology)
    assert (
        "place root Place\nobject root Thing\ndetector labels Stove, Fridge, Bed, Sofa, Board\n"
        "region labels Lounge, Kitchen\ndetection sets false other labels except Board, Sofa\n"
        "detection of Sofa sets false nothing\ndetection of Bed sets false Stove, Fridge\n"
    ) in printed
    again = parse(printed)
    assert again == ontology and dumps(again) == printed
    assert again.grounding == ontology.grounding


def test_order_of_listed_labels_is_not_part_of_the_meaning() -> None:
    first = parse(HOUSE + ROOTS + "detector labels Stove, Bed\n")
    second = parse(HOUSE + ROOTS + "detector labels Bed, Stove\n")
    assert first == second
    assert first != parse(HOUSE + ROOTS + "detector labels Bed\n")
    assert first != parse(HOUSE + ROOTS)  # declared is not the same as defaulted


def test_grounding_words_are_names_where_no_declaration_can_be() -> None:
    ontology = parse(
        "concept Room, Chair\nrole object, place, labels\n"
        "P(object) in [0.2, 0.8]\nP(place) in [0.2, 0.8]\nP(labels) in [0.2, 0.8]\n"
        "P(Chair) in [0.2, 0.8]\nRoom equiv some object.Chair and only place.Chair\n"
        "type place: Room\ntype object: Chair\nplace root Room\nobject root Chair\n"
    )
    assert ontology.roles == ("object", "place", "labels")
    assert set(ontology.types) == {"place", "object"}
    assert parse(dumps(ontology)) == ontology


def test_a_grounding_word_cannot_name_a_concept() -> None:
    assert errors("concept place\nP(place) in [0.2, 0.8]\n") == [
        "g.cralc:1:9: 'place' is not a valid concept name: use letters, digits and _, "
        "not starting with a digit, and no keyword",
    ]


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(("addition", "line", "column", "message"), [
    ("region labels Kitchn\n", 1, 15, "unknown concept 'Kitchn' (did you mean 'Kitchen'?)"),
    ("detector labels Stove, Frige\n", 1, 24,
     "unknown concept 'Frige' (did you mean 'Fridge'?)"),
    ("detection of Stoev sets false nothing\n", 1, 14,
     "unknown concept 'Stoev' (did you mean 'Stove'?)"),
    ("detection sets false other labels except contains\n", 1, 42,
     "'contains' is a role, not a concept"),
    ("place root Place\n", 1, 1, "`place root` is declared twice (first at FIRST)"),
    ("region labels Kitchen, Lounge, Kitchen\n", 1, 32, "'Kitchen' is listed twice"),
    ("detection sets false nothing\ndetection sets false Bed\n", 2, 1,
     "the default `detection sets false` is declared twice (first at FIRST)"),
    ("detection of Bed sets false nothing\ndetection of Sofa, Bed sets false Stove\n", 2, 1,
     "`detection of Bed` is declared twice (first at FIRST)"),
])
def test_declarations_that_are_wrong_on_their_own(addition: str, line: int, column: int,
                                                   message: str) -> None:
    before = HOUSE + ROOTS
    start = len(before.splitlines())
    first = {"`place root`": line_of(before, "place root"),
             "the default": start + 1, "`detection of Bed`": start + 1}
    for key, number in first.items():
        if message.startswith(key):
            message = message.replace("FIRST", f"g.cralc:{number}:1")
    assert errors(before + addition) == [f"g.cralc:{start + line}:{column}: {message}"]


@pytest.mark.parametrize(("addition", "fragments"), [
    ("region labels Kitchen, Stove\n",
     ["region label Stove is not under the place root Place"]),
    ("region labels Place\n", ["the place root Place cannot be one of the region labels"]),
    ("detector labels Stove, Kitchen\n",
     ["detector label Kitchen is not under the object root Thing"]),
    ("detection of Kitchen sets false nothing\n",
     ["`detection of Kitchen`: Kitchen is not a detector label (they are: Stove, Fridge, Bed, "
      "Sofa, Board)"]),
    ("detection sets false other labels except Appliance\n",
     ["Appliance is not a detector label"]),
    ("detection of Bed sets false Stove, Bed\n", ["a detection of Bed cannot set Bed false"]),
])
def test_declarations_that_contradict_the_hierarchy(addition: str,
                                                    fragments: list[str]) -> None:
    text = HOUSE + ROOTS + addition
    (problem,) = errors(text)
    assert problem.startswith(f"g.cralc:{line_of(text, addition.strip())}:")
    for fragment in fragments:
        assert fragment in problem


def test_region_labels_one_under_the_other_overlap() -> None:
    text = HOUSE.replace("concept Place,", "concept Place, Cosy,") + ROOTS + (
        "Cosy equiv Lounge and some contains.Board\nregion labels Lounge, Cosy, Kitchen\n")
    (problem,) = errors(text)
    assert problem == (
        f"g.cralc:{line_of(text, 'region labels')}:23: region labels Lounge and Cosy overlap: "
        "every Cosy is a Lounge; region labels must exclude each other (keep the more "
        "specific one)"
    )


def test_one_concept_cannot_be_both_roots() -> None:
    (problem,) = errors(HOUSE + "place root Place\nobject root Place\n")
    assert "Place cannot be both the place root and the object root" in problem


def test_labels_need_their_root() -> None:
    text = HOUSE + "region labels Kitchen\n"
    (problem,) = errors(text)
    assert problem == (
        f"g.cralc:{line_of(text, 'region labels')}:1: `region labels` needs a place root: "
        "declare `place root C` (there is no concept Environment)"
    )


# ---------------------------------------------------------------------------
# Warnings, and what classifying consumers require
# ---------------------------------------------------------------------------


def test_an_ontology_without_roots_is_valid_with_a_warning_and_not_classifiable() -> None:
    house = parse(HOUSE, "house.cralc")
    assert house.grounding.place_root is None and house.grounding.object_root is None
    assert [w.message for w in house.warnings] == [
        "places cannot be classified until a place root is declared: add `place root C` "
        "naming the concept every place is (there is no concept Environment to take by "
        "default)",
        "places cannot be classified until an object root is declared: add `object root C` "
        "naming the concept every detected object is (there is no concept Object to take "
        "by default)",
    ]
    with pytest.raises(NotClassifiableError) as caught:
        require_classifiable(house)
    assert [d.message for d in caught.value.diagnostics] == [w.message for w in house.warnings]


def test_a_root_with_nothing_under_it_is_located_at_its_declaration() -> None:
    text = HOUSE + "place root Stove\nobject root Thing\n"
    house = parse(text, "house.cralc")
    (warning,) = house.warnings
    assert str(warning.span) == f"house.cralc:{line_of(text, 'place root')}:1"
    assert "no place concept under the place root Stove can be a region label" in warning.message


def test_region_labels_that_may_overlap_are_a_warning() -> None:
    # Lounge without `not some contains.Bed` may contain a bed: it may be a Bedroom.
    text = HOUSE.replace("Lounge equiv Place and some contains.Sofa and not some contains.Bed",
                         "Lounge equiv Place and some contains.Sofa") + ROOTS
    (warning,) = parse(text).warnings
    assert warning.message.startswith("region labels Bedroom and Lounge may overlap")
    assert "`and not some contains.X`" in warning.message
    assert warning.span is None  # the labels are defaulted: nothing to point at


def test_the_overlap_warning_speaks_of_the_files_own_role() -> None:
    text = (HOUSE.replace("Lounge equiv Place and some contains.Sofa and not some contains.Bed",
                          "Lounge equiv Place and some contains.Sofa")
            .replace("contains", "holds") + ROOTS)
    (warning,) = parse(text).warnings
    assert "`and not some holds.X`" in warning.message


def test_exclusion_through_inclusions_and_universal_restrictions() -> None:
    text = HOUSE + ROOTS + (
        "region labels Kitchen, Bedroom\n"
    )
    assert parse(text).warnings == ()
    only = HOUSE.replace("and not some contains.Appliance", "and only contains.(not Appliance)")
    assert parse(only + ROOTS + "region labels Kitchen, Bedroom\n").warnings == ()


# ---------------------------------------------------------------------------
# OWL
# ---------------------------------------------------------------------------


DECLARED = HOUSE + ROOTS + (
    "detector labels Stove, Fridge, Bed, Sofa, Board\nregion labels Kitchen, Lounge\n"
    "detection sets false other labels except Board\ndetection of Board sets false nothing\n"
    "detection of Sofa sets false Bed, Stove\n"
)


@pytest.mark.parametrize("suffix", [".owl", ".ttl", ".nt"])
def test_declarations_round_trip_through_owl(suffix: str, tmp_path: Path) -> None:
    ontology = parse(DECLARED)
    path = tmp_path / f"house{suffix}"
    owl.write(ontology, path)
    back = owl.read(path)
    assert back == ontology
    # RDF keeps no order: the lists come back in the order of the concepts
    assert set(back.grounding.detector_labels) == set(ontology.grounding.detector_labels)
    assert back.grounding.negative_map == ontology.grounding.negative_map
    assert parse(dumps(back)) == ontology


def test_declarations_are_annotations_a_protege_user_can_read() -> None:
    from rdflib import URIRef

    from ontology.owl_vocabulary import (
        DETECTION_SETS_FALSE,
        NO_LABEL,
        OTHER_LABELS,
        PLACE_ROOT,
        REGION_LABEL,
    )

    graph = owl.to_graph(parse(DECLARED), stem="house")
    header = URIRef("https://credalmap.org/ontology/house")
    name = "https://credalmap.org/ontology/house#".__add__
    assert (header, PLACE_ROOT, URIRef(name("Place"))) in graph
    assert set(graph.objects(header, REGION_LABEL)) == {URIRef(name("Kitchen")),
                                                        URIRef(name("Lounge"))}
    assert (header, DETECTION_SETS_FALSE, OTHER_LABELS) in graph
    assert (URIRef(name("Board")), DETECTION_SETS_FALSE, NO_LABEL) in graph


@pytest.mark.parametrize(("turtle", "fragment"), [
    (":Board cm:detectionSetsFalse cm:noLabel, :Bed .", "cm:noLabel alone"),
    (":Board cm:detectionKeeps :Bed .", "cm:detectionKeeps needs cm:detectionSetsFalse"),
    ("<http://example.org/house> cm:placeRoot :Place, :Thing .", "one class, found 2"),
])
def test_bad_declarations_in_owl_are_reported(turtle: str, fragment: str,
                                              tmp_path: Path) -> None:
    path = tmp_path / "house.ttl"
    path.write_text(
        "@prefix : <http://example.org/house#> .\n"
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "@prefix cm: <https://credalmap.org/vocab#> .\n"
        "<http://example.org/house> a owl:Ontology .\n"
        ":Place a owl:Class ; cm:lower 0.2 ; cm:upper 0.8 .\n"
        ":Thing a owl:Class ; cm:lower 0.2 ; cm:upper 0.8 .\n"
        ":Board a owl:Class ; cm:lower 0.2 ; cm:upper 0.8 .\n"
        ":Bed a owl:Class ; cm:lower 0.2 ; cm:upper 0.8 .\n" + turtle + "\n", encoding="utf-8")
    with pytest.raises(OntologyError, match=fragment):
        owl.read(path)
