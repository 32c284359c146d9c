"""Classifying places of the bundled ontology (credal.classify), and its API contract.

Office ⊑ Room by definition, so Room's bounds always dominate Office's: "Office comes
first" is read among the most specific place concepts (Office, Classroom, Hallway).
"""

from __future__ import annotations

import pytest

from credal.classify import (
    Classification,
    Classifier,
    UnknownObjectError,
    classifier,
    classify,
)
from credal.grounding import GroundingOptions
from credal.objects import ObjectEvidence
from ontology import default_ontology, parse
from ontology.text import dumps
from tests.support.small_ontologies import LAMP

OFFICE = {"Chair": 3, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1}
HALLWAY = {"Door": 2, "Sign": 2, "Extinguisher": 1, "Switchbox": 1}
CLASSROOM = {"Chair": 3, "Table": 1, "Door": 1, "Board": 1}
SPECIFIC = ("Office", "Classroom", "Hallway")


def upper(objects, concept: str) -> float:
    return classify(default_ontology(), objects).intervals[concept][1]


def leading(result: Classification, among=SPECIFIC) -> str:
    return max(among, key=lambda concept: result.intervals[concept][1])


def test_office_objects_make_office_the_leading_place():
    result = classify(default_ontology(), OFFICE)
    assert leading(result) == "Office"
    assert result.intervals["Office"][1] > 0.4  # well above the no-object prior
    assert result.intervals["Room"][1] >= result.intervals["Office"][1]  # Office ⊑ Room


def test_hallway_objects_make_hallway_the_leading_place_overall():
    result = classify(default_ontology(), HALLWAY)
    assert leading(result, among=("Room", *SPECIFIC)) == "Hallway"
    assert result.intervals["Hallway"][1] > 0.7


def test_a_board_in_a_hallway_changes_little():
    before = classify(default_ontology(), HALLWAY).intervals
    after = classify(default_ontology(), {**HALLWAY, "Board": 1}).intervals
    assert leading(classify(default_ontology(), {**HALLWAY, "Board": 1})) == "Hallway"
    for concept in before:
        assert after[concept] == pytest.approx(before[concept], abs=0.05), concept


# (label, place it argues against, objects where that place is plausible)
AGAINST = [
    *[(label, "Hallway", HALLWAY) for label in ("Table", "Chair", "Cabinet", "Monitor",
                                                "Printer")],  # ¬∃contains.InteriorObject
    *[(label, place, OFFICE) for label in ("Sign", "Extinguisher", "Switchbox")
      for place in ("Room", "Office")],  # ¬∃contains.ExteriorObject
    *[(label, "Classroom", CLASSROOM) for label in ("Sign", "Extinguisher", "Switchbox",
                                                    "Cabinet", "Monitor", "Printer")],
]


@pytest.mark.parametrize(("label", "place", "base"), AGAINST)
def test_each_object_lowers_the_places_it_argues_against(label, place, base):
    more = {**base, label: base.get(label, 0) + 1}
    assert upper(more, place) < upper(base, place) - 0.05


@pytest.mark.parametrize(
    ("one", "other"),
    [
        ({"Chair": 2, "Cabinet": 1}, {"Chair": 2, "Monitor": 1}),
        ({**OFFICE, "Cabinet": 2, "Monitor": 1}, {**OFFICE, "Cabinet": 1, "Monitor": 2}),
        ({"Cabinet": 1, "Sign": 1}, {"Monitor": 1, "Sign": 1}),
    ],
)
def test_swapping_cabinet_and_monitor_changes_nothing(one, other):
    """Their axioms are identical, so the results are equal (up to the rounding of sums
    taken in another order: classes are ordered by label)."""
    first, second = classify(default_ontology(), one), classify(default_ontology(), other)
    assert first.intervals.keys() == second.intervals.keys()
    for concept, bounds in first.intervals.items():
        assert bounds == pytest.approx(second.intervals[concept], rel=1e-12, abs=1e-15)


def test_counts_and_detection_records_are_the_same_input():
    counts = classify(default_ontology(), {"Chair": 2, "Door": 1})
    records = classify(
        default_ontology(),
        [ObjectEvidence("Door"), ObjectEvidence("Chair"), ObjectEvidence("Chair")],
    )
    assert counts == records
    assert classify(default_ontology(), {"Door": 1, "Chair": 2}) == counts


def test_result_reports_engine_convergence_and_json():
    result = classify(default_ontology(), OFFICE)
    assert result.engine == "l2u" and result.converged and result.sweeps >= 1
    assert result.change < 1e-9
    document = result.to_json()
    assert list(document) == ["Environment", "Room", "Office", "Classroom", "Hallway"]
    assert document["Office"] == {
        "lower": result.intervals["Office"][0],
        "upper": result.intervals["Office"][1],
    }
    assert document["Environment"] == {"lower": 1.0, "upper": 1.0}  # observed: x is a place
    for bounds in document.values():
        assert 0 <= bounds["lower"] <= bounds["upper"] <= 1


def test_unknown_object_concept_is_a_specific_error():
    with pytest.raises(UnknownObjectError, match="'Sofa'.*Chair"):
        classify(default_ontology(), {"Chair": 1, "Sofa": 1})


def test_unknown_engine_is_refused():
    with pytest.raises(ValueError, match="unknown engine 'magic'"):
        classify(default_ontology(), OFFICE, engine="magic")


def test_exact_engine_on_a_small_ontology():
    lamp = parse(LAMP)
    exact = classify(lamp, {"Lamp": 2}, engine="exact")
    l2u = classify(lamp, {"Lamp": 2})
    assert exact.engine == "exact" and l2u.engine == "l2u"
    closed = (1 - (1 - 0.1 * 0.4 * 0.2) * 0.9**2, 1 - (1 - 0.5 * 0.7 * 0.9) * 0.5**2)
    assert exact.intervals["Bright"] == pytest.approx(closed, abs=1e-12)
    assert l2u.intervals["Bright"] == pytest.approx(closed, abs=1e-12)  # a polytree


def test_classifier_is_shared_per_ontology_meaning_and_results_are_copies():
    same = parse(dumps(default_ontology()))
    assert classifier(same, GroundingOptions()) is classifier(default_ontology(),
                                                              GroundingOptions())
    first = classify(default_ontology(), OFFICE)
    first.intervals["Office"] = (0.0, 0.0)
    assert classify(default_ontology(), OFFICE).intervals["Office"] != (0.0, 0.0)


def test_remembered_results_equal_computed_ones():
    remembering = Classifier(default_ontology())
    forgetful = Classifier(default_ontology(), remembered=0)
    for objects in (OFFICE, HALLWAY, OFFICE, {**OFFICE, "Chair": 40}):
        assert remembering.classify(objects) == forgetful.classify(objects)


def test_observing_contains_makes_contradicted_places_impossible():
    """With contains(x, o) observed, a surely contained Monitor (an OfficeObject) rules out
    Classroom and a surely contained Chair (an InteriorObject) rules out Hallway."""
    seen_inside = classify(default_ontology(), OFFICE, GroundingOptions(observe_contains=True))
    assert seen_inside.intervals["Classroom"] == (0.0, 0.0)
    assert seen_inside.intervals["Hallway"] == (0.0, 0.0)
    assert seen_inside.intervals["Office"][1] > 0.9 > classify(
        default_ontology(), OFFICE
    ).intervals["Office"][1]
