"""The description grammar: what it reads, what it refuses (with the column), vocabulary."""

from __future__ import annotations

import pytest

from mapping.language import DescriptionError, Lexicon, Relation, parse
from mapping.language.sentences import Allocentric, Egocentric, Phrase

EGOCENTRIC = [
    ("this is the kitchen", "kitchen", 9),
    ("This is the Kitchen.", "kitchen", 9),
    ("here is the lounge", "lounge", 9),
    ("here's the lounge!", "lounge", 8),
    ("we are in Jun's lab", "jun's lab", 11),
    ("We’re in Jun’s lab", "jun's lab", 10),
    ("I am in the conference room", "conference room", 9),
    ("i'm at the elevator lobby", "elevator lobby", 8),
    ("you are in an office", "office", 12),
    ("you're in a classroom", "classroom", 11),
    ("the kitchen is here", "kitchen", 1),
    ("room 204 is here", "room 204", 1),
]


@pytest.mark.parametrize(("text", "place", "column"), EGOCENTRIC)
def test_egocentric_forms(text: str, place: str, column: int) -> None:
    sentence = parse(text)
    assert isinstance(sentence, Egocentric)
    assert sentence.place.key == place
    assert sentence.place.column == column


ALLOCENTRIC = [
    ("the kitchen is down the hall", "kitchen", Relation.DOWN, None),
    ("the kitchen is down the corridor.", "kitchen", Relation.DOWN, None),
    ("the kitchen is down the long east hallway", "kitchen", Relation.DOWN, None),
    ("the lounge is behind you", "lounge", Relation.BEHIND, None),
    ("the lounge is behind me", "lounge", Relation.BEHIND, None),
    ("the elevator lobby is near the conference room", "elevator lobby", Relation.NEAR,
     "conference room"),
    ("the lobby is near to the office", "lobby", Relation.NEAR, "office"),
    ("the lobby is next to us", "lobby", Relation.NEAR, None),
    ("the lobby is close to here", "lobby", Relation.NEAR, None),
    ("the printer room is by the hall", "printer room", Relation.NEAR, "hall"),
    ("the printer room is beside Jun's lab", "printer room", Relation.NEAR, "jun's lab"),
    ("the gym is far from here", "gym", Relation.FAR, None),
    ("the gym is far away from the classroom", "gym", Relation.FAR, "classroom"),
    ("the office is left of the classroom", "office", Relation.LEFT, "classroom"),
    ("the office is to the left of the classroom", "office", Relation.LEFT, "classroom"),
    ("the office is on the right of the classroom", "office", Relation.RIGHT, "classroom"),
    ("the office is right of you", "office", Relation.RIGHT, None),
    ("the office is to your left", "office", Relation.LEFT, None),
    ("the office is on my right!", "office", Relation.RIGHT, None),
    ("the office is in front of you", "office", Relation.FRONT, None),
    ("the office is ahead of the lounge", "office", Relation.FRONT, "lounge"),
    ("there is a kitchen behind you", "kitchen", Relation.BEHIND, None),
    ("there's a kitchen near the lounge", "kitchen", Relation.NEAR, "lounge"),
    ("Jun's lab is in front of you", "jun's lab", Relation.FRONT, None),
    ("THE KITCHEN IS NEAR THE LOUNGE", "kitchen", Relation.NEAR, "lounge"),
]


@pytest.mark.parametrize(("text", "figure", "relation", "landmark"), ALLOCENTRIC)
def test_allocentric_forms(
    text: str, figure: str, relation: Relation, landmark: str | None
) -> None:
    sentence = parse(text)
    assert isinstance(sentence, Allocentric)
    assert sentence.figure.key == figure
    assert sentence.relation is relation
    assert (sentence.landmark.key if sentence.landmark else None) == landmark


def test_landmark_columns_point_at_the_phrase() -> None:
    sentence = parse("the office is to the left of the classroom")
    assert isinstance(sentence, Allocentric)
    assert sentence.landmark is not None
    assert sentence.landmark.column == len("the office is to the left of ") + 1
    assert sentence.landmark.text == "the classroom"


UNREADABLE = [
    ("", 1),
    ("the kitchen is", 15),
    ("this is", 8),
    ("is this the kitchen?", 1),
    ("the # room is here", 5),
    ("the office is left the classroom", 20),
    ("the kitchen is down the stairs", 21),
    ("the kitchen is down the hall stairs", 21),
    ("the kitchen is near", 20),
    ("the Department of Physics is here", 16),
    ("the kitchen is near the lounge and the hall", 36),
    ("we are the kitchen", 8),
    ("the kitchen is behind you, I think", 26),
]


@pytest.mark.parametrize(("text", "column"), UNREADABLE)
def test_unreadable_sentences_raise_with_the_column(text: str, column: int) -> None:
    with pytest.raises(DescriptionError) as caught:
        parse(text)
    assert caught.value.column == column
    assert caught.value.text == text
    assert f"column {column}" in str(caught.value)


LABELS = ("Office", "Classroom", "Hallway", "Room")
READINGS = [
    (("corridor",), "Hallway", None),
    (("Hall",), "Hallway", None),
    (("OFFICE",), "Office", None),
    (("lecture", "hall"), "Classroom", None),
    (("seminar", "room"), "Classroom", None),
    (("Jun's", "office"), "Office", "jun's office"),
    (("conference", "room"), "Room", "conference room"),
    (("Jun's", "lab"), None, "jun's lab"),
    (("lab",), None, "lab"),
    (("kitchen",), None, "kitchen"),
]


@pytest.mark.parametrize(("words", "label", "name"), READINGS)
def test_vocabulary_reads_labels_synonyms_head_nouns_and_names(
    words: tuple[str, ...], label: str | None, name: str | None
) -> None:
    reading = Lexicon(LABELS).read(Phrase(words, 1, True))
    assert (reading.label, reading.name) == (label, name)


def test_vocabulary_follows_the_label_set() -> None:
    with_kitchen = Lexicon(("Kitchen", "Hallway"))
    assert with_kitchen.read(Phrase(("kitchen",), 1, True)).label == "Kitchen"
    # Synonyms of labels that are not in the set are ignored: "office" is a name here.
    office = with_kitchen.read(Phrase(("office",), 1, True))
    assert (office.label, office.name) == (None, "office")
