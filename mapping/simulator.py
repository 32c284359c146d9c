"""A seeded simulated tour of a furnished floor, with ground truth, to test the map on.

A rectangular hallway ring with rooms (offices and classrooms) one or two stops deep off
it, lapped ``laps`` times. Per stop a ``Frame``: drifting odometry, the objects detected
(missed and spurious ones), relative measurements to earlier visits of the same place,
false matches to places of the same kind, and the truth. ``render_frame`` is the hook for
rendered images: it gets the place, the robot's true pose there and the objects seen.
The tour's model: docs/design.md §6.14.

The names (labels, the corridor's label, the objects) are settings: the defaults are the
bundled ontology's, with fixed room contents; ``mapping.simulation.ontology_furnishing``
makes the settings of any ontology, its places furnished from its own definitions.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import gtsam
import numpy as np

from mapping.errors import MapInputError
from mapping.frame import Frame, FrameTruth, Pose, RelativeMeasurement
from mapping.odometry import ODOMETRY_SIGMA_FLOOR, ODOMETRY_SIGMA_PER_METRE
from mapping.robot_motion import OdometryNoise, facing_poses, noisy_motion, pose_tuple

LABELS = ("Office", "Classroom", "Hallway")

FURNITURE: dict[str, dict[str, int]] = {
    "Office": {"Chair": 2, "Table": 1, "Monitor": 2, "Cabinet": 1, "Door": 1},
    "Classroom": {"Chair": 4, "Table": 2, "Board": 1, "Door": 1},
    "Room": {"Chair": 1, "Table": 1, "Door": 1},
}
HALLWAY_OBJECTS = ("Sign", "Extinguisher", "Switchbox")
ALL_CONCEPTS = ("Chair", "Table", "Monitor", "Cabinet", "Printer", "Door", "Sign",
                "Extinguisher", "Switchbox", "Board")

MEASUREMENT_SIGMAS: Pose = (0.1, 0.1, 0.05)

Furnisher = Callable[[str, np.random.Generator], dict[str, int]]
"""The contents of one place of a kind (its label): counts per object concept."""


@dataclass(frozen=True)
class Place:
    id: int
    region: int
    label: str
    position: tuple[float, float]
    objects: dict[str, int]


Renderer = Callable[[Place, Pose, dict[str, int]], bytes]
"""The camera: an encoded image of the place from the robot's true pose, given the
objects seen there."""


@dataclass(frozen=True)
class SimulationSettings:
    width: float = 15.0
    height: float = 9.0
    spacing: float = 3.0
    rooms: tuple[str, ...] = ("Office", "Classroom", "Office", "Classroom", "Office",
                              "Classroom")
    room_depth: float = 4.0
    laps: int = 2
    enter_rate: float = 0.7
    seen_rate: float = 0.8
    spurious_rate: float = 0.05
    match_rate: float = 0.8
    false_match_rate: float = 0.1
    odometry_sigma_floor: Pose = ODOMETRY_SIGMA_FLOOR
    odometry_sigma_per_metre: Pose = ODOMETRY_SIGMA_PER_METRE
    heading_drift_per_metre: float = 0.01
    #: The map's labels, the corridor's, and what furnishes a place (None: the bundled
    #: ontology's fixed contents, ``FURNITURE`` and ``HALLWAY_OBJECTS``).
    labels: tuple[str, ...] = LABELS
    corridor: str = "Hallway"
    furnisher: Furnisher | None = None
    #: The object put at a corridor stop a room opens off (None: none), and the objects
    #: a spurious detection is drawn from.
    door: str | None = "Door"
    spurious_objects: tuple[str, ...] = ALL_CONCEPTS

    def __post_init__(self) -> None:
        kinds = (*self.labels, *FURNITURE) if self.furnisher is None else self.labels
        unknown = [room for room in (*self.rooms, self.corridor) if room not in kinds]
        if unknown:
            raise MapInputError(f"rooms {unknown} are not kinds of place the simulator "
                                f"furnishes ({', '.join(dict.fromkeys(kinds))})")
        if not self.spurious_objects:
            raise MapInputError("spurious_objects is empty: name the objects a spurious "
                                "detection can be")

    def furnish(self, label: str, rng: np.random.Generator) -> dict[str, int]:
        """The contents of one place of kind ``label``."""
        if self.furnisher is not None:
            return self.furnisher(label, rng)
        if label == self.corridor:
            return {name: 1 for name in HALLWAY_OBJECTS if rng.random() < 0.5}
        return dict(FURNITURE[label])

    def odometry_noise(self) -> OdometryNoise:
        return OdometryNoise(self.odometry_sigma_floor, self.odometry_sigma_per_metre,
                             self.heading_drift_per_metre)


@dataclass(frozen=True)
class Tour:
    labels: tuple[str, ...]
    places: tuple[Place, ...]
    frames: tuple[Frame, ...]


def simulate_tour(
    seed: int,
    settings: SimulationSettings | None = None,
    render_frame: Renderer | None = None,
) -> Tour:
    """A whole tour (see the module docstring); the same seed gives the same tour."""
    settings = settings or SimulationSettings()
    rng = np.random.default_rng(seed)
    places = floor_plan(settings, rng)
    route = _route(places, settings, rng)
    frames = tuple(_frames(places, route, settings, rng, render_frame))
    return Tour(tuple(dict.fromkeys((*settings.labels, *settings.rooms))), places, frames)


def floor_plan(settings: SimulationSettings, rng: np.random.Generator) -> tuple[Place, ...]:
    """Corridor ring stops (region 0) then room stops (regions 1..), rooms on ring stops;
    a room's stops hold the same things."""
    ring = _ring_positions(settings.width, settings.height, settings.spacing)
    hosts = np.sort(rng.choice(len(ring), size=len(settings.rooms), replace=False))
    places: list[Place] = []
    for i, position in enumerate(ring):
        objects = settings.furnish(settings.corridor, rng)
        if i in hosts and settings.door is not None:
            objects[settings.door] = 1
        places.append(Place(i, 0, settings.corridor, position, objects))
    centre = np.array([settings.width / 2, settings.height / 2])
    for k, (host, label) in enumerate(zip(hosts, settings.rooms, strict=True)):
        outward = np.asarray(ring[host]) - centre
        outward /= np.linalg.norm(outward)
        depth_stops = 1 + int(rng.random() < 0.5)
        contents = settings.furnish(label, rng)
        for d in range(depth_stops):
            position = np.asarray(ring[host]) + outward * settings.room_depth * (1 + 0.5 * d)
            places.append(Place(len(places), k + 1, label, (float(position[0]),
                                float(position[1])), dict(contents)))
    return tuple(places)


def _ring_positions(width: float, height: float, spacing: float) -> list[tuple[float, float]]:
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height), (0.0, 0.0)]
    positions: list[tuple[float, float]] = []
    for (x0, y0), (x1, y1) in zip(corners, corners[1:], strict=False):
        steps = max(1, round(np.hypot(x1 - x0, y1 - y0) / spacing))
        positions += [(x0 + (x1 - x0) * s / steps, y0 + (y1 - y0) * s / steps)
                      for s in range(steps)]
    return positions


def _route(
    places: tuple[Place, ...], settings: SimulationSettings, rng: np.random.Generator
) -> list[int]:
    ring = [p for p in places if p.region == 0]
    rooms_at: dict[int, list[int]] = {}
    for place in places[len(ring):]:
        host = min(ring, key=lambda h: np.hypot(h.position[0] - place.position[0],
                                                h.position[1] - place.position[1]))
        rooms_at.setdefault(host.id, []).append(place.id)
    route: list[int] = []
    for _ in range(settings.laps):
        for hallway in ring:
            route.append(hallway.id)
            inside = rooms_at.get(hallway.id, [])
            if inside and rng.random() < settings.enter_rate:
                route += inside + inside[-2::-1] + [hallway.id]
    route.append(ring[0].id)
    return route


def _frames(
    places: tuple[Place, ...], route: list[int], settings: SimulationSettings,
    rng: np.random.Generator, render_frame: Renderer | None,
) -> Iterator[Frame]:
    true_poses = facing_poses([places[i].position for i in route])
    odometry = true_poses[0]
    noise = settings.odometry_noise()
    visits: dict[int, list[int]] = {}
    for t, place_id in enumerate(route):
        place = places[place_id]
        if t > 0:
            odometry = odometry.compose(noisy_motion(true_poses[t - 1].between(true_poses[t]),
                                                     noise, rng))
        objects = _detect(place.objects, settings, rng)
        relative = _matches(t, place, true_poses, visits, places, route, settings, rng)
        visits.setdefault(place_id, []).append(t)
        true_pose = pose_tuple(true_poses[t])
        truth = FrameTruth(place.region, place.label, place.id, true_pose)
        image = render_frame(place, true_pose, objects) if render_frame else None
        yield Frame(t, float(t), pose_tuple(odometry), objects, relative, image, truth)


def _detect(
    objects: dict[str, int], settings: SimulationSettings, rng: np.random.Generator
) -> dict[str, int]:
    seen = {name: int(rng.binomial(count, settings.seen_rate)) for name, count in objects.items()}
    if rng.random() < settings.spurious_rate:
        name = str(rng.choice(settings.spurious_objects))
        seen[name] = seen.get(name, 0) + 1
    return {name: count for name, count in seen.items() if count > 0}


def _matches(
    t: int, place: Place, true_poses: list[gtsam.Pose2], visits: dict[int, list[int]],
    places: tuple[Place, ...], route: list[int], settings: SimulationSettings,
    rng: np.random.Generator,
) -> tuple[RelativeMeasurement, ...]:
    found = []
    earlier_visits = [s for s in visits.get(place.id, []) if t - s >= 2]
    for earlier in earlier_visits:
        if earlier == earlier_visits[-1] or rng.random() < settings.match_rate:
            relative = true_poses[earlier].between(true_poses[t])
            noise = gtsam.Pose2(*rng.normal(0.0, MEASUREMENT_SIGMAS))
            found.append(RelativeMeasurement(earlier, pose_tuple(relative.compose(noise)),
                                             MEASUREMENT_SIGMAS))
    look_alikes = [s for s in range(t - 1)
                   if places[route[s]].label == place.label and route[s] != place.id]
    if look_alikes and rng.random() < settings.false_match_rate:
        wrong = int(rng.choice(look_alikes))
        fake = (float(rng.normal(0, 0.5)), float(rng.normal(0, 0.5)), float(rng.normal(0, 0.3)))
        found.append(RelativeMeasurement(wrong, fake, MEASUREMENT_SIGMAS))
    return tuple(sorted(found, key=lambda m: m.target))
