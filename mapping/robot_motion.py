"""How a simulated robot moves between stops: its true poses along a path and the noisy
odometry of each motion (the noise model of docs/design.md §6.14), shared by the ring
simulator (``mapping.simulator``) and the test ground's sensing
(``mapping.simulation.sensing``) so that both drift alike."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gtsam
import numpy as np

from mapping.frame import Pose
from mapping.odometry import odometry_sigmas


@dataclass(frozen=True)
class OdometryNoise:
    """Gaussian noise per motion (``odometry_sigmas``: a floor plus a share per metre)
    and a heading bias per metre walked, which makes drift grow along a tour."""

    sigma_floor: Pose
    sigma_per_metre: Pose
    heading_drift_per_metre: float


def facing_poses(positions: Sequence[tuple[float, float]]) -> list[gtsam.Pose2]:
    """The true poses at ``positions``: the robot faces the way it came from the previous
    stop (the first stop faces along x)."""
    poses = []
    heading = 0.0
    for t, (x, y) in enumerate(positions):
        if t > 0:
            dx, dy = x - positions[t - 1][0], y - positions[t - 1][1]
            if np.hypot(dx, dy) > 1e-9:
                heading = float(np.arctan2(dy, dx))
        poses.append(gtsam.Pose2(x, y, heading))
    return poses


def noisy_motion(motion: gtsam.Pose2, noise: OdometryNoise, rng: np.random.Generator
                 ) -> gtsam.Pose2:
    """The odometry's reading of ``motion``."""
    length = float(np.hypot(motion.x(), motion.y()))
    sigmas = odometry_sigmas(noise.sigma_floor, noise.sigma_per_metre, length)
    dx, dy, dtheta = rng.normal(0.0, sigmas)
    drift = noise.heading_drift_per_metre * length
    return motion.compose(gtsam.Pose2(dx, dy, dtheta + drift))


def pose_tuple(pose: gtsam.Pose2) -> Pose:
    return (float(pose.x()), float(pose.y()), float(pose.theta()))
