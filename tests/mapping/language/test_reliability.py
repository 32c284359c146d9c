"""Descriptions weighed against the map: speaker reliability (against an independent
numerical integral), the informed share, and a wrong description on real maps (the
hand-written interval table's and the bundled ontology's credal classifier's)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from credal.labels import label_intervals, region_labels
from mapping.filter import FilterSettings
from mapping.label_prior import Objects
from mapping.language import (
    LanguageError,
    LanguageModel,
    MapView,
    RegionView,
    ReliabilityPrior,
    fuse,
    view_of_map,
)
from mapping.language.reliability import informed_share, posterior_means
from mapping.topological_map import TopologicalMap
from ontology import default_ontology
from tests.support.simulated_maps import straight_walk

LABELS = ("Office", "Classroom", "Hallway", "Room")
HALLWAY = {"Sign": 1, "Extinguisher": 1, "Door": 1}
OFFICE = [{"Chair": 2, "Table": 1, "Monitor": 1}, {"Chair": 1, "Cabinet": 1, "Monitor": 1},
          {"Table": 1, "Chair": 2, "Cabinet": 1, "Monitor": 1},
          {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}]


def integrated_mean(agreements: list[float], prior: ReliabilityPrior, k: int) -> float:
    """E[ρ | reports] by adaptive quadrature of prior × Π (ρ a + (1 - ρ)/K)."""
    def density(rho: float) -> float:
        value = rho ** (prior.informed - 1) * (1 - rho) ** (prior.uninformed - 1)
        for a in agreements:
            value *= rho * a + (1 - rho) / k
        return value

    top = quad(lambda rho: rho * density(rho), 0, 1)[0]
    return top / quad(density, 0, 1)[0]


@pytest.mark.parametrize("prior", [ReliabilityPrior(), ReliabilityPrior(1.0, 1.0),
                                   ReliabilityPrior(0.5, 2.5)])
def test_reliability_posterior_means_match_an_integral(prior: ReliabilityPrior) -> None:
    agreements = [0.9, 0.8, 0.05, 0.25, 0.6]
    overall, others = posterior_means(agreements, 4, prior)
    assert overall == pytest.approx(integrated_mean(agreements, prior, 4), abs=1e-9)
    for i, value in enumerate(others):
        rest = agreements[:i] + agreements[i + 1:]
        assert value == pytest.approx(integrated_mean(rest, prior, 4), abs=1e-9)
    # reports about places the map knows nothing of (a = 1/K) teach nothing
    assert posterior_means([0.25, 0.25], 4, prior)[0] == pytest.approx(prior.mean)


def test_the_informed_share_by_hand() -> None:
    # P(informed | said X) = ρ p / (ρ p + (1 - ρ)/K); ρ = .75, K = 4
    p = np.array([0.25, 0.9, 0.05, 0.0])
    expected = [0.75, 0.75 * 0.9 / (0.75 * 0.9 + 0.0625), 0.75 * 0.05 / (0.75 * 0.05 + 0.0625),
                0.0]
    assert informed_share(0.75, p, 4) == pytest.approx(expected)


def walked(stops: list[dict[str, int]]) -> TopologicalMap:
    return straight_walk(LABELS, stops)


def label_of_last_region(topological_map: TopologicalMap) -> dict[str, float]:
    last = topological_map.node_count - 1
    return next(r.label_distribution for r in topological_map.regions() if last in r.nodes)


def test_one_wrong_description_does_not_flip_a_region_several_stops_support() -> None:
    # Four office stops, then "this is the classroom" said standing in the office.
    office = walked([HALLWAY, HALLWAY, *OFFICE])
    before = label_of_last_region(office)
    model = LanguageModel(LABELS)
    office.set_language_evidence(model.describe("this is the classroom", view_of_map(office)))
    after = label_of_last_region(office)
    assert max(before, key=before.__getitem__) == "Office"
    assert max(after, key=after.__getitem__) == "Office"
    assert after["Classroom"] > before["Classroom"]
    # The same words about a place whose objects say nothing yet do relabel it.
    unseen = two_rooms(0.25)
    fresh = LanguageModel(LABELS)
    labels = fuse(unseen, LABELS, fresh.describe("this is the classroom", unseen))[1]
    assert max(labels, key=labels.__getitem__) == "Classroom"
    # The contradicted description weighs less, and its speaker is trusted less.
    weight = max(e.weight for e in model.evidence if e.label == "Classroom")
    unopposed = max(e.weight for e in fresh.evidence if e.label == "Classroom")
    assert weight < 0.6 * unopposed
    assert model.speakers["guide"].reliability < ReliabilityPrior().mean
    assert fresh.speakers["guide"].reliability == pytest.approx(ReliabilityPrior().mean)


CLASSROOM = [{"Chair": 3, "Table": 1, "Board": 1, "Door": 1},
             {"Chair": 2, "Board": 1, "Door": 1, "Monitor": 1},
             {"Chair": 3, "Table": 1, "Board": 1, "Door": 1}, {"Chair": 2, "Table": 1, "Door": 1}]
"""A classroom's four stops (a twin-corridor tour's): a board at three, a monitor at one,
so the bundled ontology reads the room as a classroom only 0.56 to 0.44."""


def credal_walk(stops: list[dict[str, int]]) -> TopologicalMap:
    """A straight walk, 3 m a stop, labelled by the bundled ontology's credal classifier."""
    ontology = default_ontology()

    def prior_of(objects: Objects) -> dict[str, tuple[float, float]]:
        return dict(label_intervals(ontology, objects).intervals)

    topological_map = TopologicalMap(tuple(region_labels(ontology)), prior_of, seed=1,
                                     settings=FilterSettings(particles=3))
    for i, objects in enumerate(stops):
        topological_map.observe((3.0 * i, 0.0, 0.0), objects)
    return topological_map


def test_one_wrong_description_does_not_flip_a_room_four_stops_saw_on_a_credal_map() -> None:
    walk = credal_walk([HALLWAY, HALLWAY, *CLASSROOM])
    room = walk.region_of_pose(walk.node_count - 1)
    assert (room.nodes, room.views, room.label) == ((2, 3, 4, 5), 4, "Classroom")
    assert room.label_distribution["Classroom"] < 0.6  # equivocal objects
    view = view_of_map(walk)
    labels = tuple(region_labels(default_ontology()))
    evidence = LanguageModel(labels).describe("this is the office", view)
    walk.set_language_evidence(evidence)
    after = walk.region(room.id).label_distribution
    assert max(after, key=after.__getitem__) == "Classroom"
    assert after["Office"] > room.label_distribution["Office"]
    # The same report weighed as if no stop had seen into the room does flip it: what
    # keeps the label is the four views the report is pooled with.
    unpooled = MapView(tuple(replace(r, views=0) for r in view.regions), view.pose,
                       view.current_region)
    flipped = fuse(unpooled, labels, LanguageModel(labels).describe("this is the office",
                                                                    unpooled))[room.id]
    assert max(flipped, key=flipped.__getitem__) == "Office"


def test_one_description_decides_a_room_whose_stops_saw_nothing_on_a_credal_map() -> None:
    walk = credal_walk([HALLWAY, HALLWAY, {}, {}, {}])
    room = walk.region_of_pose(walk.node_count - 1)
    assert (room.views, room.label) == (0, "unknown")
    labels = tuple(region_labels(default_ontology()))
    walk.set_language_evidence(LanguageModel(labels).describe("this is the office",
                                                              view_of_map(walk)))
    assert walk.region(room.id).label == "Office"


def two_rooms(office_evidence: float) -> MapView:
    """Regions 1 and 2 side by side; region 1's objects say Office with ``office_evidence``,
    region 2 knows nothing."""
    rest = (1.0 - office_evidence) / 3
    office = {"Office": office_evidence, "Classroom": rest, "Hallway": rest, "Room": rest}
    uniform = dict.fromkeys(LABELS, 0.25)
    return MapView((RegionView(0, (0.0, 0.0), uniform), RegionView(1, (0.0, 4.0), office),
                    RegionView(2, (0.0, -4.0), uniform)), (0.0, 0.0, 0.0), 1)


def test_a_speaker_the_map_contradicts_weighs_less_everywhere() -> None:
    # Speaker "ann" names a well-seen office a classroom, twice over; "bo" says it is an
    # office. Each then names the unseen region 2: ann's word counts for less there.
    view, elsewhere = two_rooms(0.9), two_rooms(0.9)
    model = LanguageModel(LABELS)
    model.describe("this is the classroom", view, speaker="ann")
    model.describe("this is the lecture hall", view, speaker="ann")
    model.describe("this is the office", view, speaker="bo")
    there = MapView(elsewhere.regions, (0.0, -4.0, 0.0), 2)
    model.describe("this is the seminar room", there, speaker="ann")
    model.describe("this is the lab", there, speaker="bo")
    weights = {(e.region_id, e.label): e.weight for e in model.evidence}
    assert model.speakers["ann"].reliability < model.speakers["bo"].reliability
    assert weights[2, "Classroom"] < weights[2, "Office"]
    assert (model.speakers["ann"].reports, model.speakers["bo"].reports) == (3, 2)


@pytest.mark.parametrize("pseudo", [0.0, -1.0, 2000.0, float("nan")])
def test_a_reliability_prior_out_of_range_is_refused(pseudo: float) -> None:
    with pytest.raises(LanguageError, match="pseudo-reports"):
        ReliabilityPrior(pseudo, 1.0)
