"""The place lexicon: longest matches, numbered rooms, plurals, generic words, concept
names, places files and their errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from credal.labels import region_labels
from mapping.language import (
    DescriptionError,
    Lexicon,
    Phrase,
    PlacesFileError,
    bundled_places,
    load_places,
    places_for,
    read_places,
    understand,
)
from ontology import DEFAULT_ONTOLOGY_PATH, default_ontology, parse

INDOOR = ("Office", "Classroom", "Hallway")
WITH_ROOM = ("Office", "Classroom", "Hallway", "Room")


def read(words: str, labels: tuple[str, ...] = INDOOR) -> tuple[str | None, str | None, bool]:
    reading = Lexicon(labels).read(Phrase(tuple(words.split()), 1, True))
    return reading.label, reading.name, reading.place


@pytest.mark.parametrize(("words", "label", "name"), [
    ("corridor", "Hallway", None),
    ("Hall", "Hallway", None),
    ("OFFICE", "Office", None),
    ("lab", "Office", None),
    ("laboratory", "Office", None),
    ("lecture hall", "Classroom", None),
    ("lecture theatre", "Classroom", None),
    # the longest match ending at the head decides, not the last word
    ("main lecture hall", "Classroom", "main lecture hall"),
    ("big seminar room", "Classroom", "big seminar room"),
    ("Jun's office", "Office", "jun's office"),
    ("Dr. Chen's lab", "Office", "dr. chen's lab"),
    ("office of the dean", "Office", "office of the dean"),
    ("Office for Research", "Office", "office for research"),
    ("Department of Physics office", "Office", "department of physics office"),
    # numbered rooms: a concept and a name, or a name alone
    ("classroom 101", "Classroom", "classroom 101"),
    ("office 3B", "Office", "office 3b"),
    ("room 204", None, "room 204"),
    ("room A", None, "room a"),
    ("204", None, "204"),
    # plurals are understood without being listed
    ("offices", "Office", None),
    ("libraries", None, "libraries"),
    # places of no concept of this map: names, no label
    ("kitchen", None, "kitchen"),
    ("conference room", None, "conference room"),
    ("study room", None, "study room"),
    ("dining hall", None, "dining hall"),
    ("kitchen area", None, "kitchen area"),
])
def test_places_are_read_by_their_head(words: str, label: str | None, name: str | None) -> None:
    assert read(words) == (label, name, True)


@pytest.mark.parametrize("words", ["it", "Maria", "the project", "coffee machine",
                                   "kitchen sink", "best part", "fridge", "printer"])
def test_phrases_without_a_place_word_are_no_places(words: str) -> None:
    label, name, place = read(words)
    assert (label, place) == (None, False)
    assert name == words.lower()


def test_the_label_set_decides_which_concepts_are_labels() -> None:
    assert read("room 204", WITH_ROOM) == ("Room", "room 204", True)
    assert read("room", WITH_ROOM) == ("Room", None, True)
    # a concept's own name is a word for it: a home ontology's labels
    home = ("Kitchen", "Bathroom", "LivingRoom")
    assert read("kitchen", home) == ("Kitchen", None, True)
    assert read("our living room", home) == ("LivingRoom", "our living room", True)
    # an office is still a place there, of no label
    assert read("office", home) == (None, "office", True)


def test_a_places_file_of_ones_own() -> None:
    places = read_places("# a home\nKitchen: kitchen, kitchenette\n"
                         "Bathroom: bathroom,\n   loo, toilet\nplaces: porch\n"
                         "generic: area\n")
    lexicon = Lexicon(("Kitchen", "Bathroom"), places)
    assert lexicon.read(Phrase(("loo",), 1, True)).label == "Bathroom"
    assert lexicon.read(Phrase(("the", "kitchenette", "area"), 1, True)).label == "Kitchen"
    assert lexicon.read(Phrase(("porch",), 1, True)).place
    assert not lexicon.read(Phrase(("office",), 1, True)).place


@pytest.mark.parametrize(("text", "where"), [
    ("  loo, toilet\n", "<places>:1: a continuation line"),
    ("Kitchen kitchen\n", "<places>:1: expected 'Concept: word"),
    ("Kitchen: kitchen\n9lives: cat\n", "<places>:2: expected"),
])
def test_a_bad_places_file_says_where(text: str, where: str) -> None:
    with pytest.raises(PlacesFileError, match=where):
        read_places(text)


def test_the_bundled_places_file_sits_beside_the_ontology(tmp_path: Path) -> None:
    bundled = DEFAULT_ONTOLOGY_PATH.with_suffix(".places")
    places = load_places(bundled)
    assert places.concepts[("lecture", "hall")] == "Classroom"
    assert places.concepts[("lab",)] == "Office"
    with pytest.raises(PlacesFileError, match="cannot be read"):
        load_places(tmp_path / "missing.places")


HOME_PATH = DEFAULT_ONTOLOGY_PATH.with_name("home.cralc")


def home_labels() -> tuple[str, ...]:
    return tuple(region_labels(parse(HOME_PATH.read_text(encoding="utf-8"), str(HOME_PATH))))


@pytest.mark.parametrize(("words", "label", "place"), [
    ("lounge", "LivingRoom", True), ("sitting room", "LivingRoom", True),
    ("en suite", "Bathroom", True), ("loo", "Bathroom", True),
    ("guest room", "Bedroom", True), ("landing", "Hallway", True),
    ("kitchenette", "Kitchen", True),
    ("dining room", None, True),  # a place of no concept of the home ontology
    ("lab", None, False), ("classroom", None, False),  # an office building's words
])
def test_the_home_ontology_s_labels_take_the_home_s_words(words: str, label: str | None,
                                                          place: bool) -> None:
    labels = home_labels()
    assert labels == ("Kitchen", "Bathroom", "Bedroom", "LivingRoom", "Hallway")
    assert read(words, labels)[::2] == (label, place)


def test_each_bundled_ontology_s_labels_take_the_places_file_beside_it() -> None:
    indoor = tuple(region_labels(default_ontology()))
    assert places_for(indoor) is bundled_places()
    assert places_for(home_labels()) == load_places(HOME_PATH.with_suffix(".places"))
    # every word the home file has for a label is read as that label
    lexicon = Lexicon(home_labels())
    for label in home_labels():
        for words in lexicon.words_for(label):
            assert lexicon.read(Phrase(tuple(words.split()), 1, True)).label == label


def test_labels_no_bundled_file_names_have_their_own_names_only() -> None:
    lexicon = Lexicon(("Ward", "OperatingTheatre"))
    assert lexicon.words_for("OperatingTheatre") == ("operating theatre",)
    assert lexicon.read(Phrase(("operating", "theatre"), 1, True)).label == "OperatingTheatre"
    assert lexicon.read(Phrase(("the", "ward", "area"), 1, True)).label == "Ward"
    assert not lexicon.read(Phrase(("office",), 1, True)).place


def test_a_refusal_names_the_ontology_s_places() -> None:
    with pytest.raises(DescriptionError, match="'the kitchen', 'the bathroom'"):
        understand("this is Maria", Lexicon(home_labels()), set())
    with pytest.raises(DescriptionError, match="'the office', 'the classroom'"):
        understand("this is Maria", Lexicon(INDOOR), set())
