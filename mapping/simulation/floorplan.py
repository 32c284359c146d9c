"""A floor plan under construction: corridor places, rooms off them, and walks through it.

Places are where the robot stops (``mapping.simulator.Place``). All corridors form one
region (Hallway); each room is a region of its own, entered through a door from a host
place and one to three stops deep; an open-plan area is one region of several places.
A room's furniture is drawn once and each instance is in view from each of its places
with probability ``view_rate``; places stay ``MIN_SEPARATION`` apart. Why:
docs/region-test-ground.md, "Buildings" and "Furnishing".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mapping.simulation.furnishing import FurnishingTable, furnish, keep_at_most
from mapping.simulator import Place

HALLWAY = "Hallway"
HALLWAY_REGION = 0
CORRIDOR_SPACING = 3.0
ROOM_ENTRY = 3.0
"""Metres from the host place to a room's first place."""
ROOM_SPACING = 2.5
"""Metres between consecutive places of a room."""
MIN_SEPARATION = 2.4
DEPTHS = (1, 2, 3)
DEPTH_PROBABILITIES = (0.45, 0.35, 0.2)

Point = tuple[float, float]


@dataclass(frozen=True)
class Room:
    """A room (or open-plan area) and the order the robot walks its places in."""

    region: int
    label: str
    walk: tuple[int, ...]


class FloorPlan:
    """Places and rooms of one building, built by the family generators."""

    def __init__(self, table: FurnishingTable, rng: np.random.Generator,
                 view_rate: float = 0.7) -> None:
        self.table = table
        self.rng = rng
        self.view_rate = view_rate
        self.positions: list[np.ndarray] = []
        self.regions: list[int] = []
        self.labels: list[str] = []
        self.objects: list[dict[str, int]] = []
        self.rooms_at: dict[int, list[Room]] = {}
        self.rooms: list[Room] = []

    # -- building ------------------------------------------------------------------------
    def corridor(self, points: Sequence[Point]) -> list[int]:
        """Hallway places at ``points``, each furnished from the table's Hallway row."""
        return [self._add(point, HALLWAY_REGION, HALLWAY,
                          furnish(self.table[HALLWAY], self.rng)) for point in points]

    def room(self, label: str, host: int, direction: Point, depth: int | None = None,
             furniture: Mapping[str, int] | None = None) -> Room | None:
        """A room through a door at ``host``, its places going ``direction`` from it;
        ``depth`` stops deep (None: drawn), ``furniture`` given or drawn. Shallower (or
        None) where it would come too close to existing places."""
        depth = depth or int(self.rng.choice(DEPTHS, p=DEPTH_PROBABILITIES))
        unit = _unit(direction)
        start = self.positions[host]
        points = [start + unit * (ROOM_ENTRY + ROOM_SPACING * k) for k in range(depth)]
        while points and not self._clear(points):
            points.pop()
        if not points:
            return None
        furniture = dict(furniture) if furniture is not None else furnish(self.table[label],
                                                                          self.rng)
        views = self._views({**furniture, "Door": 1}, len(points), door_at=0)
        region = self._new_region()
        walk = tuple(self._add(p, region, label, v) for p, v in zip(points, views, strict=True))
        self._add_door(host)
        return self._attach(host, Room(region, label, walk))

    def open_area(self, label: str, host: int, direction: Point, rows: int,
                  columns: int) -> Room | None:
        """An open-plan area: ``rows`` deep along ``direction``, ``columns`` wide (to the
        left of ``direction``), walked row by row in a serpentine from the door."""
        unit = _unit(direction)
        across = np.array([-unit[1], unit[0]])
        start = self.positions[host]
        cells = [(r, c if r % 2 == 0 else columns - 1 - c)
                 for r in range(rows) for c in range(columns)]
        points = [start + unit * (ROOM_ENTRY + ROOM_SPACING * r) + across * (ROOM_SPACING * c)
                  for r, c in cells]
        if not self._clear(points):
            return None
        region = self._new_region()
        walk = []
        for k, point in enumerate(points):
            contents = furnish(self.table[label], self.rng)
            if k == 0:
                contents["Door"] = 1
            walk.append(self._add(point, region, label, contents))
        self._add_door(host)
        return self._attach(host, Room(region, label, tuple(walk)))

    def second_door(self, room: Room, host: int) -> Room:
        """A second door into ``room`` from ``host``, next to the room's last place: the
        same region walked the other way from there (its last place sees the door)."""
        far = room.walk[-1]
        self.objects[far] = {**self.objects[far], "Door": self.objects[far].get("Door", 0) + 1}
        self._add_door(host)
        entrance = Room(room.region, room.label, room.walk[::-1])
        self.rooms_at.setdefault(host, []).append(entrance)
        return entrance

    def rooms_along(self, corridor: Sequence[int], direction: Point, rate: float,
                    labels: Mapping[str, float]) -> list[Room]:
        """A room at each place of ``corridor`` with probability ``rate``, its label drawn
        with the weights ``labels``."""
        names, weights = list(labels), np.array(list(labels.values()), dtype=float)
        made = []
        for host in corridor:
            if self.rng.random() < rate:
                label = str(self.rng.choice(names, p=weights / weights.sum()))
                room = self.room(label, host, direction)
                if room is not None:
                    made.append(room)
        return made

    # -- walking -------------------------------------------------------------------------
    def route(self, path: Sequence[int], enter_rate: float) -> list[int]:
        """The stops of walking ``path``: at each place, each room opening there is
        entered with probability ``enter_rate``, walked in and back out the same way to
        the place (rooms inside rooms alike)."""
        stops: list[int] = []
        for place in path:
            stops.append(place)
            for room in self.rooms_at.get(place, ()):
                if self.rng.random() < enter_rate:
                    stops += self.route(room.walk, enter_rate)
                    stops += [*room.walk[-2::-1], place]
        return stops

    def places(self) -> tuple[Place, ...]:
        return tuple(Place(i, self.regions[i], self.labels[i],
                           (float(p[0]), float(p[1])), dict(self.objects[i]))
                     for i, p in enumerate(self.positions))

    # -- internals -----------------------------------------------------------------------
    def _add(self, point: Point | np.ndarray, region: int, label: str,
             objects: dict[str, int]) -> int:
        self.positions.append(np.asarray(point, dtype=float))
        self.regions.append(region)
        self.labels.append(label)
        self.objects.append(objects)
        return len(self.positions) - 1

    def _clear(self, points: Sequence[np.ndarray]) -> bool:
        if not self.positions:
            return True
        existing = np.array(self.positions)
        return all(np.min(np.linalg.norm(existing - p, axis=1)) >= MIN_SEPARATION
                   for p in points)

    def _new_region(self) -> int:
        return 1 + len(self.rooms)

    def _attach(self, host: int, room: Room) -> Room:
        self.rooms.append(room)
        self.rooms_at.setdefault(host, []).append(room)
        return room

    def _add_door(self, host: int) -> None:
        """The host sees the new room's door; a corridor place keeps to its one or two
        objects (doors first)."""
        doors = self.objects[host].get("Door", 0) + 1
        others = {c: n for c, n in self.objects[host].items() if c != "Door"}
        limit = self.table[HALLWAY].at_most if self.labels[host] == HALLWAY else None
        if limit is not None:
            others = keep_at_most(others, max(limit - doors, 0), self.rng)
        self.objects[host] = {**others, "Door": doors}

    def _views(self, furniture: Mapping[str, int], places: int, door_at: int
               ) -> list[dict[str, int]]:
        """Per place, the instances of ``furniture`` in view from it (module docstring)."""
        views: list[dict[str, int]] = [{} for _ in range(places)]
        for concept, count in furniture.items():
            for _ in range(count):
                seen = self.rng.random(places) < self.view_rate
                if concept == "Door":
                    seen[door_at] = True
                elif not seen.any():
                    seen[self.rng.integers(places)] = True
                for k in np.flatnonzero(seen):
                    views[k][concept] = views[k].get(concept, 0) + 1
        return views


def _unit(direction: Point) -> np.ndarray:
    vector = np.asarray(direction, dtype=float)
    return vector / np.linalg.norm(vector)
