"""A map follows from its observations and its seed alone: what the process ran before
(other maps, the shared classifier's caches, gtsam) does not change it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import pytest

from credal.labels import label_intervals, region_labels
from mapping.filter import FilterSettings
from mapping.sighting import Objects
from mapping.simulation import FAMILIES, simulate
from mapping.topological_map import TopologicalMap
from ontology import default_ontology

SETTINGS = FilterSettings(particles=10)


def _mapped(family: str, seed: int, filter_seed: int) -> bytes:
    """The snapshot (particles, weights, generator, regions, the prior's answers) of the
    tour mapped with the bundled ontology's classifier, every revisit measured."""
    ontology = default_ontology()

    def prior_of(objects: Objects) -> Mapping[str, tuple[float, float]]:
        return label_intervals(ontology, objects).intervals

    tour = simulate(family, seed, replace(FAMILIES[family].sensing, match_rate=1.0))
    topological_map = TopologicalMap(tuple(region_labels(ontology)), prior_of,
                                     seed=filter_seed, settings=SETTINGS)
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    assert topological_map.loop_closures()  # the tour closes loops: there is chance in it
    return topological_map.snapshot()


@pytest.mark.slow
def test_a_tour_maps_the_same_after_other_tours_in_the_process() -> None:
    """On this tour the chance draws decide the result (another filter seed gives
    another map), so state leaking from map to map would show."""
    first = _mapped("long_corridor", 1002, 3)
    assert _mapped("long_corridor", 1002, 4) != first
    _mapped("twin_corridors", 1000, 3)
    _mapped("identical_offices", 0, 7)
    assert _mapped("long_corridor", 1002, 3) == first
