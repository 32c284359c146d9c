"""The normalisation pass and the grammar: what they read, what they refuse, and where."""

from __future__ import annotations

import pytest

from mapping.language import Allocentric, DescriptionError, Egocentric, Relation, parse
from mapping.language.normaliser import normalise

EGOCENTRIC = [
    ("this is the kitchen", "kitchen", 9),
    ("This is the Kitchen.", "kitchen", 9),
    ("here's the lounge!", "lounge", 8),
    ("We’re in Jun’s lab", "jun's lab", 10),
    ("i'm at the elevator lobby", "elevator lobby", 8),
    ("the kitchen is here", "kitchen", 1),
    ("the kitchen is right here", "kitchen", 1),
    ("room 204 is here", "room 204", 1),
    ("okay, so this is um the kitchen, okay?", "kitchen", 21),
    ("we are now standing in the main lobby", "main lobby", 24),
    ("welcome to the robotics lab", "robotics lab", 12),
    ("here we have the kitchen", "kitchen", 14),
    ("and this would be the mail room", "mail room", 19),
    ("this is room A", "room a", 9),
    ("this is the office of the dean", "office of the dean", 9),
    ("this is Dr. Chen's lab", "dr. chen's lab", 9),
    ("this is 204", "204", 9),
    ("we're standing in the lobby right now", "lobby", 19),
    ("we are sitting in the sitting room", "sitting room", 19),
    ("now we're entering the classroom", "classroom", 20),
    ("you are walking into the copy room", "copy room", 22),
]


@pytest.mark.parametrize(("text", "place", "column"), EGOCENTRIC)
def test_egocentric_forms(text: str, place: str, column: int) -> None:
    sentence = parse(text)
    assert isinstance(sentence, Egocentric)
    assert (sentence.place.key, sentence.place.column) == (place, column)
    assert not sentence.naming


@pytest.mark.parametrize(("text", "subject", "naming", "place"), [
    ("this room is the library", ("room",), False, "library"),
    ("this part of the building is the west wing", ("part", "of", "the", "building"), False,
     "west wing"),
    ("this room is called the Fishbowl", ("room",), True, "fishbowl"),
    ("we call this area the Hub", ("area",), True, "hub"),
    ("this is called the Cave", (), True, "cave"),
])
def test_egocentric_subjects_and_namings(text: str, subject: tuple[str, ...], naming: bool,
                                         place: str) -> None:
    sentence = parse(text)
    assert isinstance(sentence, Egocentric)
    assert (sentence.subject, sentence.naming, sentence.place.key) == (subject, naming, place)


R = Relation
ALLOCENTRIC = [
    ("the kitchen is down the hall", "kitchen", [(R.DOWN, [], None)]),
    ("the kitchen is down the long east hallway", "kitchen", [(R.DOWN, [], None)]),
    ("the lounge is behind you", "lounge", [(R.BEHIND, [], None)]),
    ("the lobby is near to the office", "lobby", [(R.NEAR, ["office"], None)]),
    ("the lobby is next to us", "lobby", [(R.NEXT, [], None)]),
    ("the gym is far away from the classroom", "gym", [(R.FAR, ["classroom"], None)]),
    ("the office is to the left of the classroom", "office", [(R.LEFT, ["classroom"], None)]),
    ("the office is right of you", "office", [(R.RIGHT, [], None)]),
    ("the office is on my right!", "office", [(R.RIGHT, [], None)]),
    ("there's a kitchen near the lounge", "kitchen", [(R.NEAR, ["lounge"], None)]),
    ("THE KITCHEN IS NEAR THE LOUNGE", "kitchen", [(R.NEAR, ["lounge"], None)]),
    # plural and "there are", quantifiers outside the name
    ("there are a couple of offices behind you", "offices", [(R.BEHIND, [], None)]),
    ("the restrooms are at the end of the hall", "restrooms", [(R.END, [], None)]),
    # inverted order, and a comma for the verb
    ("to your right is the library", "library", [(R.RIGHT, [], None)]),
    ("next to the library there's a small study room", "small study room",
     [(R.NEXT, ["library"], None)]),
    ("on your right, the copy room", "copy room", [(R.RIGHT, [], None)]),
    ("the room on your left is the kitchen", "kitchen", [(R.LEFT, [], None)]),
    # bare directions and new relations
    ("the lab is ahead", "lab", [(R.FRONT, [], None)]),
    ("the lounge is next door", "lounge", [(R.NEXT, [], None)]),
    ("there's a restroom nearby", "restroom", [(R.NEAR, [], None)]),
    ("the kitchen is across from the elevators", "kitchen", [(R.ACROSS, ["elevators"], None)]),
    ("the library is opposite the cafeteria", "library", [(R.ACROSS, ["cafeteria"], None)]),
    ("the admin office is across the corridor from the lounge", "admin office",
     [(R.ACROSS, ["lounge"], None)]),
    ("Ben's office is three doors down", "ben's office", [(R.DOORS, [], 3)]),
    ("the lounge is a couple of doors down from the kitchen", "lounge",
     [(R.DOORS, ["kitchen"], 2)]),
    ("the mail room is around the corner from the lobby", "mail room",
     [(R.CORNER, ["lobby"], None)]),
    ("the cafeteria is just past the library", "cafeteria", [(R.PAST, ["library"], None)]),
    ("the quiet room is in the east wing", "quiet room", [(R.IN, ["east wing"], None)]),
    ("the office is between the kitchen and the lab", "office",
     [(R.BETWEEN, ["kitchen", "lab"], None)]),
    # several relations at once
    ("the kitchen's just down the hall on the left", "kitchen",
     [(R.DOWN, [], None), (R.LEFT, [], None)]),
    ("the lab is the second door on the left", "lab", [(R.DOORS, [], 2), (R.LEFT, [], None)]),
    ("the kitchen is down the hall and to the right", "kitchen",
     [(R.DOWN, [], None), (R.RIGHT, [], None)]),
    ("the lab is between the kitchen and the office and on the left", "lab",
     [(R.BETWEEN, ["kitchen", "office"], None), (R.LEFT, [], None)]),
    # "over" that only points, "right now", participles as verbs or in names
    ("the office is over on the left", "office", [(R.LEFT, [], None)]),
    ("the lounge is over by the lifts", "lounge", [(R.NEAR, ["lifts"], None)]),
    ("the office is over the hall", "office", [(R.ACROSS, [], None)]),
    ("the kitchen is located right next to the lifts", "kitchen",
     [(R.NEXT, ["lifts"], None)]),
    ("the sitting room is just behind you", "sitting room", [(R.BEHIND, [], None)]),
    ("the exit is the last door on the right", "exit", [(R.END, [], None), (R.RIGHT, [], None)]),
    # names holding grammar words
    ("the front desk is to your right", "front desk", [(R.RIGHT, [], None)]),
    ("the office of the registrar is across the hall", "office of the registrar",
     [(R.ACROSS, [], None)]),
    ("room A is next to room B", "room a", [(R.NEXT, ["room b"], None)]),
    ("Dr. Nguyen's lab is behind the front desk", "dr. nguyen's lab",
     [(R.BEHIND, ["front desk"], None)]),
    ("room 2.14 is next to room G-07", "room 2.14", [(R.NEXT, ["room g-07"], None)]),
]


@pytest.mark.parametrize(("text", "figure", "relations"), ALLOCENTRIC)
def test_allocentric_forms(text: str, figure: str, relations: list) -> None:
    sentence = parse(text)
    assert isinstance(sentence, Allocentric)
    assert sentence.figure.key == figure
    assert [(r.relation, [lm.key for lm in r.landmarks], r.count)
            for r in sentence.relations] == relations


def test_columns_point_at_the_phrases() -> None:
    sentence = parse("okay, the office is to the left of the classroom")
    assert isinstance(sentence, Allocentric)
    assert sentence.figure.column == len("okay, ") + 1
    [located] = sentence.relations
    assert located.column == len("okay, the office is ") + 1
    assert located.landmarks[0].column == len("okay, the office is to the left of ") + 1
    assert located.landmarks[0].text == "the classroom"


def test_the_normaliser_keeps_what_it_drops() -> None:
    text = "okay, so um the kitchen is, uh, basically right behind you, okay?"
    normalised = normalise(text)
    assert [token.kind for token in normalised.tokens] == [
        "DET", "WORD", "COP", "REL_LANDMARK", "ROBOT"]
    dropped = [word.surface for word in normalised.dropped]
    assert dropped == ["okay", ",", "so", "um", "uh", "basically", "right", ",", "okay", "?"]
    for word in normalised.dropped:  # every span points back into the text
        assert text[word.start:word.end].replace("’", "'") == word.surface


UNREADABLE = [
    ("", 1, "chit-chat"),
    ("okay", 5, "chit-chat"),
    ("the kitchen is", 15, "unreadable"),
    ("this is", 8, "unreadable"),
    ("is this the kitchen?", 20, "question"),
    ("where is the kitchen", 1, "question"),
    ("the # room is here", 5, "unreadable"),
    ("the office is left the classroom", 15, "unreadable"),
    ("the kitchen is near", 20, "unreadable"),
    ("the kitchen is near the lounge and the hall", 36, "unreadable"),  # "and" joins relations
    ("we are the kitchen", 8, "unreadable"),
    ("this is the kitchen. The lab is next door.", 20, "unreadable"),
    ("the library is upstairs", 16, "floor"),
    ("the gym is on the second floor", 12, "floor"),
    ("the lab is on the floor above us", 12, "floor"),
    ("my office is one floor up", 14, "floor"),
    ("the server room is in the basement", 20, "floor"),
    ("the kitchen is down the stairs", 16, "floor"),
    ("the kitchen is over there", 16, "pointing"),
    ("that's the library", 1, "pointing"),
    ("the lab is that way", 12, "pointing"),
    ("turn right at the kitchen", 1, "route"),
    ("follow me please", 1, "route"),
]


@pytest.mark.parametrize(("text", "column", "kind"), UNREADABLE)
def test_refusals_have_a_column_and_a_kind(text: str, column: int, kind: str) -> None:
    with pytest.raises(DescriptionError) as caught:
        parse(text)
    assert (caught.value.column, caught.value.kind) == (column, kind)
    assert caught.value.text == text
    assert f"column {column}" in str(caught.value)


def test_another_floor_is_refused_as_such() -> None:
    with pytest.raises(DescriptionError, match="one floor: 'upstairs' cannot be placed"):
        parse("the library is upstairs")
