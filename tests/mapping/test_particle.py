"""A particle: copies are independent, topologies are canonical partitions."""

from __future__ import annotations

import numpy as np

from mapping.particle import Particle, PoseUpdate

SIGMAS = (0.1, 0.1, 0.05)


def chain(length: int) -> Particle:
    """A particle of its own with ``length`` nodes one metre apart, all in region 0."""
    particle = Particle()
    particle.state.extend(PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0)))
    for k in range(1, length):
        particle.state.extend(PoseUpdate(k - 1, k, (1.0, 0.0, 0.0), SIGMAS,
                                         (float(k), 0.0, 0.0)))
    particle.node_region = [0] * length
    return particle


def test_a_copy_is_independent_of_its_original() -> None:
    original = chain(3)
    before_pose = original.pose(2)
    before_covariance = original.marginal_covariances(3).copy()
    copy = original.copy()
    assert copy.state.isam is not original.state.isam
    # a loop closure 0 -> 2 that disagrees with odometry, made by the copy only
    copy.apply(PoseUpdate(0, 2, (1.0, 0.0, 0.0), SIGMAS))

    assert copy.pose(2).x() < 1.9  # pulled towards 1.0
    assert original.pose(2).equals(before_pose, 1e-12)
    np.testing.assert_array_equal(original.marginal_covariances(3), before_covariance)
    assert copy.loop_closures == [(0, 2)] and original.loop_closures == []
    assert len(copy.pose_updates) == 4 and len(original.pose_updates) == 3


def test_topology_is_the_partition_the_closures_induce() -> None:
    particle = chain(7)
    particle.state.loop_closures = [(1, 3), (3, 6), (0, 5)]
    # places: {0, 5}, {1, 3, 6}, {2}, {4}; each node names its smallest member
    assert particle.topology() == (0, 1, 2, 1, 4, 0, 1)


def test_topology_ignores_closure_order() -> None:
    a, b = chain(6), chain(6)
    a.state.loop_closures = [(4, 5), (0, 4), (2, 3)]
    b.state.loop_closures = [(2, 3), (0, 5), (0, 4)]
    assert a.topology() == b.topology() == (0, 1, 2, 2, 0, 0)


def test_a_kept_topology_follows_new_nodes_and_closures() -> None:
    """The topology is kept per state, and made again whenever the state's places
    change: new nodes (``extend``), a closure of a child state (``after``), closures
    set in place."""
    particle = chain(4)
    first = particle.topology()
    assert first == (0, 1, 2, 3) and particle.topology() is first
    particle.state.extend(PoseUpdate(3, 4, (1.0, 0.0, 0.0), SIGMAS, (4.0, 0.0, 0.0)))
    assert particle.topology() == (0, 1, 2, 3, 4)
    child = particle.state.after(PoseUpdate(1, 4, (3.0, 0.0, 0.0), SIGMAS))
    assert child.topology() == (0, 1, 2, 3, 1)
    assert particle.topology() == (0, 1, 2, 3, 4)
    particle.state.loop_closures = [(0, 2)]
    assert particle.topology() == (0, 1, 0, 3, 4)
