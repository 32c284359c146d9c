"""The map's regions: rooms left back into their corridor, merges on closure mass, and
region ids that are kept or say where they went."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.evidence import StopEvidence
from mapping.filter import FilterSettings
from mapping.label_prior import LabelPrior
from mapping.regions import (
    RegionChange,
    Regions,
    argues_against,
    can_be_one_area,
    decided,
)
from mapping.segmentation import Step
from mapping.sighting import Sighting
from mapping.simulation import simulate
from mapping.table_prior import table_prior
from mapping.topological_map import RegionGone, TopologicalMap

LABELS = ("Office", "Classroom", "Hallway", "Room")
PRIOR = LabelPrior(LABELS, table_prior)
HALLWAY = {"Sign": 1, "Extinguisher": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}


def regions_of(stops: list[dict[str, int]], positions: list[tuple[float, float]] | None = None,
               closures: dict[int, dict[int, float]] | None = None) -> Regions:
    """The regions of stops 10 m apart (or at ``positions``), with closure mass."""
    regions = Regions(PRIOR)
    for k, objects in enumerate(stops):
        x, y = positions[k] if positions else (10.0 * k, 0.0)
        regions.observe(StopEvidence.read(Sighting.of_counts(objects), PRIOR), (x, y, 0.0),
                        (closures or {}).get(k, {}))
    return regions


def test_a_room_is_left_back_into_its_corridor_region() -> None:
    regions = regions_of([HALLWAY, HALLWAY, OFFICE, OFFICE, HALLWAY, HALLWAY])
    assert regions.region == [0, 0, 1, 1, 0, 0]
    assert regions.nodes(0) == [0, 1, 4, 5] and regions.ids == [0, 1]
    assert LABELS[decided(regions.label_distribution(0))] == "Hallway"
    assert LABELS[decided(regions.label_distribution(1))] == "Office"


def test_the_stop_back_at_the_door_returns_to_the_corridor_by_its_place() -> None:
    """Leaving a room, a stop that sees only a door is at the place the room was entered
    from: odometry puts it there, and the corridor region takes it."""
    stops = [HALLWAY, {"Door": 1}, {"Door": 1, **OFFICE}, OFFICE, {"Door": 1}, HALLWAY]
    positions = [(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (3.0, 5.5), (3.1, 0.2), (6.0, 0.0)]
    regions = regions_of(stops, positions)
    assert regions.region[4] == regions.region[1] == regions.region[0]
    assert regions.region[2] == regions.region[3] != regions.region[0]


def test_a_fixed_stop_s_closures_merge_regions_of_one_kind_into_the_older() -> None:
    """An office, a corridor, the office again, then a corridor the path cannot tell is
    the first (region 2); a stop closed to both corridors merges them once it is fixed."""
    stops = [OFFICE, OFFICE, HALLWAY, HALLWAY, OFFICE, OFFICE, *[HALLWAY] * 6]
    regions = regions_of(stops, closures={8: {2: 1.0, 6: 1.0}})
    assert regions.region == [0, 0, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1]
    assert regions.moved == {2: (1,)}
    assert regions.changes == [RegionChange(12, 2, (1,), True)]
    assert regions.where(2) == (1,) and regions.where(1) == (1,)
    with pytest.raises(ValueError, match="no region 7"):
        regions.where(7)


def test_a_closure_does_not_merge_regions_of_different_kinds() -> None:
    stops = [*[HALLWAY] * 3, *[OFFICE] * 3, *[HALLWAY] * 4]
    # stop 5 (office) closed to stop 1 (corridor) with little mass: no pull, no merge
    regions = regions_of(stops, closures={5: {1: 0.6}})
    assert sorted(set(regions.region)) == [0, 1]
    assert regions.moved == {}


def test_window_ids_are_kept_and_dissolved_regions_say_where_they_went() -> None:
    """The bookkeeping of a revision, with the decoder's steps written by hand: a region
    the window made keeps its id when a revision keeps its first stop, and one whose
    stops all moved records where to."""
    regions = regions_of([HALLWAY, HALLWAY, HALLWAY])
    assert regions.region == [0, 0, 0]
    regions.observe(StopEvidence.read(Sighting.of_counts(OFFICE), PRIOR), (30.0, 0.0, 0.0), {})
    assert regions.region == [0, 0, 0, 1]
    window = regions._fixed
    # a revision that moves the office stop into a new region of the path (-1): it is
    # the region the stop was in, so the id stays
    regions._apply(window, [Step(0, (0,)), Step(0, (0,)), Step(-1, (0, -1))][-(4 - window):], 4)
    assert regions.region == [0, 0, 0, 1] and regions.changes == []
    # a revision that puts it back into the corridor: region 1 is gone, into region 0
    regions._apply(window, [Step(0, (0,))] * (4 - window), 5)
    assert regions.region == [0, 0, 0, 0]
    assert regions.moved == {1: (0,)} and regions.where(1) == (0,)
    assert regions.changes == [RegionChange(5, 1, (0,), True)]
    # the next new region gets a fresh id, never the gone one
    regions._apply(window, [*[Step(0, (0,))] * (3 - window), Step(-1, (0, -1))], 6)
    assert regions.region == [0, 0, 0, 2]
    assert regions.changes[-1] == RegionChange(6, 0, (2,), False)  # 0 kept its id, split


def test_on_a_tour_every_gone_region_answers_where_its_stops_are() -> None:
    tour = simulate("twin_corridors", 1)
    topological_map = TopologicalMap(tour.labels, table_prior, seed=0,
                                     settings=FilterSettings(particles=4))
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    current = {r.id for r in topological_map.regions()}
    changes = topological_map.region_changes()
    gone = {c.region for c in changes if c.gone}
    assert gone and not gone & current
    for region in gone:
        with pytest.raises(RegionGone) as raised:
            topological_map.region(region)
        assert raised.value.into and set(raised.value.into) <= current
    assert all(c.into and c.observations <= len(tour.frames) for c in changes)
    assert topological_map.region_changes(since=len(tour.frames)) == []


def test_one_area_tests_by_hand() -> None:
    hallway, office = np.array([0.05, 0.05, 0.9, 0.0]), np.array([0.8, 0.1, 0.05, 0.05])
    assert argues_against(office, hallway) and not can_be_one_area(office, hallway)
    assert can_be_one_area(np.full(4, 0.25), office)
    assert decided(np.array([0.5, 0.3, 0.1, 0.1])) is None
    assert decided(office) == 0


def test_a_doorway_place_goes_to_the_room_its_visits_argue_for() -> None:
    """An office and a classroom next to each other, no corridor between them: the
    classroom's first stop sees only a chair and a table (an office's objects too) and
    is read as the office going on; the way back out, the stop at that place sees the
    board. The place's stops go together into the classroom, where both visits fit
    (docs/design.md §6.7, "Places"), instead of the closure pulling the second visit
    into the office."""
    office = {"Chair": 1, "Table": 1, "Monitor": 1, "Cabinet": 1}
    stops = [{"Sign": 1}, {"Door": 1, "Extinguisher": 1},
             {"Door": 1, "Chair": 1, "Monitor": 1}, office, {"Cabinet": 1, "Table": 1},
             {"Chair": 1, "Table": 1}, {"Board": 1, "Chair": 2, "Table": 1},
             {"Board": 1, "Table": 2}, {"Board": 1, "Chair": 1}, {"Board": 1},
             {"Monitor": 1, "Table": 1}, {"Chair": 1, "Cabinet": 1}, {"Door": 1, "Monitor": 1},
             {"Door": 1, "Sign": 1}, {"Extinguisher": 1}]
    positions = [(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (3.0, 6.0), (3.0, 9.0), (3.0, 12.0),
                 (3.0, 15.0), (3.0, 18.0), (3.2, 15.1), (3.1, 12.1), (3.1, 9.1), (2.9, 6.1),
                 (3.0, 3.1), (3.1, 0.1), (6.0, 0.0)]
    closures = {8: {6: 1.0}, 9: {5: 1.0}, 10: {4: 1.0}, 11: {3: 1.0}, 12: {2: 1.0},
                13: {1: 1.0}}
    regions = regions_of(stops, positions, closures)
    assert regions.region == [0, 0, 1, 1, 1, 2, 2, 2, 2, 2, 1, 1, 1, 0, 0]
    assert [LABELS[decided(regions.label_distribution(r))] for r in (0, 1, 2)] == [
        "Hallway", "Office", "Classroom"]
    assert any(c.region == 1 and c.into == (2,) for c in regions.changes)
