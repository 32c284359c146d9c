"""Question choice, information gain, costs, answers folded back, answer errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.language import (
    LanguageError,
    LanguageModel,
    Lexicon,
    MapView,
    NoiseModel,
    Phrase,
    QuestionCosts,
    QuestionError,
    RegionView,
    Relation,
)
from mapping.language.grounding import Referent
from mapping.language.questions import information_gain, probes_for

LABELS = ("Office", "Classroom", "Hallway", "Room")
UNIFORM = {label: 0.25 for label in LABELS}
EPS = NoiseModel().answer_noise
COSTS = QuestionCosts()


def binary_entropy(p: float) -> float:
    return -p * math.log2(p) - (1 - p) * math.log2(1 - p)


def corridor(current: int = 0) -> MapView:
    """The robot at the origin facing +x, one region 4 m ahead and one 4 m behind."""
    positions = {0: (0.0, 0.0), 1: (4.0, 0.0), 2: (-4.0, 0.0)}
    return MapView(tuple(RegionView(rid, xy, UNIFORM) for rid, xy in positions.items()),
                   (0.0, 0.0, 0.0), current)


def kitchen_near_you() -> tuple[LanguageModel, MapView]:
    """A model told "the kitchen is near you" in the corridor: the kitchen is 50/50 the
    region ahead or the one behind."""
    model = LanguageModel(LABELS)
    view = corridor()
    model.describe("the kitchen is near you", view)
    return model, view


def posterior(model: LanguageModel, key: str, view: MapView) -> list[float]:
    grounding = model.groundings(view)[key].posterior
    assert grounding is not None
    return [grounding[rid] for rid in view.ids]


def test_information_gain_closed_forms() -> None:
    half = np.array([0.5, 0.5])
    # A noiseless split of a fair coin is worth one bit; a noisy one the capacity of a
    # binary symmetric channel, 1 - H(ε); an answer that ignores the region nothing.
    assert information_gain(half, np.array([1.0, 0.0])) == pytest.approx(1.0)
    assert information_gain(half, np.array([1 - EPS, EPS])) == pytest.approx(
        1 - binary_entropy(EPS))
    assert information_gain(half, np.array([0.7, 0.7])) == pytest.approx(0.0, abs=1e-12)
    # A hand-worked uneven case: π = (.8, .2), P(yes | r) = (.9, .1).
    p_yes = 0.8 * 0.9 + 0.2 * 0.1
    expected = (binary_entropy(0.2) - p_yes * binary_entropy(0.72 / p_yes)
                - (1 - p_yes) * binary_entropy(0.08 / (1 - p_yes)))
    assert information_gain(np.array([0.8, 0.2]), np.array([0.9, 0.1])) == pytest.approx(
        expected)


def test_the_most_informative_question_is_chosen_and_folded_back() -> None:
    # "near you" leaves the kitchen 50/50 between the regions ahead and behind. The
    # best any yes/no question can do with noise ε is 1 - H(ε) bits; pointing at one of
    # them reaches it ("in front of me?" does not: its answer model is softer).
    model, view = kitchen_near_you()
    assert posterior(model, "kitchen", view) == pytest.approx([0.0, 0.5, 0.5])
    question = model.best_question(view, now=0.0)
    assert question is not None
    assert question.gain == pytest.approx(1 - binary_entropy(EPS))
    assert (question.relation, question.region) == (Relation.THERE, 1)
    assert question.text == "Is the room ahead of me the kitchen?"
    assert question.cost == 0.0
    model.answer(question.id, True, view)
    # P(yes | r) = 1 - ε for the region pointed at, ε for the other: (0, .95, .05).
    assert posterior(model, "kitchen", view) == pytest.approx([0.0, 1 - EPS, EPS])


def test_a_suggested_question_is_the_one_asked_next_and_changes_nothing() -> None:
    model, view = kitchen_near_you()
    suggested = model.suggested_question(view, now=100.0)
    assert suggested is not None
    with pytest.raises(QuestionError):  # suggesting is not asking: nothing to answer
        model.answer(suggested.id, True, view)
    assert model.suggested_question(view, now=100.0) == suggested
    asked = model.best_question(view, now=100.0)
    assert asked == suggested
    # asking did change the model: the same question from here is not asked again, and
    # the next one costs the recency and repeat penalties
    following = model.suggested_question(view, now=400.0)
    assert following is not None and following.text != asked.text
    assert following.id != asked.id
    assert following.cost > 0.0


def test_is_this_the_kitchen_when_the_robot_may_be_there() -> None:
    # "the kitchen is near the lounge", the lounge named in region 1 (between 0 and 2):
    # the kitchen is 50/50 the robot's own region or region 2, and "Is this the kitchen?"
    # is the first question reaching 1 - H(ε).
    positions = {0: (0.0, 0.0), 1: (4.0, 0.0), 2: (8.0, 0.0)}
    regions = tuple(RegionView(rid, xy, UNIFORM) for rid, xy in positions.items())
    model = LanguageModel(LABELS)
    model.describe("this is the lounge", MapView(regions, (4.0, 0.0, 0.0), 1))
    here = MapView(regions, (0.0, 0.0, 0.0), 0)
    model.describe("the kitchen is near the lounge", here)
    question = model.best_question(here, now=0.0)
    assert question is not None
    assert question.text == "Is this the kitchen?"
    assert question.gain == pytest.approx(1 - binary_entropy(EPS), abs=1e-3)
    model.answer(question.id, False, here)
    p = posterior(model, "kitchen", here)
    assert p[2] > 0.9 > p[0]


def test_costs_of_asking_soon_and_asking_again() -> None:
    model, view = kitchen_near_you()
    first = model.best_question(view, now=100.0)
    assert first is not None
    model.answer(first.id, True, view)
    # Right away the cost is recency 0.5 + repeat 0.1 bits: more than what is left to
    # learn about a (.95, .05) grounding, so the robot keeps quiet.
    assert model.best_question(view, now=100.0) is None
    later = model.best_question(view, now=400.0)
    assert later is not None
    assert later.cost == pytest.approx(COSTS.recency_cost * math.exp(-300 / COSTS.recency_time)
                                       + COSTS.repeat_cost)
    assert later.text != first.text  # the same question from the same place is not repeated


def test_entropy_drops_with_each_truthful_answer() -> None:
    # The office is region 3 (ahead, far); the robot hears "down the hall", then asks.
    positions = {0: (0.0, 0.0), 1: (4.0, 0.0), 2: (8.0, 1.0), 3: (12.0, -1.0),
                 4: (-6.0, 0.0), 5: (0.0, 6.0)}
    view = MapView(tuple(RegionView(rid, xy, UNIFORM) for rid, xy in positions.items()),
                   (0.0, 0.0, 0.0), 0)
    model = LanguageModel(LABELS)
    model.describe("the office is down the hall", view)
    entropies = [model.groundings(view)["#1"].entropy]
    for step in range(3):
        question = model.best_question(view, now=1000.0 * step)
        if question is None:  # what is left to learn is not worth the bother
            break
        truthful = question.region == 3 if question.relation is Relation.THERE else None
        assert truthful is not None, question.text
        model.answer(question.id, truthful, view)
        entropies.append(model.groundings(view)["#1"].entropy)
    assert len(entropies) >= 3  # at least two questions were worth asking
    assert all(after < before for before, after in zip(entropies, entropies[1:], strict=False))
    assert entropies[1] < 0.5 * entropies[0]
    assert entropies[-1] < 0.25 * entropies[0]
    assert max(model.groundings(view)["#1"].posterior.items(), key=lambda kv: kv[1])[0] == 3


def test_nothing_to_ask() -> None:
    model = LanguageModel(LABELS)
    view = corridor()
    assert model.best_question(view, now=0.0) is None
    model.describe("this is the office", view)  # certain: no question is worth asking
    assert model.best_question(view, now=0.0) is None


def test_answer_errors_change_nothing() -> None:
    model, view = kitchen_near_you()
    question = model.best_question(view, now=0.0)
    assert question is not None
    with pytest.raises(QuestionError, match="q99"):
        model.answer("q99", True, view)
    with pytest.raises(LanguageError, match="yes"):
        model.answer(question.id, "yes", view)  # type: ignore[arg-type]
    with pytest.raises(LanguageError, match="finite"):
        model.best_question(view, now=math.inf)
    assert posterior(model, "kitchen", view) == pytest.approx([0.0, 0.5, 0.5])
    model.answer(question.id, False, view)
    with pytest.raises(QuestionError):
        model.answer(question.id, False, view)


def test_a_nearly_certain_place_is_not_asked_about() -> None:
    # "the kitchen is near you" with the region ahead 3 m away and the one behind 10 m
    # away: P(ahead) = 1 / (1 + e^(-91/18)) ≈ 0.994, 0.055 bits of entropy. The best
    # question would teach about 0.04 bits: above the minimum score, under the minimum
    # gain, so it is not worth a person's time.
    positions = {0: (0.0, 0.0), 1: (3.0, 0.0), 2: (-10.0, 0.0)}
    view = MapView(tuple(RegionView(rid, xy, UNIFORM) for rid, xy in positions.items()),
                   (0.0, 0.0, 0.0), 0)
    model = LanguageModel(LABELS)
    model.describe("the kitchen is near you", view)
    assert posterior(model, "kitchen", view)[1] == pytest.approx(1 / (1 + math.exp(-91 / 18)))
    assert model.best_question(view, now=0.0) is None
    eager = LanguageModel(LABELS, costs=QuestionCosts(minimum_gain=0.0))
    eager.describe("the kitchen is near you", view)
    question = eager.best_question(view, now=0.0)
    assert question is not None
    assert COSTS.minimum_score < question.gain < COSTS.minimum_gain


def test_questions_are_phrased_as_a_person_asks_them() -> None:
    # Two rooms on the robot's left (3 m and 7 m), one behind, one ahead 0.2 m away (no
    # side to point at). The guide's "my office" is "your office" when the robot asks.
    positions = {0: (0.0, 0.0), 1: (0.0, 3.0), 2: (1.0, 7.0), 3: (-5.0, 0.0), 4: (0.2, 0.0)}
    two = {"Office": 0.5, "Hallway": 0.5}
    view = MapView(tuple(RegionView(rid, xy, two) for rid, xy in positions.items()),
                   (0.0, 0.0, 0.0), 0)
    labels = ("Office", "Hallway")
    lexicon = Lexicon(labels)
    office = Referent("my office", lexicon.read(Phrase(("my", "office"), 1, False)))
    named = [lexicon.read(Phrase(("Dr.", "Chen's", "lab"), 1, False))]
    texts = [probe.text(office) for probe in probes_for(office, view, named, labels)]
    assert texts == [
        "Is this your office?", "Is your office near here?", "Is your office ahead of me?",
        "Is your office behind me?", "Is your office on my left?",
        "Is your office on my right?",
        "Is the nearest room on my left your office?", "Is the second room on my left your office?",
        "Is the room behind me your office?",
        "Is your office near Dr. Chen's lab?", "Is your office near an office?",
        "Is your office near a hallway?",
    ]
