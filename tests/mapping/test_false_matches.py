"""False matches inside a drifted gate: the test ground of a target the filter does not
meet yet, no falsely joined pair whatever the filter seed (docs/design.md §6.3, §6.5;
the measurements: docs/benchmarks.md, "regions").

Two tours. Each has a test that its false match is what it is said to be (inside the
gate, taken by some particles) and a strict xfail test of the target: once a change
meets it, the xfail test passes, pytest reports that as a failure, and the marker goes.
"""

from __future__ import annotations

import math
from dataclasses import replace

import gtsam
import pytest

from mapping.filter import FilterSettings
from mapping.frame import Pose, RelativeMeasurement
from mapping.region_metrics import score_regions
from mapping.simulation import FAMILIES, simulate
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap
from tests.support.simulated_maps import TABLE_LABELS

FILTER_SEEDS = range(5)
SETTINGS = FilterSettings(particles=20)
SIGMAS = (0.1, 0.1, 0.05)
Place = tuple[str, int]


def twin_corridors() -> list[tuple[Pose, Place]]:
    """Corridor A walked east (13 stops 3 m apart), corridor B 5 m north of it walked
    west, a room off B's seventh stop entered and left, then A again: (true pose, place)
    per stop. Odometry is exact; the filter's marginals still grow to metres."""
    stops: list[tuple[Pose, Place]] = [((3.0 * i, 0.0, 0.0), ("A", i)) for i in range(13)]
    stops.append(((39.0, 2.5, math.pi / 2), ("turn", 0)))
    for i in range(13):
        stops.append(((36.0 - 3.0 * i, 5.0, math.pi), ("B", i)))
        if i == 6:
            stops.append(((18.0, 8.0, math.pi / 2), ("room", 0)))
            stops.append(((18.0, 5.2, -math.pi / 2), ("B", 6)))
    stops.append(((-3.0, 2.5, -math.pi / 2), ("turn", 1)))
    stops += [((3.0 * i, 0.1, 0.0), ("A", i)) for i in range(13)]
    return stops


TWIN = 6
"""Stop A6, across the corridors from B6."""
FALSE_MATCH = 20
"""Stop B6's first visit: a matcher reports it at A6, facing the other way (a scan
matcher's answer for a place seen from the other side)."""


def mapped_twin_corridors(seed: int) -> tuple[TopologicalMap, float]:
    """The map of ``twin_corridors()``, every revisit measured, and the closure mass the
    false match got in its step."""
    stops = twin_corridors()
    assert stops[TWIN][1] == ("A", 6) and stops[FALSE_MATCH][1] == ("B", 6)
    topological_map = TopologicalMap(TABLE_LABELS, table_prior, seed=seed, settings=SETTINGS)
    taken = 0.0
    for k, (pose, place) in enumerate(stops):
        measurements = [_measured(stops[j][0], pose, j) for j in range(k - 1)
                        if stops[j][1] == place]
        if k == FALSE_MATCH:
            measurements.append(RelativeMeasurement(TWIN, (0.3, -0.2, math.pi - 0.1), SIGMAS))
        objects = {"Chair": 2, "Monitor": 1} if place[0] == "room" else {"Sign": 1}
        info = topological_map.observe(pose, objects, measurements)
        if k == FALSE_MATCH:
            taken = info.closure_probability.get(TWIN, 0.0)
    return topological_map, taken


def _measured(old: Pose, new: Pose, target: int) -> RelativeMeasurement:
    relative = gtsam.Pose2(*old).between(gtsam.Pose2(*new))
    return RelativeMeasurement(target, (relative.x(), relative.y(), relative.theta()),
                               SIGMAS)


def false_mass(topological_map: TopologicalMap) -> float:
    """The weight of the particles that joined stops of different places."""
    places = [place for _, place in twin_corridors()]
    weights = topological_map.weights
    return float(sum(w for particle, w in zip(topological_map.particles, weights, strict=True)
                     if any(places[a] != places[b] for a, b in particle.loop_closures)))


def test_the_false_match_is_inside_the_drifted_gate() -> None:
    _, taken = mapped_twin_corridors(0)
    assert taken > 0.5


@pytest.mark.xfail(strict=True, reason="not met: the false match takes 0.38-1.00 of the "
                   "mass at the end (docs/benchmarks.md, regions, 2026-12-22)")
def test_no_filter_seed_keeps_mass_on_the_false_match() -> None:
    masses = [false_mass(mapped_twin_corridors(seed)[0]) for seed in FILTER_SEEDS]
    assert max(masses) < 0.05, masses


def twin_corridors_17() -> TopologicalMap:
    """The test ground's ``twin_corridors`` tour of seed 17 (no seed of the regions
    benchmark), every revisit measured: stop 49, a first visit, has a false match to stop
    9 of the twin corridor, 9 m from the prediction, inside the gate after a lap."""
    return simulate("twin_corridors", 17,
                    replace(FAMILIES["twin_corridors"].sensing, match_rate=1.0))


@pytest.mark.slow
def test_the_generated_false_match_is_inside_the_drifted_gate() -> None:
    tour = twin_corridors_17()
    assert tour.frames[49].truth.place != tour.frames[9].truth.place
    assert 9 in [m.target for m in tour.frames[49].relative]
    topological_map = TopologicalMap(TABLE_LABELS, table_prior, seed=0, settings=SETTINGS)
    for frame in tour.frames[:50]:
        info = topological_map.observe_frame(frame)
    assert info.closure_probability.get(9, 0.0) > 0.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="not met: 8 falsely joined pairs at filter seed 0 "
                   "(docs/benchmarks.md, regions, 2026-12-22)")
def test_no_filter_seed_joins_different_places_on_the_generated_tour() -> None:
    tour = twin_corridors_17()
    false_pairs = []
    for seed in FILTER_SEEDS:
        topological_map = TopologicalMap(TABLE_LABELS, table_prior, seed=seed,
                                         settings=SETTINGS)
        for frame in tour.frames:
            topological_map.observe_frame(frame)
        pairs = score_regions(topological_map, tour.frames).pairs
        false_pairs.append(pairs.joined - pairs.correct)
    assert false_pairs == [0] * len(FILTER_SEEDS)
