"""What the robot senses along a route: ``Frame`` records with ground truth.

Per stop (``SensingModel``): the true pose (the place jittered, facing the way it came),
drifting odometry (the ring simulator's noise model), the objects in view detected or
missed, blind stops and spurious objects, relative-pose measurements to earlier stops of
the same place and false matches to look-alikes, and the truth. The rates:
docs/region-test-ground.md, "Sensing".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gtsam
import numpy as np

from mapping.errors import MapInputError
from mapping.frame import Frame, FrameTruth, Pose, RelativeMeasurement
from mapping.robot_motion import OdometryNoise, facing_poses, noisy_motion, pose_tuple
from mapping.simulator import MEASUREMENT_SIGMAS, Place, SimulationSettings

ODOMETRY_DEFAULTS = SimulationSettings()


@dataclass(frozen=True)
class SensingModel:
    """Detection, matching and odometry noise (module docstring)."""

    detection_rate: float = 0.75
    spurious_rate: float = 0.05
    blind_rate: float = 0.04
    match_radius: float = 1.5
    match_rate: float = 0.6
    false_match_rate: float = 0.05
    stop_jitter: float = 0.3
    heading_drift: float = ODOMETRY_DEFAULTS.heading_drift_per_metre
    odometry_sigma_floor: Pose = ODOMETRY_DEFAULTS.odometry_sigma_floor
    odometry_sigma_per_metre: Pose = ODOMETRY_DEFAULTS.odometry_sigma_per_metre

    def __post_init__(self) -> None:
        for name in ("detection_rate", "spurious_rate", "blind_rate", "match_rate",
                     "false_match_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise MapInputError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.match_radius < 0 or self.stop_jitter < 0:
            raise MapInputError("match_radius and stop_jitter must not be negative")

    def odometry(self) -> OdometryNoise:
        return OdometryNoise(self.odometry_sigma_floor, self.odometry_sigma_per_metre,
                             self.heading_drift)


def sense(places: Sequence[Place], route: Sequence[int], model: SensingModel,
          concepts: Sequence[str], rng: np.random.Generator) -> tuple[Frame, ...]:
    """The frames of walking ``route`` (place ids); spurious objects are drawn from
    ``concepts``."""
    for t in range(1, len(route)):
        if route[t] == route[t - 1]:
            raise MapInputError(f"route stops at place {route[t]} twice in a row (stop {t})")
    points = [np.add(places[p].position, rng.normal(0.0, model.stop_jitter, 2)) for p in route]
    true_poses = facing_poses([(float(x), float(y)) for x, y in points])
    odometry_noise = model.odometry()
    odometry = true_poses[0]
    visits: dict[int, list[int]] = {}
    frames = []
    for t, place_id in enumerate(route):
        place = places[place_id]
        if t > 0:
            motion = true_poses[t - 1].between(true_poses[t])
            odometry = odometry.compose(noisy_motion(motion, odometry_noise, rng))
        objects = detect(place.objects, model, concepts, rng)
        relative = (*_revisits(t, visits.get(place_id, []), true_poses, model, rng),
                    *_false_match(t, route, places, model, rng))
        visits.setdefault(place_id, []).append(t)
        truth = FrameTruth(place.region, place.label, place.id, pose_tuple(true_poses[t]))
        frames.append(Frame(t, float(t), pose_tuple(odometry), objects,
                            tuple(sorted(relative, key=lambda m: m.target)), None, truth))
    return tuple(frames)


def detect(in_view: dict[str, int], model: SensingModel, concepts: Sequence[str],
           rng: np.random.Generator) -> dict[str, int]:
    """The counts one stop detects of the instances ``in_view``."""
    if rng.random() < model.blind_rate:
        return {}
    seen = {name: int(rng.binomial(count, model.detection_rate))
            for name, count in in_view.items()}
    if rng.random() < model.spurious_rate:
        name = str(rng.choice(concepts))
        seen[name] = seen.get(name, 0) + 1
    return {name: count for name, count in seen.items() if count > 0}


def _revisits(t: int, earlier: Sequence[int], true_poses: Sequence[gtsam.Pose2],
              model: SensingModel, rng: np.random.Generator) -> list[RelativeMeasurement]:
    found = []
    for s in earlier:
        relative = true_poses[s].between(true_poses[t])
        close = float(np.hypot(relative.x(), relative.y())) <= model.match_radius
        if t - s >= 2 and close and rng.random() < model.match_rate:
            noise = gtsam.Pose2(*rng.normal(0.0, MEASUREMENT_SIGMAS))
            found.append(RelativeMeasurement(s, pose_tuple(relative.compose(noise)),
                                             MEASUREMENT_SIGMAS))
    return found


def _false_match(t: int, route: Sequence[int], places: Sequence[Place], model: SensingModel,
                 rng: np.random.Generator) -> list[RelativeMeasurement]:
    if rng.random() >= model.false_match_rate:
        return []
    others = [s for s in range(t - 1) if route[s] != route[t]]
    alike = [s for s in others if places[route[s]].label == places[route[t]].label]
    pool = alike or others
    if not pool:
        return []
    wrong = int(rng.choice(pool))
    fake = (float(rng.normal(0, 0.5)), float(rng.normal(0, 0.5)), float(rng.normal(0, 0.3)))
    return [RelativeMeasurement(wrong, fake, MEASUREMENT_SIGMAS)]
