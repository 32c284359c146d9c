"""A small real map of the start of a simulated tour, for tests of what is measured on
maps (the hand-written interval table as prior: fast, no credal inference)."""

from __future__ import annotations

from mapping.filter import FilterSettings
from mapping.simulation import simulate
from mapping.simulator import Tour
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

TABLE_LABELS = ("Office", "Classroom", "Hallway", "Room")


def mapped_start(family: str, seed: int, stops: int) -> tuple[Tour, TopologicalMap]:
    """The first ``stops`` stops of the family's tour (as a tour) and a 4-particle map."""
    tour = simulate(family, seed)
    start = Tour(tour.labels, tour.places, tour.frames[:stops])
    topological_map = TopologicalMap(TABLE_LABELS, table_prior,
                                     settings=FilterSettings(particles=4))
    for frame in start.frames:
        topological_map.observe_frame(frame)
    return start, topological_map
