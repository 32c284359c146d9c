"""The odometry noise model: what the filter assumes and the simulator draws from.

A motion's standard deviations (x, y, theta) are a floor, for however short a motion,
plus a part that grows with the distance moved: odometry drifts per metre travelled.
"""

from __future__ import annotations

from mapping.frame import Pose

ODOMETRY_SIGMA_FLOOR: Pose = (0.05, 0.05, 0.02)
"""Standard deviations of any motion (metres, metres, radians)."""

ODOMETRY_SIGMA_PER_METRE: Pose = (0.05, 0.05, 0.03)
"""What each metre moved adds to them."""


def odometry_sigmas(floor: Pose, per_metre: Pose, length: float) -> Pose:
    """The standard deviations of a motion ``length`` metres long."""
    x, y, theta = (f + r * length for f, r in zip(floor, per_metre, strict=True))
    return (x, y, theta)
