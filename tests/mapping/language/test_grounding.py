"""Grounding math against hand-worked posteriors, re-grounding, relation frames, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.language import (
    DESCRIPTION_WEIGHT,
    DescriptionError,
    LabelEvidence,
    LanguageModel,
    MapView,
    NoiseModel,
    RegionView,
    Relation,
    RelationParameters,
    ReliabilityPrior,
    ViewError,
    fuse,
)
from mapping.language.relations import landmark_relative, robot_relative
from ontology.errors import InternalError

LABELS = ("Office", "Classroom", "Hallway", "Room")
UNIFORM = {label: 0.25 for label in LABELS}
SLIP = NoiseModel().egocentric_slip
RANGE = RelationParameters().range_sigma
INFORMED = ReliabilityPrior().mean
"""A first report, about regions whose objects say nothing (uniform), is informed with
the prior's mean probability: P(informed | said X) = ρ (1/K) / (ρ/K + (1 - ρ)/K) = ρ."""
WEIGHT = DESCRIPTION_WEIGHT * INFORMED


def view(positions: dict[int, tuple[float, float]], current: int = 0,
         pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
         distributions: dict[int, dict[str, float]] | None = None,
         headings: dict[int, float] | None = None) -> MapView:
    distributions, headings = distributions or {}, headings or {}
    return MapView(tuple(RegionView(rid, xy, distributions.get(rid, UNIFORM),
                                    heading=headings.get(rid))
                         for rid, xy in positions.items()), pose, current)


def posterior(model: LanguageModel, key: str, on: MapView) -> list[float]:
    grounding = model.groundings(on)[key].posterior
    assert grounding is not None
    return [grounding[rid] for rid in on.ids]


CROSS = {0: (0.0, 0.0), 1: (4.0, 0.0), 2: (0.0, 4.0), 3: (-4.0, 0.0)}


def test_in_front_of_you_by_hand() -> None:
    # Robot at the origin facing +x; regions ahead, to the left, behind, all 4 m away.
    # A = exp(κ(cos Δ - 1)) · exp(-d²/2σ_range²) with κ = 2: the range term is common,
    # so π ∝ (0 [own region], 1, e^-2, e^-4).
    model = LanguageModel(LABELS)
    evidence = model.describe("the office is in front of you", view(CROSS))
    z = 1 + math.exp(-2) + math.exp(-4)
    expected = [0.0, 1 / z, math.exp(-2) / z, math.exp(-4) / z]
    assert posterior(model, "#1", view(CROSS)) == pytest.approx(expected, abs=1e-12)
    assert [(e.region_id, e.label) for e in evidence] == [(1, "Office"), (2, "Office"),
                                                          (3, "Office")]
    assert [e.weight for e in evidence] == pytest.approx(
        [WEIGHT * p for p in expected[1:]], abs=1e-12)


def test_near_a_labelled_landmark_by_hand() -> None:
    # The landmark "the office" is any region, weighted by P(Office | region):
    # π_L = (0, .6, .2, .2). "the kitchen is near the office": A(f) = Σ_{l≠f} π_L(l)
    # exp(-d_fl² / 18) (σ_near = 3); the kitchen is a name, so no label evidence.
    positions = {0: (0.0, 0.0), 1: (3.0, 0.0), 2: (0.0, 6.0), 3: (10.0, 0.0)}
    office = {1: 0.6, 2: 0.2, 3: 0.2}
    distributions = {rid: {"Office": p, "Hallway": 1 - p} for rid, p in office.items()}
    distributions[0] = {"Hallway": 1.0}
    layout = view(positions, distributions=distributions)
    model = LanguageModel(LABELS)
    assert model.describe("the kitchen is near the office", layout) == []

    def g(squared: float) -> float:
        return math.exp(-squared / 18)

    a = [0.6 * g(9) + 0.2 * g(36) + 0.2 * g(100),
         0.2 * g(45) + 0.2 * g(49),
         0.6 * g(45) + 0.2 * g(136),
         0.6 * g(49) + 0.2 * g(136)]
    assert posterior(model, "kitchen", layout) == pytest.approx([v / sum(a) for v in a],
                                                                abs=1e-12)


def test_egocentric_label_and_name() -> None:
    three = view({0: (0.0, 0.0), 1: (5.0, 0.0), 2: (0.0, 5.0)}, current=1, pose=(5, 0, 0))
    model = LanguageModel(LABELS)
    z = 1 + 2 * SLIP
    evidence = model.describe("this is the corridor", three)
    assert [(e.region_id, e.label) for e in evidence] == [(0, "Hallway"), (1, "Hallway"),
                                                          (2, "Hallway")]
    assert [e.weight for e in evidence] == pytest.approx([WEIGHT * SLIP / z, WEIGHT / z,
                                                          WEIGHT * SLIP / z])
    # A place of no label (a kitchen, under these labels) is a name and adds no evidence.
    assert model.describe("we are in the kitchen", three) == evidence
    assert posterior(model, "kitchen", three) == pytest.approx([SLIP / z, 1 / z, SLIP / z])
    # The head noun carries the label and the name: "Jun's lab" is an Office.
    office = {(e.region_id, e.label): e.weight for e in model.describe("this is Jun's lab",
                                                                        three)}
    assert office[1, "Office"] == pytest.approx(WEIGHT / z)
    assert model.groundings(three)["jun's lab"].label == "Office"


def test_named_landmark_by_hand() -> None:
    # "this is the kitchen" in region 1, then "the lounge is near the kitchen":
    # π_kitchen = (δ, 1, δ)/(1+2δ); A(f) = Σ_{l≠f} π_kitchen(l) exp(-d_fl²/18).
    positions = {0: (0.0, 0.0), 1: (3.0, 0.0), 2: (9.0, 0.0)}
    model = LanguageModel(LABELS)
    model.describe("this is the kitchen", view(positions, current=1, pose=(3, 0, 0)))
    later = view(positions, current=0)
    model.describe("the lounge is near the kitchen", later)
    k = [SLIP, 1.0, SLIP]

    def g(d: float) -> float:
        return math.exp(-d * d / 18)

    a = [k[1] * g(3) + k[2] * g(9), k[0] * g(3) + k[2] * g(6), k[0] * g(9) + k[1] * g(6)]
    assert posterior(model, "lounge", later) == pytest.approx([v / sum(a) for v in a])


def test_an_unknown_landmark_waits_until_it_is_named() -> None:
    positions = {0: (0.0, 0.0), 1: (3.0, 0.0), 2: (20.0, 0.0)}
    model = LanguageModel(LABELS)
    hallway = view(positions)
    assert model.describe("Ana's office is near the cafeteria", hallway) == []
    assert model.groundings(hallway)["ana's office"].posterior is None
    model.describe("this is the cafeteria", view(positions, current=2, pose=(20, 0, 0)))
    office = {e.region_id: e.weight for e in model.reground(hallway) if e.label == "Office"}
    assert max(office, key=office.__getitem__) != 2  # near the cafeteria, not in it
    assert sum(office.values()) == pytest.approx(WEIGHT)


def test_reground_follows_the_map() -> None:
    model = LanguageModel(LABELS)
    model.describe("the office is in front of you", view(CROSS))
    before = posterior(model, "#1", view(CROSS))
    # A loop closure translates the whole map: the robot's pose moves with its region,
    # so nothing changes.
    shifted = {rid: (x + 10.0, y - 3.0) for rid, (x, y) in CROSS.items()}
    assert posterior(model, "#1", view(shifted, pose=(10.0, -3.0, 0.0))) == pytest.approx(before)
    # A loop closure moves region 3 from behind the robot to ahead, 8 m away:
    # A(3) = exp(-64/2σ²) against exp(-16/2σ²) for region 1.
    moved = dict(CROSS) | {3: (8.0, 0.0)}
    range_term = [math.exp(-d * d / (2 * RANGE**2)) for d in (4.0, 4.0, 8.0)]
    a = [range_term[0], math.exp(-2) * range_term[1], range_term[2]]
    evidence = model.reground(view(moved))
    assert posterior(model, "#1", view(moved)) == pytest.approx([0.0] + [v / sum(a) for v in a])
    assert evidence == model.evidence
    assert sum(e.weight for e in evidence) == pytest.approx(WEIGHT)


def test_a_merged_region_hands_its_namings_to_the_nearest_region() -> None:
    model = LanguageModel(LABELS)
    model.describe("this is the office", view({0: (0.0, 0.0), 5: (6.0, 0.0)}, current=5,
                                              pose=(6.0, 0.0, 0.0)))
    merged = view({0: (0.0, 0.0), 4: (5.5, 0.5)})
    strongest = max(model.reground(merged), key=lambda e: e.weight)
    assert (strongest.region_id, strongest.label) == (4, "Office")


def test_relation_frames() -> None:
    params = RelationParameters()
    positions = np.array([[0.0, 4.0], [0.0, -4.0], [-4.0, 0.0], [4.0, 0.0]])
    range_term = math.exp(-16 / (2 * params.range_sigma**2))
    facing_up = (0.0, 0.0, math.pi / 2)  # heading +y: left is -x, right is +x
    for relation, index in ((Relation.FRONT, 0), (Relation.BEHIND, 1), (Relation.LEFT, 2),
                            (Relation.RIGHT, 3)):
        values = robot_relative(relation, facing_up, positions, params)
        assert values[index] == pytest.approx(range_term)
        assert max(values) == values[index]
    # Landmark seen from the robot: robot at the origin, landmark 5 m along +x.
    pair = np.array([[5.0, 0.0], [3.0, 0.0], [7.0, 0.0], [5.0, 2.0], [5.0, -2.0]])
    term = math.exp(-4 / (2 * params.range_sigma**2))
    for relation, figure in ((Relation.FRONT, 1), (Relation.BEHIND, 2), (Relation.LEFT, 3),
                             (Relation.RIGHT, 4)):
        matrix = landmark_relative(relation, (0.0, 0.0, 2.0), pair, params)
        assert matrix[figure, 0] == pytest.approx(term)
        assert np.all(np.diag(matrix) == 0.0)
    down = robot_relative(Relation.DOWN, (0.0, 0.0, 0.0), np.array([[1.0, 0.0], [6.0, 0.0]]),
                          params)
    assert down == pytest.approx([1 - math.exp(-1 / 18), 1 - math.exp(-36 / 18)])


def test_no_region_fits_means_ungrounded() -> None:
    alone = view({0: (0.0, 0.0)})
    model = LanguageModel(LABELS)
    assert model.describe("the office is behind you", alone) == []
    assert model.groundings(alone)["#1"].posterior is None


def test_bad_input_changes_nothing() -> None:
    model = LanguageModel(LABELS)
    model.describe("the office is in front of you", view(CROSS))
    evidence, groundings = list(model.evidence), model.groundings(view(CROSS))
    with pytest.raises(DescriptionError) as caught:
        model.describe("the kitchen is near the kitchen", view(CROSS))
    assert caught.value.column == len("the kitchen is near ") + 1
    with pytest.raises(DescriptionError):
        model.describe("the kitchen is under the stairs", view(CROSS))
    with pytest.raises(ViewError, match="labels"):
        model.describe("this is the office", view(CROSS, distributions={1: {"Kitchen": 1.0}}))
    assert model.evidence == evidence
    assert model.groundings(view(CROSS)) == groundings


@pytest.mark.parametrize(("build", "message"), [
    (lambda: MapView((RegionView(0, (0, 0), UNIFORM), RegionView(0, (1, 0), UNIFORM)),
                     (0, 0, 0), 0), "distinct"),
    (lambda: MapView((RegionView(0, (0, 0), UNIFORM),), (0, 0, 0), 3), "current region 3"),
    (lambda: MapView((RegionView(0, (math.nan, 0), UNIFORM),), (0, 0, 0), 0), "region 0"),
    (lambda: MapView((RegionView(0, (0, 0), {"Office": -1.0}),), (0, 0, 0), 0), "region 0"),
    (lambda: MapView((RegionView(0, (0, 0), UNIFORM),), (0, 0), 0), "pose"),
])
def test_view_errors(build, message: str) -> None:
    with pytest.raises(ViewError, match=message):
        build()


def test_fuse_adds_pseudo_counts() -> None:
    layout = view({0: (0.0, 0.0), 1: (4.0, 0.0)})
    model = LanguageModel(LABELS)
    fused = fuse(layout, LABELS, model.describe("the office is ahead of you", layout))
    # Region 1 holds all of it: α = 2 · 0.25 per label + the weight for Office.
    assert fused[1]["Office"] == pytest.approx((0.5 + WEIGHT) / (2 + WEIGHT))
    assert fused[0] == pytest.approx(UNIFORM)
    stray = [LabelEvidence(7, "Office", 1.0)]
    with pytest.raises(ViewError, match="region 7|not in the view"):
        fuse(layout, LABELS, stray)


coordinate = st.floats(-20, 20, allow_nan=False)
SENTENCES = ["the office is in front of you", "the office is to your left",
             "the office is behind me", "the office is down the hall",
             "the office is near the classroom", "the office is right of the classroom",
             "the office is far from the classroom"]


@settings(max_examples=40, deadline=None)
@given(points=st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=6,
                       unique=True),
       heading=st.floats(-math.pi, math.pi), turn=st.floats(-math.pi, math.pi),
       shift=st.tuples(coordinate, coordinate), sentence=st.sampled_from(SENTENCES),
       classroom=st.floats(0.05, 0.95))
def test_groundings_do_not_depend_on_the_map_frame(points, heading, turn, shift, sentence,
                                                    classroom) -> None:
    # Every relation is relative to the robot or to a landmark seen from it, and anchors
    # keep the robot's pose in its region's frame: a description re-grounded after a loop
    # closure turns and shifts the whole map (region headings included) does not move,
    # and is grounded as if it had been said on the turned map. Without region headings
    # only the shift is carried over. A grounded description of an Office gives region j
    # the weight times π_j times P(informed | said Office of j), ρ p / (ρ p + (1 - ρ)/K),
    # with ρ the prior mean (the speaker said nothing else).
    distributions = {rid: {"Classroom": classroom if rid % 2 else 1 - classroom,
                           "Office": 0.5} for rid in range(len(points))}
    c, s = math.cos(turn), math.sin(turn)

    def turned(x: float, y: float) -> tuple[float, float]:
        return (c * x - s * y + shift[0], s * x + c * y + shift[1])

    def copy(transform, turn_by: float, with_headings: bool = True) -> MapView:
        headings = {rid: 0.7 * rid + turn_by for rid in range(len(points))}
        return view({rid: transform(*xy) for rid, xy in enumerate(points)},
                    pose=(*transform(*points[0]), heading + turn_by),
                    distributions=distributions,
                    headings=headings if with_headings else None)

    original = copy(lambda x, y: (x, y), 0.0)
    model, on_turned = LanguageModel(LABELS), LanguageModel(LABELS)
    evidence = model.describe(sentence, original)
    on_turned.describe(sentence, copy(turned, turn))
    grounding = model.groundings(original)["#1"].posterior
    regrounded = [model.groundings(copy(turned, turn))["#1"].posterior,
                  on_turned.groundings(copy(turned, turn))["#1"].posterior]
    shifted = model.groundings(copy(lambda x, y: (x + shift[0], y + shift[1]), 0.0,
                                    with_headings=False))["#1"].posterior
    if grounding is None:
        assert evidence == []
        assert regrounded == [None, None]
        assert shifted is None
        return
    p = original.distributions(LABELS)[:, 0]
    informed = INFORMED * p / (INFORMED * p + (1 - INFORMED) / len(LABELS))
    expected = {rid: DESCRIPTION_WEIGHT * grounding[rid] * informed[k]
                for k, rid in enumerate(original.ids) if grounding[rid] > 0}
    assert {e.region_id: e.weight for e in evidence} == pytest.approx(expected)
    for other in [*regrounded, shifted]:
        assert other == pytest.approx(grounding, abs=1e-9)


def gaussian(d: float, sigma: float) -> float:
    return math.exp(-d * d / (2 * sigma * sigma))


def test_new_relations_by_hand() -> None:
    p = RelationParameters()
    east = (0.0, 0.0, 0.0)  # robot at the origin facing +x, along the hall
    rooms = np.array([[4.0, 3.0], [8.0, 3.0], [4.0, -3.0], [-4.0, 3.0], [12.0, 0.0]])
    # next to (robot): 1 within a door's spacing, then a Gaussian beyond it
    d = np.hypot(rooms[:, 0], rooms[:, 1])
    nxt = robot_relative(Relation.NEXT, east, rooms, p)
    assert nxt == pytest.approx([gaussian(max(v - p.next_distance, 0), p.next_sigma)
                                 for v in d])
    # two doors down: 2 × 4 m along the heading, lateral offset within σ_lateral
    doors = robot_relative(Relation.DOORS, east, rooms, p, count=2)
    expected = [gaussian(x - 8.0, 2.0) * gaussian(y, p.lateral_sigma) if x > 0 else 0.0
                for x, y in rooms]
    assert doors == pytest.approx(expected)
    assert int(np.argmax(doors)) == 1
    # at the end of the hall: far along the heading
    end = robot_relative(Relation.END, east, rooms, p)
    assert int(np.argmax(end)) == 4
    # across from region 0 (4, 3): the room mirrored across the robot's line, (4, -3)
    across = landmark_relative(Relation.ACROSS, east, rooms, p)
    assert across[2, 0] == pytest.approx(1.0)
    assert across[1, 0] == pytest.approx(gaussian(math.hypot(4.0, 6.0), p.across_sigma))
    # past region 0: farther along the heading than it
    past = landmark_relative(Relation.PAST, east, rooms, p)
    assert past[1, 0] == pytest.approx(gaussian(4.0, p.past_sigma))
    assert past[3, 0] == pytest.approx(math.exp(-2 * p.kappa) * gaussian(8.0, p.past_sigma))
    # around the corner: about 8 m away
    corner = robot_relative(Relation.CORNER, east, rooms, p)
    assert corner == pytest.approx([gaussian(v - p.corner_distance, p.corner_sigma)
                                    for v in d])
    with pytest.raises(InternalError, match="needs a landmark"):
        robot_relative(Relation.IN, east, rooms, p)


def test_between_two_landmarks_by_hand() -> None:
    # "the office is between the kitchen and the lab", the kitchen named in region 1,
    # the lab in region 3; region 2 is at their midpoint.
    positions = {0: (0.0, -6.0), 1: (-4.0, 0.0), 2: (0.0, 0.0), 3: (4.0, 0.0), 4: (0.0, 6.0)}
    model = LanguageModel(LABELS)
    model.describe("this is the kitchen", view(positions, current=1, pose=(-4.0, 0.0, 0.0)))
    model.describe("this is the library", view(positions, current=3, pose=(4.0, 0.0, 0.0)))
    here = view(positions, current=0, pose=(0.0, -6.0, 0.0))
    model.describe("the office is between the kitchen and the library", here)
    k = [SLIP, 1.0, SLIP, SLIP, SLIP]
    lab = [SLIP, SLIP, SLIP, 1.0, SLIP]
    xy = np.array(list(positions.values()))
    fit = np.zeros(5)
    for a in range(5):
        for b in range(5):
            if a == b:
                continue
            sigma = max(np.hypot(*(xy[a] - xy[b])) / 2, RelationParameters().in_sigma)
            for f in range(5):
                if f not in (a, b):
                    fit[f] += k[a] * lab[b] * gaussian(np.hypot(*(xy[f] - (xy[a] + xy[b]) / 2)),
                                                       sigma)
    assert posterior(model, "#3", here) == pytest.approx(list(fit / fit.sum()))
    assert int(np.argmax(posterior(model, "#3", here))) == 2
