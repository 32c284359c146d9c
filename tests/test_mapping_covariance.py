"""Covariance columns and their rank-3 update give iSAM2's own joints and marginals."""

from __future__ import annotations

import gtsam
import numpy as np

from mapping.covariance import ClosureUpdate, CovarianceColumns, all_marginals
from mapping.particle import PoseUpdate, rebuild_isam, run_update

SIGMAS = (0.1, 0.1, 0.05)


def loop(length: int) -> list[PoseUpdate]:
    """A prior and a chain of odometry around a circle, with one closure 0 -> length/2."""
    updates = [PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0))]
    step = (1.0, 0.0, 2 * np.pi / length)
    pose = gtsam.Pose2()
    for node in range(1, length):
        pose = pose.compose(gtsam.Pose2(*step))
        updates.append(PoseUpdate(node - 1, node, step, SIGMAS, (pose.x(), pose.y(),
                                                                pose.theta())))
    updates.append(PoseUpdate(0, length // 2, (0.2, 5.0, 3.0), SIGMAS))
    return updates


def test_joints_are_isam2_joints() -> None:
    isam = rebuild_isam(loop(30))
    columns = CovarianceColumns.factorised(isam, 30)
    for a, b in ((0, 29), (3, 17), (28, 2), (12, 13)):
        expected = isam.jointMarginalCovariance(gtsam.KeyVector([a, b])).fullMatrix()
        np.testing.assert_allclose(columns.joint(a, b), expected, rtol=1e-8, atol=1e-12)


def test_a_closure_updates_marginals_columns_and_estimate_as_isam2_does() -> None:
    isam = rebuild_isam(loop(30))
    before = np.array([isam.marginalCovariance(j) for j in range(30)])
    columns = CovarianceColumns.factorised(isam, 30)
    # copies: gtsam hands out references that the update below would change
    delta = gtsam.VectorValues(isam.getDelta())
    point = gtsam.Values(isam.getLinearizationPoint())
    closure = PoseUpdate(4, 25, (-1.0, 2.0, 0.5), SIGMAS)
    graph, _ = closure.factor_graph()
    update = ClosureUpdate(columns, graph.at(0), point, delta.at)
    estimate_before = gtsam.utilities.extractPose2(isam.calculateEstimate())
    result = run_update(isam, closure)
    assert result.getVariablesRelinearized() == 0  # the case the update is exact for
    fresh = np.array([isam.marginalCovariance(j) for j in range(30)])
    assert np.max(before - fresh) > 1e-4  # the closure really changed the marginals
    np.testing.assert_allclose(update.marginals(before), fresh, rtol=1e-7, atol=1e-12)
    expected = isam.jointMarginalCovariance(gtsam.KeyVector([9, 20])).fullMatrix()
    np.testing.assert_allclose(update.columns.joint(9, 20), expected, rtol=1e-7, atol=1e-12)
    estimate = gtsam.utilities.extractPose2(isam.calculateEstimate())
    linear = np.array([point.atPose2(j).retract(update.delta(j)).matrix()[[0, 1], 2]
                       for j in range(30)])
    assert np.max(np.abs(estimate[:, :2] - estimate_before[:, :2])) > 0.1  # it moved
    # iSAM2 skips back-substitution for changes below its wildfire threshold (1e-3)
    np.testing.assert_allclose(linear, estimate[:, :2], atol=2e-3)


def test_all_marginals_in_one_tree_pass_are_isam2_marginals() -> None:
    updates = loop(40) + [PoseUpdate(3, 30, (0.5, 0.5, 0.1), SIGMAS),
                          PoseUpdate(10, 35, (-0.3, 1.0, 2.0), SIGMAS)]
    isam = rebuild_isam(updates)
    fresh = np.array([isam.marginalCovariance(j) for j in range(40)])
    np.testing.assert_allclose(all_marginals(isam, 40), fresh, rtol=1e-8, atol=1e-12)


def test_a_new_node_extends_the_columns_as_a_new_factorisation_does() -> None:
    isam = rebuild_isam(loop(20))
    columns = CovarianceColumns.factorised(isam, 20)
    odometry = PoseUpdate(19, 20, (1.0, 0.2, 0.1), SIGMAS, (0.5, -0.5, 0.3))
    result = run_update(isam, odometry)
    assert result.getVariablesRelinearized() == 0
    graph, _ = odometry.factor_graph()
    extended = columns.after_new_node(graph.at(0), isam.getLinearizationPoint())
    fresh = CovarianceColumns.factorised(isam, 21)
    for a, b in ((20, 0), (20, 19), (7, 12)):
        np.testing.assert_allclose(extended.joint(a, b), fresh.joint(a, b), rtol=1e-8,
                                   atol=1e-12)
