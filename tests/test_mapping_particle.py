"""A particle: iSAM2 copies are independent, topologies are canonical partitions."""

from __future__ import annotations

import gtsam
import numpy as np

from mapping.particle import Particle

NOISE = gtsam.noiseModel.Diagonal.Sigmas(np.array([0.1, 0.1, 0.05]))


def chain(length: int) -> Particle:
    particle = Particle()
    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    graph.add(gtsam.PriorFactorPose2(0, gtsam.Pose2(), NOISE))
    values.insert(0, gtsam.Pose2())
    for k in range(1, length):
        graph.add(gtsam.BetweenFactorPose2(k - 1, k, gtsam.Pose2(1.0, 0.0, 0.0), NOISE))
        values.insert(k, gtsam.Pose2(float(k), 0.0, 0.0))
    particle.isam.update(graph, values)
    particle.node_region = [0] * length
    return particle


def test_isam2_copy_is_independent_of_its_original() -> None:
    original = chain(3)
    before_pose = original.pose(2)
    before_cov = original.isam.marginalCovariance(2)
    copy = original.copy()

    # a loop closure 0 -> 2 that disagrees with odometry, added to the copy only
    graph = gtsam.NonlinearFactorGraph()
    graph.add(gtsam.BetweenFactorPose2(0, 2, gtsam.Pose2(1.0, 0.0, 0.0), NOISE))
    copy.isam.update(graph, gtsam.Values())
    copy.loop_closures.append((0, 2))

    assert copy.pose(2).x() < 1.9  # pulled towards 1.0
    assert original.pose(2).equals(before_pose, 1e-12)
    np.testing.assert_allclose(original.isam.marginalCovariance(2), before_cov)
    assert original.isam.getFactorsUnsafe().size() == 3
    assert copy.isam.getFactorsUnsafe().size() == 4
    assert original.loop_closures == []


def test_copy_of_a_copy_does_not_share_regions() -> None:
    original = chain(2)
    original.new_region(np.ones(3))
    copy = original.copy()
    copy.regions[0].nodes.append(7)
    copy.regions[0].alpha[0] = 9.0
    assert original.regions[0].nodes == [] and original.regions[0].alpha[0] == 1.0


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
