"""The families of buildings: each its own floor plan and walk, drawn per seed.

``twin_corridors``, ``long_corridor``, ``identical_offices``, ``lobby_wings``,
``suites_open_plan``, ``atrium_ring`` and ``branch_halls``; sizes, room kinds and depths,
which rooms are entered and the walk's direction come from the seed, so two seeds of a
family are two buildings of one kind. ``HELD_OUT_FAMILIES`` are kept out of all tuning:
report them apart. Each family: docs/region-test-ground.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mapping.simulation.floorplan import (
    CORRIDOR_SPACING,
    ROOM_ENTRY,
    ROOM_SPACING,
    FloorPlan,
    Point,
)
from mapping.simulation.furnishing import furnish
from mapping.simulation.sensing import SensingModel

ENTER_RATE = 0.6
"""Probability that the robot enters a room it passes."""
ROOM_MIX = {"Office": 0.6, "Classroom": 0.4}
CLASSROOM_MIX = {"Office": 0.35, "Classroom": 0.65}
"""The room kinds of ``branch_halls``: a teaching wing, so the labels' base rates differ
from the other families'."""

Builder = Callable[[FloorPlan], list[int]]
"""Builds a family's plan into the given ``FloorPlan`` and returns its route (place ids)."""


@dataclass(frozen=True)
class Family:
    name: str
    build: Builder
    sensing: SensingModel = field(default_factory=SensingModel)


def _line(start: Point, step: Point, count: int) -> list[Point]:
    return [(start[0] + step[0] * k, start[1] + step[1] * k) for k in range(count)]


def _out_and_back(corridor: list[int]) -> list[int]:
    return corridor + corridor[-2::-1]


def twin_corridors(plan: FloorPlan) -> list[int]:
    rng = plan.rng
    n = int(rng.integers(6, 9))
    length, width = CORRIDOR_SPACING * (n - 1), 20.0
    south = plan.corridor(_line((0.0, 0.0), (CORRIDOR_SPACING, 0.0), n))
    east = plan.corridor(_line((length, 4.0), (0.0, 4.0), 4))
    north = plan.corridor(_line((length, width), (-CORRIDOR_SPACING, 0.0), n))
    west = plan.corridor(_line((0.0, width - 4.0), (0.0, -4.0), 4))
    for corridor, outward in ((south, (0.0, -1.0)), (north, (0.0, 1.0))):
        plan.rooms_along(corridor[1:-1], outward, 0.6, ROOM_MIX)
        plan.rooms_along(corridor[1:-1], (-outward[0], -outward[1]), 0.5, ROOM_MIX)
    ring = south + east + north + west
    second_lap = ring[1:] if rng.random() < 0.5 else ring[:0:-1]
    return plan.route([*ring, ring[0], *second_lap, ring[0]], ENTER_RATE)


def long_corridor(plan: FloorPlan) -> list[int]:
    n = int(plan.rng.integers(14, 19))
    corridor = plan.corridor(_line((0.0, 0.0), (CORRIDOR_SPACING, 0.0), n))
    plan.rooms_along(corridor[1:], (0.0, 1.0), 0.5, ROOM_MIX)
    plan.rooms_along(corridor[1:], (0.0, -1.0), 0.4, ROOM_MIX)
    return plan.route(_out_and_back(corridor), ENTER_RATE)


def identical_offices(plan: FloorPlan) -> list[int]:
    rng = plan.rng
    n = int(rng.integers(9, 13))
    corridor = plan.corridor(_line((0.0, 0.0), (CORRIDOR_SPACING, 0.0), n))
    furniture = furnish(plan.table["Office"], rng)
    depth = int(rng.integers(1, 3))
    for host in corridor[1:]:
        if rng.random() < 0.8:
            plan.room("Office", host, (0.0, 1.0), depth, furniture)
    back_and_out = _out_and_back(corridor) + corridor[1:]
    return plan.route(back_and_out, ENTER_RATE)


def lobby_wings(plan: FloorPlan) -> list[int]:
    rng = plan.rng
    s = CORRIDOR_SPACING
    lobby = plan.corridor([(0.0, 0.0), (s, 0.0), (s, s), (0.0, s)])
    east = plan.corridor(_line((2 * s, 0.0), (s, 0.0), int(rng.integers(4, 7))))
    up = int(rng.integers(3, 5))
    north = plan.corridor(_line((0.0, 2 * s), (0.0, s), up))
    turn = plan.corridor(_line((s, (up + 1) * s), (s, 0.0), int(rng.integers(3, 6))))
    west = plan.corridor(_line((-s, 0.0), (-s, 0.0), int(rng.integers(2, 5))))
    plan.rooms_along(east, (0.0, -1.0), 0.6, ROOM_MIX)
    plan.rooms_along(east, (0.0, 1.0), 0.5, ROOM_MIX)
    plan.rooms_along(north, (-1.0, 0.0), 0.6, ROOM_MIX)
    plan.rooms_along(turn, (0.0, 1.0), 0.6, ROOM_MIX)
    plan.rooms_along(west, (0.0, -1.0), 0.6, ROOM_MIX)
    plan.rooms_along(west, (0.0, 1.0), 0.4, ROOM_MIX)
    # wings by the lobby cell they leave from: east from cell 1, north from 3, west from 0
    wings = [(1, east), (3, north + turn), (0, west)]
    order = [int(i) for i in rng.permutation(len(wings))]
    order.append(order[int(rng.integers(len(order)))] if len(order) > 1 else order[0])
    path, cell = [lobby[0]], 0
    for i in order:
        root, wing = wings[i]
        path += [lobby[c] for c in _around(cell, root, len(lobby))]
        path += [*wing, *wing[-2::-1], lobby[root]]
        cell = root
    return plan.route(path, ENTER_RATE)


def _around(start: int, end: int, size: int) -> list[int]:
    """Cells after ``start`` up to ``end`` on the shorter way round a ring of ``size``."""
    forward = (end - start) % size
    step = 1 if forward <= size - forward else -1
    cells, cell = [], start
    while cell != end:
        cell = (cell + step) % size
        cells.append(cell)
    return cells


def suites_open_plan(plan: FloorPlan) -> list[int]:
    rng = plan.rng
    n = int(rng.integers(8, 12))
    corridor = plan.corridor(_line((0.0, 0.0), (CORRIDOR_SPACING, 0.0), n))
    area_host = int(rng.integers(2, n - 3))
    plan.open_area("Office", corridor[area_host], (0.0, -1.0), rows=2, columns=3)
    kinds = ("Classroom", "Office") if rng.random() < 0.5 else ("Office", "Classroom")
    for k, host in enumerate(corridor[1:]):
        if rng.random() >= 0.85:
            continue
        label = kinds[k % 2]
        room = plan.room(label, host, (0.0, 1.0))
        if room is not None and rng.random() < 0.4:
            inner = kinds[(k + 1) % 2]
            plan.room(inner, room.walk[-1], (0.0, 1.0), int(rng.integers(1, 3)))
    return plan.route(_out_and_back(corridor), ENTER_RATE)


def atrium_ring(plan: FloorPlan) -> list[int]:
    """A square ring corridor around an open atrium (an office or a classroom, 3 or 4
    rows of 2 stops) with a door from the south side and one from the north, rooms outside the
    ring; one lap, then back the other way to the north door. The atrium is one region
    that a second visit may enter from its far end."""
    rng = plan.rng
    rows = int(rng.integers(3, 5))
    side = 2 * ROOM_ENTRY + ROOM_SPACING * (rows - 1)
    n = int(side // RING_SPACING) + 1
    step = side / (n - 1)
    south = plan.corridor(_line((0.0, 0.0), (step, 0.0), n))
    east = plan.corridor(_line((side, step), (0.0, step), n - 2))
    north = plan.corridor(_line((side, side), (-step, 0.0), n))
    west = plan.corridor(_line((0.0, side - step), (0.0, -step), n - 2))
    ring = south + east + north + west
    door_x = float(plan.positions[south[n // 2]][0])
    north_door = min(north, key=lambda p: abs(float(plan.positions[p][0]) - door_x))
    label = "Classroom" if rng.random() < 0.5 else "Office"
    atrium = plan.open_area(label, south[n // 2], (0.0, 1.0), rows=rows, columns=2)
    if atrium is not None:
        plan.second_door(atrium, north_door)
    for corridor, outward in ((south, (0.0, -1.0)), (east, (1.0, 0.0)),
                              (north, (0.0, 1.0)), (west, (-1.0, 0.0))):
        plan.rooms_along(corridor[1:-1] if len(corridor) == n else corridor, outward, 0.5,
                         ROOM_MIX)
    back = ring[:ring.index(north_door) - 1:-1]
    return plan.route([*ring, ring[0], *back], ENTER_RATE)


RING_SPACING = 2.6
"""Metres between the ring's places at the least: across the ring the atrium's rows, 3 m
from each door's side, set the ring's size, and its places are spread evenly."""


def branch_halls(plan: FloorPlan) -> list[int]:
    """A spine corridor with dead-end branch corridors going north, rooms on both sides
    of the branches, one at their ends (a corridor place shows one or two objects, so a
    place has two doors at the most) and along the spine; the spine walked out, each branch in
    and back on the way, and the spine back. Junctions are passed from three
    directions, and most rooms are classrooms."""
    rng = plan.rng
    s = CORRIDOR_SPACING
    n = int(rng.integers(7, 10))
    spine = plan.corridor(_line((0.0, 0.0), (s, 0.0), n))
    roots = sorted(int(r) for r in rng.choice(np.arange(1, n - 1, 2), size=2, replace=False))
    branches = {spine[root]: plan.corridor(_line((s * root, s), (0.0, s),
                                                 int(rng.integers(2, 5))))
                for root in roots}
    for branch in branches.values():
        plan.rooms_along(branch[:-1], (1.0, 0.0), 0.5, CLASSROOM_MIX)
        plan.rooms_along(branch[:-1], (-1.0, 0.0), 0.5, CLASSROOM_MIX)
        plan.rooms_along(branch[-1:], (0.0, 1.0), 0.8, CLASSROOM_MIX)
    plan.rooms_along(spine[1:], (0.0, -1.0), 0.5, CLASSROOM_MIX)
    plan.rooms_along(spine[1:], (0.0, 1.0), 0.3, CLASSROOM_MIX)
    path: list[int] = []
    for place in spine:
        path.append(place)
        branch = branches.get(place, [])
        path += [*branch, *branch[-2::-1], place] if branch else []
    return plan.route([*path, *spine[-2::-1]], ENTER_RATE)


FAMILIES: dict[str, Family] = {
    "twin_corridors": Family("twin_corridors", twin_corridors),
    "long_corridor": Family("long_corridor", long_corridor, SensingModel(
        heading_drift=2 * SensingModel().heading_drift)),
    "identical_offices": Family("identical_offices", identical_offices),
    "lobby_wings": Family("lobby_wings", lobby_wings),
    "suites_open_plan": Family("suites_open_plan", suites_open_plan),
    "atrium_ring": Family("atrium_ring", atrium_ring),
    "branch_halls": Family("branch_halls", branch_halls),
}
HELD_OUT_FAMILIES = ("suites_open_plan", "atrium_ring", "branch_halls")
"""Families no setting was chosen on: report them apart. ``atrium_ring`` and
``branch_halls`` were written after the map's settings were chosen."""
