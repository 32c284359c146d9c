"""``MapLanguage.state``/``replayed``: the language model rebuilt from its logged inputs
(the views it was called on) must be the model it was, without the map behind them."""

from __future__ import annotations

import copy
import json

import pytest

from api.service.map_language import LanguageStateError, MapLanguage
from mapping.filter import FilterSettings
from mapping.language import view_of_map
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

LABELS = ("Office", "Classroom", "Hallway", "Room")
HALL = {"Sign": 1, "Extinguisher": 1}
OFFICE = {"Chair": 2, "Monitor": 1}
CLASSROOM = {"Chair": 4, "Board": 1}
STOPS = [HALL, HALL, OFFICE, OFFICE, HALL, HALL, CLASSROOM, CLASSROOM, HALL, HALL,
         OFFICE, OFFICE, HALL, HALL, CLASSROOM, CLASSROOM, HALL, HALL]


def walk(topological_map: TopologicalMap, language: MapLanguage, stops: range) -> None:
    for i in stops:
        theta = 3.14159 if i == len(STOPS) - 1 else 0.0
        topological_map.observe((3.0 * i, 0.0, theta), STOPS[i])
        language.map_changed(topological_map)


@pytest.fixture(scope="module")
def said() -> tuple[TopologicalMap, MapLanguage]:
    """A map and what was said to it: descriptions, a question answered, one left open."""
    topological_map = TopologicalMap(LABELS, table_prior, seed=1,
                                     settings=FilterSettings(particles=4))
    language = MapLanguage(LABELS)
    walk(topological_map, language, range(10))
    language.describe(topological_map, "the kitchen is down the hall", 10)
    language.describe(topological_map, "okay, this is the lab", 10, speaker="ana")
    first = language.ask(topological_map, 100.0)
    assert first is not None
    language.answer(topological_map, first.id, False)
    walk(topological_map, language, range(10, len(STOPS)))
    language.describe(topological_map, "this is the office", len(STOPS), source="observation")
    language.describe(topological_map, "the library is down the hall", len(STOPS))
    assert language.ask(topological_map, 500.0) is not None
    return topological_map, language


def test_the_replayed_model_is_the_model(said: tuple[TopologicalMap, MapLanguage]) -> None:
    topological_map, language = said
    state = json.loads(json.dumps(language.state()))  # what the store keeps
    replayed = MapLanguage.replayed(LABELS, state)
    assert replayed.descriptions == language.descriptions
    assert replayed.asked == language.asked and replayed.asked is not None
    assert replayed.speakers() == language.speakers()
    assert [s.speaker for s in language.speakers()] == ["ana", "guide"]
    view = view_of_map(topological_map)
    assert replayed.model.groundings(view) == language.model.groundings(view)
    assert replayed.model.reground(view) == language.model.reground(view)
    # the open question is open in both, and answering it changes both alike
    question_id = language.asked.id
    originals = copy.deepcopy(language.model)
    assert replayed.model.answer(question_id, True, view) == \
        originals.answer(question_id, True, view)
    assert replayed.state() == language.state()


def test_a_state_the_model_does_not_reproduce_is_refused(
    said: tuple[TopologicalMap, MapLanguage],
) -> None:
    state = said[1].state()
    asks = [i for i, call in enumerate(state["calls"]) if call["call"] == "ask"]
    assert len(asks) == 2
    other_question = copy.deepcopy(state)
    other_question["calls"][asks[0]]["question"] = "q9"
    with pytest.raises(LanguageStateError, match=f"call {asks[0]}: .*instead of question 'q9'"):
        MapLanguage.replayed(LABELS, other_question)
    broken_view = copy.deepcopy(state)
    broken_view["calls"][0]["view"]["current_region"] = 99
    with pytest.raises(LanguageStateError, match="call 0: ViewError: current region 99"):
        MapLanguage.replayed(LABELS, broken_view)
    with pytest.raises(LanguageStateError, match="version must be 2"):
        MapLanguage.replayed(LABELS, state | {"version": 1})
    with pytest.raises(LanguageStateError, match="'q7' was never asked"):
        MapLanguage.replayed(LABELS, state | {"asked": "q7"})
