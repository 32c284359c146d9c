"""One factor a map state receives: odometry with its new node, a prior, or a loop closure."""

from __future__ import annotations

from dataclasses import dataclass

import gtsam

from mapping.frame import Pose
from mapping.geometry import noise_from_sigmas, pose2


@dataclass(frozen=True)
class PoseUpdate:
    """A single factor and at most one new node.

    ``second is None``: a prior ``measured`` on node ``first``. Otherwise a between factor
    saying node ``second`` is at ``measured`` in node ``first``'s frame. ``initial`` is
    the initial estimate of the factor's new node (``second``, or ``first`` for a prior);
    None when both nodes already exist (a loop closure).
    """

    first: int
    second: int | None
    measured: Pose
    sigmas: Pose
    initial: Pose | None = None

    @property
    def new_node(self) -> int | None:
        if self.initial is None:
            return None
        return self.first if self.second is None else self.second

    def factor(self) -> gtsam.NonlinearFactor:
        noise = noise_from_sigmas(self.sigmas)
        if self.second is None:
            return gtsam.PriorFactorPose2(self.first, pose2(self.measured), noise)
        return gtsam.BetweenFactorPose2(self.first, self.second, pose2(self.measured), noise)
