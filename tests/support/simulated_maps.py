"""Small real maps, the hand-written interval table as prior (fast, no credal inference):
the start of a simulated tour, for tests of what is measured on maps, and a straight
walk, for tests of what language does to regions."""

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


def straight_walk(labels: tuple[str, ...], stops: list[dict[str, int]]) -> TopologicalMap:
    """A straight walk, 3 m a stop, no loop closures: every particle has the same regions."""
    topological_map = TopologicalMap(labels, table_prior, seed=1,
                                     settings=FilterSettings(particles=3))
    for i, objects in enumerate(stops):
        topological_map.observe((3.0 * i, 0.0, 0.0), objects)
    return topological_map
