"""The Gaussian over a state's poses against an independent linearisation, iSAM2's own
answers, and itself replayed; shared states stay equal to states of their own."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from mapping.filter import FilterSettings
from mapping.geometry import pose2, retract
from mapping.particle import MapState, Particle, PoseUpdate
from mapping.proposals import spatial_kernel
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.solver import SYNC_EVERY, PoseSolver
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap
from ontology.errors import InternalError

SIGMAS = (0.1, 0.1, 0.05)


def loop(length: int, closures: tuple[tuple[int, int, tuple[float, float, float]], ...]
         ) -> list[PoseUpdate]:
    """A prior, odometry around a circle of ``length`` stops, then the closures."""
    updates = [PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0))]
    step = (1.0, 0.0, 2 * np.pi / length)
    pose = gtsam.Pose2()
    for node in range(1, length):
        pose = pose.compose(gtsam.Pose2(*step))
        updates.append(PoseUpdate(node - 1, node, step, SIGMAS,
                                  (pose.x(), pose.y() + 0.01 * node, pose.theta())))
    return updates + [PoseUpdate(a, b, measured, SIGMAS) for a, b, measured in closures]


def first_estimate_oracle(updates: list[PoseUpdate]) -> tuple[np.ndarray, np.ndarray]:
    """(poses, dense covariance) of the updates' factors, each linearised by gtsam at
    the point the solver had when it arrived: its new node's initial estimate and the
    solver's point of the other (the first-estimate Jacobians the Gaussian keeps)."""
    solver = PoseSolver.empty()
    linear = gtsam.GaussianFactorGraph()
    for update in updates:
        values = gtsam.Values()
        for key in {update.first, update.second} - {None}:
            if key == update.new_node:
                values.insert(key, pose2(update.initial))
            else:
                values.insert(key, gtsam.Pose2(*solver.gaussian.point[key]))
        linear.push_back(update.factor().linearize(values))
        solver = solver.after(update)
    information, _ = linear.hessian()
    covariance = np.linalg.inv(information)
    return solver.gaussian.poses(), covariance


def test_between_syncs_the_gaussian_is_the_linear_system_gtsam_linearises() -> None:
    updates = loop(12, ((0, 10, (1.5, -0.8, 1.1)), (3, 8, (0.4, 2.0, 2.5))))
    gaussian = PoseSolver.replayed(updates).gaussian
    _, covariance = first_estimate_oracle(updates)
    for node in range(12):
        rows = slice(3 * node, 3 * node + 3)
        np.testing.assert_allclose(gaussian.marginals[node], covariance[rows, rows],
                                   rtol=1e-8, atol=1e-13)
    np.testing.assert_allclose(gaussian.joint(2, 11), covariance[np.ix_(
        np.r_[6:9, 33:36], np.r_[6:9, 33:36])], rtol=1e-8, atol=1e-13)
    # no sync since node 0, so δ is one Gauss-Newton step from the initial estimates
    values = gtsam.Values()
    graph = gtsam.NonlinearFactorGraph()
    for update in updates:
        graph.add(update.factor())
        if update.new_node is not None:
            values.insert(update.new_node, pose2(update.initial))
    step = graph.linearize(values).optimize()
    expected = gtsam.utilities.extractPose2(values.retract(step))
    np.testing.assert_allclose(gaussian.poses(), expected, atol=1e-9)


def test_a_sync_takes_isam2s_estimate_and_keeps_the_first_estimate_covariance() -> None:
    last = 2 * SYNC_EVERY  # the second sync after node 0's
    updates = loop(last + 3, ((1, last - 4, (2.0, -1.0, 1.5)), (5, last - 2, (0.5, 1.0, 2.9))))
    updates.insert(last, updates.pop(-1))  # one closure before the sync, one after
    solver = PoseSolver.replayed(updates)
    assert solver.synced == last + 2  # all but what came after node ``last``
    at_sync = PoseSolver.replayed(updates[:solver.synced])
    assert at_sync.isam is not solver.isam and at_sync.synced == solver.synced
    np.testing.assert_array_equal(
        retract(at_sync.gaussian.point, at_sync.gaussian.delta),
        retract(np.asarray(gtsam.utilities.extractPose2(at_sync.isam.getLinearizationPoint())),
                at_sync.isam.getDelta().vector().reshape(-1, 3)))
    np.testing.assert_allclose(
        at_sync.gaussian.poses(),
        gtsam.utilities.extractPose2(at_sync.isam.calculateEstimate()), atol=1e-9)
    _, covariance = first_estimate_oracle(updates)
    count = solver.gaussian.node_count
    expected = np.array([covariance[3 * k:3 * k + 3, 3 * k:3 * k + 3] for k in range(count)])
    np.testing.assert_allclose(solver.gaussian.marginals, expected, rtol=1e-7, atol=1e-12)


def test_without_relinearisation_the_covariance_is_isam2s() -> None:
    updates = loop(SYNC_EVERY + 1, ((2, 14, (0.0, 0.0, 0.0)),))[:SYNC_EVERY + 1]
    updates.insert(SYNC_EVERY, PoseUpdate(2, SYNC_EVERY - 1, (-4.0, 5.0, 2.5), SIGMAS))
    solver = PoseSolver.replayed(updates)
    assert solver.synced == len(updates)
    for node in (0, 7, SYNC_EVERY):
        np.testing.assert_allclose(solver.gaussian.marginals[node],
                                   solver.isam.marginalCovariance(node), rtol=1e-9,
                                   atol=1e-13)


def test_replaying_the_updates_gives_the_same_gaussian_bit_for_bit() -> None:
    length = 3 * SYNC_EVERY
    updates = loop(length, ((4, length - 8, (1.0, 0.5, 0.2)), (10, length - 3, (0.1, -2.0, 1.0))))
    live = PoseSolver.empty()
    for update in updates:
        live = live.after(update)
        live.gaussian.pose(update.first)  # single-node reads on the way change nothing
    again = PoseSolver.replayed(updates)
    np.testing.assert_array_equal(again.gaussian.poses(), live.gaussian.poses())
    np.testing.assert_array_equal(again.gaussian.marginals, live.gaussian.marginals)
    np.testing.assert_array_equal(
        gtsam.utilities.extractPose2(again.isam.calculateEstimate()),
        gtsam.utilities.extractPose2(live.isam.calculateEstimate()))


def test_one_nodes_values_do_not_depend_on_what_was_read_before() -> None:
    updates = loop(10, ((1, 8, (0.3, 1.0, 2.0)), (2, 9, (0.0, 1.2, 2.2))))
    first, second = PoseSolver.replayed(updates), PoseSolver.replayed(updates)
    assert second.gaussian.poses().shape == second.gaussian.marginals.shape[:2]  # all first
    for node in range(10):
        assert first.gaussian.pose(node).equals(second.gaussian.pose(node), 0.0)
        np.testing.assert_array_equal(first.gaussian.marginal(node),
                                      second.gaussian.marginal(node))
        np.testing.assert_allclose(first.gaussian.poses()[node],
                                   [second.gaussian.pose(node).x(),
                                    second.gaussian.pose(node).y(),
                                    second.gaussian.pose(node).theta()], atol=1e-12)


def test_updates_out_of_order_are_refused() -> None:
    solver = PoseSolver.replayed(loop(3, ()))
    with pytest.raises(InternalError, match="adds node 5"):
        solver.after(PoseUpdate(2, 5, (1.0, 0.0, 0.0), SIGMAS, (3.0, 0.0, 0.0)))
    with pytest.raises(InternalError, match="loop closure 0 -> 7"):
        solver.after(PoseUpdate(0, 7, (1.0, 0.0, 0.0), SIGMAS))


@pytest.fixture(scope="module")
def mapped() -> TopologicalMap:
    tour = simulate_tour(5, SimulationSettings(width=12.0, height=6.0,
                                               rooms=("Office", "Classroom", "Room")))
    topological_map = TopologicalMap(tour.labels, table_prior, seed=2,
                                     settings=FilterSettings(particles=6))
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    assert topological_map.loop_closures()
    return topological_map


def test_the_shared_spatial_kernel_is_each_particles_own(mapped) -> None:
    normals = np.random.default_rng(0).standard_normal((16, 2))
    node = mapped.node_count - 1
    candidates = np.arange(node - 1)
    for particle in mapped.particles:
        loner = MapState(PoseSolver.replayed(particle.pose_updates))  # a state of its own
        np.testing.assert_array_equal(
            spatial_kernel(particle.state, node, candidates, normals),
            spatial_kernel(loner, node, candidates, normals))


def test_equal_updates_lead_to_one_state_and_different_ones_part() -> None:
    start = MapState()
    a, b = Particle(start), Particle(start)
    for particle in (a, b):
        particle.apply(PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0)))
        particle.apply(PoseUpdate(0, 1, (1.0, 0.0, 0.0), SIGMAS, (1.0, 0.0, 0.0)))
        particle.apply(PoseUpdate(1, 2, (1.0, 0.0, 0.0), SIGMAS, (2.0, 0.0, 0.0)))
    assert a.state is b.state
    first = a.marginal_covariances(3)
    a.apply(PoseUpdate(0, 2, (1.9, 0.0, 0.0), SIGMAS))  # a loop closure, only in a
    assert a.state is not b.state
    assert a.loop_closures == [(0, 2)] and b.loop_closures == []
    assert a.state.is_lazy  # no solver work until something reads it
    a.marginal_covariances(3)
    assert not a.state.is_lazy
    np.testing.assert_array_equal(b.marginal_covariances(3), first)
    assert a.marginal_covariances(3)[2, 0, 0] < first[2, 0, 0]
    assert a.pose(2).x() < 1.99  # pulled towards 1.9; b's node 2 stays
    assert b.pose(2).x() == pytest.approx(2.0)


def test_copies_keep_their_own_isam2(mapped) -> None:
    original = mapped.particles[0]
    copy = original.copy()
    assert copy.state.isam is not original.state.isam
    factors = original.state.isam.getFactorsUnsafe().size()
    node = copy.node_count - 1
    for step in range(SYNC_EVERY):  # reach the next sync in the copy only
        pose = copy.pose(node + step).compose(gtsam.Pose2(1.0, 0.0, 0.0))
        copy.state.extend(PoseUpdate(node + step, node + step + 1, (1.0, 0.0, 0.0), SIGMAS,
                                     (pose.x(), pose.y(), pose.theta())))
    assert copy.state.isam.getFactorsUnsafe().size() > factors
    assert original.state.isam.getFactorsUnsafe().size() == factors
    assert original.node_count == node + 1


def test_a_sync_isam2_refuses_leaves_the_solver_linear() -> None:
    tiny = (1e-3, 1e-3, 1e-4)
    updates = [PoseUpdate(0, None, (0.0, 0.0, 0.0), tiny, (0.0, 0.0, 0.0)),
               PoseUpdate(0, 1, (1e4, 1e4, 0.0), (700.0, 700.0, 424.0), (1e4, 1e4, 0.0)),
               PoseUpdate(1, 2, (-1e4, -1e4, 0.0), (700.0, 700.0, 424.0), (0.0, 0.0, 0.0))]
    for node in range(3, SYNC_EVERY + 1):
        updates.append(PoseUpdate(node - 1, node, (1.0, 0.0, 0.0), (0.05, 0.05, 0.02),
                                  (node - 2.0, 0.0, 0.0)))
    solver = PoseSolver.replayed(updates)
    assert solver.synced == 1  # iSAM2 still holds node 0 alone
    assert solver.isam.getFactorsUnsafe().size() == 1
    assert solver.gaussian.node_count == SYNC_EVERY + 1
    assert np.all(np.isfinite(solver.gaussian.poses()))
    assert np.all(np.linalg.eigvalsh(solver.gaussian.marginals) > 0)
