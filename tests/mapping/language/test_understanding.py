"""What a description may speak of: places, learned names; refusals of the rest."""

from __future__ import annotations

import pytest

from mapping.language import (
    DescriptionError,
    LanguageModel,
    Lexicon,
    MapView,
    RegionView,
    Relation,
    understand,
)

LEXICON = Lexicon(("Office", "Classroom", "Hallway"))
UNIFORM = {"Office": 1 / 3, "Classroom": 1 / 3, "Hallway": 1 / 3}


@pytest.mark.parametrize(("text", "column"), [
    ("this is it", 9),
    ("this is Maria", 9),
    ("this is amazing", 9),
    ("the coffee machine is behind you", 1),
    ("the project is close to done", 1),
    ("the kitchen is close to done", 25),
    ("the day is far from over", 1),
    ("the kitchen is next to the fridge", 24),
    ("we are in trouble", 11),
    ("Maria is behind you", 1),
])
def test_phrases_that_name_no_place_are_refused_at_their_column(text: str, column: int) -> None:
    with pytest.raises(DescriptionError) as caught:
        understand(text, LEXICON, set())
    assert (caught.value.column, caught.value.kind) == (column, "not-a-place")


def test_a_place_named_by_the_speaker_may_have_any_name() -> None:
    named = understand("this room is called the Fishbowl", LEXICON, set())
    assert (named.figure.name, named.figure.place, named.egocentric) == ("fishbowl", False, True)
    assert understand("this room is the Fishbowl", LEXICON, set()).figure.name == "fishbowl"
    with pytest.raises(DescriptionError, match="does not say which place"):
        understand("this room is it", LEXICON, set())
    # once named, the name is a place to speak of
    later = understand("the kitchen is across from the Fishbowl", LEXICON, {"fishbowl"})
    assert [lm.name for p in later.predicates for lm in p.landmarks] == ["fishbowl"]
    assert understand("this is Maria", LEXICON, {"maria"}).figure.name == "maria"


def test_in_here_is_egocentric_and_between_needs_two_places() -> None:
    assert understand("the kitchen is in here", LEXICON, set()).egocentric
    with pytest.raises(DescriptionError, match="needs two places"):
        understand("the kitchen is between you and the lab", LEXICON, set())
    with pytest.raises(DescriptionError, match="cannot be next to itself"):
        understand("Jun's lab is next to Jun's lab", LEXICON, set())


def test_the_model_learns_names_and_refuses_without_changing() -> None:
    view = MapView((RegionView(0, (0.0, 0.0), UNIFORM), RegionView(1, (4.0, 0.0), UNIFORM)),
                   (0.0, 0.0, 0.0), 0)
    model = LanguageModel(("Office", "Classroom", "Hallway"))
    with pytest.raises(DescriptionError):
        model.describe("the Fishbowl is behind you", view)
    assert model.groundings(view) == {}
    model.describe("we call this room the Fishbowl", view)
    model.describe("the lab is next to the Fishbowl", view)
    groundings = model.groundings(view)
    assert set(groundings) == {"fishbowl", "#2"}
    assert groundings["#2"].label == "Office"
    understood = understand("the lab is two doors down on the right", model.lexicon, set())
    assert [(p.relation, p.count) for p in understood.predicates] == [
        (Relation.DOORS, 2), (Relation.RIGHT, None)]
