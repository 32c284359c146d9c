"""Exclusive region labels (``credal.labels``) and the label intervals the maps use."""

from __future__ import annotations

import pytest

from credal.classify import classify, classify_concepts, with_query_concepts
from credal.labels import label_intervals, region_labels
from mapping.filter import FilterSettings
from mapping.metrics import score_tour
from mapping.simulator import LABELS, SimulationSettings, simulate_tour
from ontology import default_ontology, dumps, parse, parse_concept
from ontology.syntax import ConceptName
from tests.support.small_ontologies import NESTED

OFFICE_OBJECTS = {"Chair": 2, "Table": 1, "Monitor": 2, "Cabinet": 1, "Door": 1}


def test_bundled_ontology_labels_are_its_leaf_place_concepts() -> None:
    labels = region_labels(default_ontology())
    assert labels == {name: ConceptName(name) for name in ("Office", "Classroom", "Hallway")}
    assert tuple(labels) == LABELS  # the simulator's labels, in its order


def test_deeper_nesting_gives_only_the_leaves() -> None:
    assert list(region_labels(parse(NESTED))) == ["CornerOffice", "Hall"]


def test_another_root_gives_the_leaves_below_it() -> None:
    assert list(region_labels(parse(NESTED), "Room")) == ["CornerOffice"]


def test_label_intervals_equal_a_direct_classify_of_the_leaves() -> None:
    direct = classify(default_ontology(), OFFICE_OBJECTS).intervals
    labelled = label_intervals(default_ontology(), OFFICE_OBJECTS).intervals
    assert set(labelled) == set(LABELS)
    for leaf in LABELS:
        assert labelled[leaf] == pytest.approx(direct[leaf], abs=1e-12)


def test_the_l2u_residual_of_room_is_no_better_than_room_itself() -> None:
    # Why Room is no label: under L2U the residual's AND sees its parents as independent,
    # upper(Room ⊓ ¬Office ⊓ ¬Classroom) = upper(Room)·(1 - lower(Office))·(1 -
    # lower(Classroom)), and the lower bounds are 0, so an office's residual "Room"
    # interval beats its Office interval.
    text = dumps(default_ontology()) + (
        "\nconcept RoomOnly\nRoomOnly equiv Environment and Room and not Office "
        "and not Classroom\n")
    intervals = classify(parse(text), OFFICE_OBJECTS).intervals
    room, office, classroom = intervals["Room"], intervals["Office"], intervals["Classroom"]
    bound = room[1] * (1.0 - office[0]) * (1.0 - classroom[0])
    assert intervals["RoomOnly"][1] == pytest.approx(bound, abs=1e-9)
    assert intervals["RoomOnly"][1] > office[1]


def test_query_concepts_are_fresh_and_the_extension_is_cached() -> None:
    ontology = default_ontology()
    concepts = {"Room": parse_concept("Room and not Office")}
    first, fresh = with_query_concepts(ontology, concepts)
    again, _ = with_query_concepts(ontology, concepts)
    assert first is again and fresh["Room"] not in ontology.concepts
    result = classify_concepts(ontology, OFFICE_OBJECTS, {"r": concepts["Room"],
                                                          "o": ConceptName("Office")})
    plain = classify(ontology, OFFICE_OBJECTS).intervals
    assert result.intervals["o"] == plain["Office"]
    assert result.intervals["r"][1] <= plain["Room"][1] + 1e-12


def test_a_simulated_tour_labelled_through_the_label_prior() -> None:
    ontology = default_ontology()
    labels = tuple(region_labels(ontology))
    settings = SimulationSettings(width=12.0, height=6.0,
                                  rooms=("Office", "Classroom", "Office"))
    tour = simulate_tour(1, settings)

    def prior_of(objects):
        return label_intervals(ontology, objects).intervals

    score = score_tour(tour.frames, labels, prior_of, FilterSettings(particles=10), seed=2)
    assert score.label_accuracy > 0.85
