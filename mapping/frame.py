"""The records a tour is made of: one ``Frame`` per place the robot stops at.

Shared by the dataset readers/writers, the simulator and the filter, so that a recorded
tour, a simulated one and a live robot feed the map the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from mapping.errors import MapInputError

Pose = tuple[float, float, float]
"""A planar pose (x, y, theta): metres and radians."""


@dataclass(frozen=True)
class RelativeMeasurement:
    """A measured pose of this frame in the frame of an older frame ``target``.

    Comes from scan or image matching. ``sigmas`` are the standard deviations of
    (x, y, theta) of the measurement, in the target's frame.
    """

    target: int
    pose: Pose
    sigmas: Pose = (0.1, 0.1, 0.05)


@dataclass(frozen=True)
class FrameTruth:
    """Ground truth of a frame (simulated or hand-labelled): where the robot really was."""

    region: int
    label: str
    place: int
    pose: Pose | None = None


@dataclass(frozen=True)
class Frame:
    """One observation: odometry pose reading (drifting, odometry frame), object counts.

    ``odometry`` is the absolute reading of the odometry (as nav_msgs/Odometry gives
    it); the map uses the motion between consecutive readings. ``image`` is a file path
    or encoded image bytes, only kept for an image matcher.
    """

    index: int
    timestamp: float
    odometry: Pose
    objects: dict[str, int] = field(default_factory=dict)
    relative: tuple[RelativeMeasurement, ...] = ()
    image: str | bytes | None = None
    truth: FrameTruth | None = None


def truths_of(frames: Sequence[Frame]) -> list[FrameTruth]:
    """The frames' ground truth; ``MapInputError`` naming the frames that have none."""
    truths = [f.truth for f in frames if f.truth is not None]
    if len(truths) != len(frames):
        missing = [f.index for f in frames if f.truth is None]
        raise MapInputError(f"frames {missing[:5]} have no ground truth to score against")
    return truths
