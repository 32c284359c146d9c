"""A state's pose solver: the linear Gaussian the filter reads, and the iSAM2 that
relinearises it every ``SYNC_EVERY`` nodes.

Between syncs every update is one exact step of ``mapping.gaussian``; at a sync the
state's iSAM2 is copied and given every update since in one batch, and the Gaussian takes
its point and solution. A ``PoseSolver`` is immutable, and ``replayed`` rebuilds it bit
for bit from its update list; a snapshot's restore (``mapping.snapshot``) takes its
Gaussian as stored and gives iSAM2 the same batches (``sync``, ``isam_after``). Why, and
what a refused sync does: docs/design.md §6.10, §6.13.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import gtsam

from mapping.gaussian import PoseGaussian
from mapping.geometry import pose2
from mapping.update import PoseUpdate

SYNC_EVERY = 8
"""Nodes between two iSAM2 updates of a state."""


def isam_parameters() -> gtsam.ISAM2Params:
    """iSAM2's defaults, but checking for relinearisation at every update: each is a
    batch of ``SYNC_EVERY`` nodes, where the default checks every tenth."""
    parameters = gtsam.ISAM2Params()
    parameters.relinearizeSkip = 1
    return parameters


@dataclass(frozen=True)
class PoseSolver:
    """The updates a state received, its Gaussian, and the iSAM2 holding the first
    ``synced`` of the updates (never changed: copied before it takes the next batch)."""

    updates: tuple[PoseUpdate, ...]
    gaussian: PoseGaussian
    isam: gtsam.ISAM2
    synced: int

    @classmethod
    def empty(cls) -> PoseSolver:
        return cls((), PoseGaussian.empty(), gtsam.ISAM2(isam_parameters()), 0)

    @classmethod
    def replayed(cls, updates: Iterable[PoseUpdate]) -> PoseSolver:
        """The solver after ``updates`` in order: the same, bit for bit, as the one
        that received them one by one."""
        solver = cls.empty()
        for update in updates:
            solver = solver.after(update)
        return solver

    def after(self, update: PoseUpdate) -> PoseSolver:
        """The solver with one more update; a sync when it adds a node whose index is a
        multiple of ``SYNC_EVERY``."""
        updates = (*self.updates, update)
        gaussian = self.gaussian.after(update)
        if not is_sync(update):
            return PoseSolver(updates, gaussian, self.isam, self.synced)
        isam = synced_copy(self.isam, updates[self.synced:])
        if isam is None:
            return PoseSolver(updates, gaussian, self.isam, self.synced)
        return PoseSolver(updates, gaussian.synced(isam), isam, len(updates))


def is_sync(update: PoseUpdate) -> bool:
    """Whether the update adds a node whose index is a multiple of ``SYNC_EVERY``."""
    node = update.new_node
    return node is not None and node % SYNC_EVERY == 0


def sync(isam: gtsam.ISAM2, pending: Sequence[PoseUpdate]) -> None:
    """Give ``isam`` the ``pending`` updates in one batch, in place: their factors and
    their new nodes' initial estimates. RuntimeError (gtsam's only exception type) when
    gtsam refuses the system (ill-posed, e.g. a 10 km jump in odometry); ``isam`` may
    then be half changed."""
    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    for update in pending:
        graph.add(update.factor())
        if update.new_node is not None:
            assert update.initial is not None
            values.insert(update.new_node, pose2(update.initial))
    isam.update(graph, values)


def synced_copy(isam: gtsam.ISAM2, pending: Sequence[PoseUpdate]) -> gtsam.ISAM2 | None:
    """A copy of ``isam`` given the ``pending`` updates (``sync``); None when gtsam
    refuses them."""
    copy = gtsam.ISAM2(isam)
    try:
        sync(copy, pending)
    except RuntimeError:
        return None
    return copy


def isam_after(isam: gtsam.ISAM2, synced: int, updates: Sequence[PoseUpdate], index: int
               ) -> tuple[gtsam.ISAM2, int]:
    """The iSAM2 and its synced count once ``updates[index]`` follows, given those that
    hold the first ``synced`` of ``updates``: what ``PoseSolver.after`` does to them, for
    a solver whose Gaussian is restored, not replayed (``mapping.snapshot``)."""
    if not is_sync(updates[index]):
        return isam, synced
    copy = synced_copy(isam, updates[synced:index + 1])
    return (isam, synced) if copy is None else (copy, index + 1)
