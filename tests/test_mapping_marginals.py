"""Cached marginals and shared solver states give what fresh iSAM2 queries give."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from mapping.covariance import CovarianceColumns
from mapping.filter import FilterSettings
from mapping.particle import MapState, Particle, PoseUpdate, rebuild_isam
from mapping.proposals import spatial_kernel
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

SIGMAS = (0.1, 0.1, 0.05)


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


def test_cached_covariances_are_the_fresh_marginals(mapped) -> None:
    for particle in mapped.particles:
        count = particle.node_count
        cached = particle.marginal_covariances(count)
        fresh = np.array([particle.isam.marginalCovariance(j) for j in range(count)])
        np.testing.assert_allclose(cached, fresh, rtol=1e-7, atol=1e-12)


def test_the_shared_spatial_kernel_is_each_particles_own(mapped) -> None:
    normals = np.random.default_rng(0).standard_normal((16, 2))
    node = mapped.node_count - 1
    candidates = np.arange(node - 1)
    for particle in mapped.particles:
        loner = MapState(gtsam.ISAM2(particle.isam), node_region=particle.node_region,
                         pose_updates=particle.pose_updates)  # a state of its own
        np.testing.assert_allclose(spatial_kernel(particle.state, node, candidates, normals),
                                   spatial_kernel(loner, node, candidates, normals),
                                   rtol=1e-9)


def test_equal_updates_lead_to_one_state_and_different_ones_part() -> None:
    start = MapState()
    a, b = Particle(start), Particle(start)
    for particle in (a, b):
        particle.apply(PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0)))
        particle.apply(PoseUpdate(0, 1, (1.0, 0.0, 0.0), SIGMAS, (1.0, 0.0, 0.0)))
        particle.apply(PoseUpdate(1, 2, (1.0, 0.0, 0.0), SIGMAS, (2.0, 0.0, 0.0)))
    assert a.state is b.state
    first = a.marginal_covariances(3)
    assert b.state.covariances  # computed once, for both
    a.apply(PoseUpdate(0, 2, (1.9, 0.0, 0.0), SIGMAS))  # a loop closure, only in a
    assert a.state is not b.state
    assert a.loop_closures == [(0, 2)] and b.loop_closures == []
    assert a.state.is_lazy  # no solver work until something reads it
    a.marginal_covariances(3)
    assert not a.state.is_lazy
    np.testing.assert_array_equal(b.marginal_covariances(3), first)
    assert a.marginal_covariances(3)[2, 0, 0] < first[2, 0, 0]


def test_rebuilding_from_the_updates_reproduces_the_solver_state(mapped) -> None:
    for particle in mapped.particles:
        rebuilt = rebuild_isam(particle.pose_updates)
        original = gtsam.utilities.extractPose2(particle.isam.calculateEstimate())
        again = gtsam.utilities.extractPose2(rebuilt.calculateEstimate())
        np.testing.assert_array_equal(again, original)  # bit for bit


def test_a_lazy_state_taking_its_base_over_ends_where_a_copy_ends() -> None:
    start = MapState()
    for update in (PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0)),
                   PoseUpdate(0, 1, (1.0, 0.0, 0.0), SIGMAS, (1.0, 0.0, 0.0)),
                   PoseUpdate(1, 2, (1.0, 0.0, 0.0), SIGMAS, (2.0, 0.0, 0.0))):
        start.extend(update)
    closure = PoseUpdate(0, 2, (1.9, 0.0, 0.0), SIGMAS)
    copied, taken = start.after(closure), start.deep_copy().after(closure)
    assert copied.is_lazy and taken.is_lazy
    copied.materialise()
    taken.materialise(take_over=True)
    estimate = gtsam.utilities.extractPose2(copied.isam.calculateEstimate())
    np.testing.assert_array_equal(
        gtsam.utilities.extractPose2(taken.isam.calculateEstimate()), estimate)
    assert estimate[2, 0] < 1.99  # the closure pulled node 2 towards 1.9
    assert copied.loop_closures == taken.loop_closures == [(0, 2)]
    assert start.pose(2).x() == pytest.approx(2.0)  # the copied-from base is intact


def test_a_lazy_closure_is_gated_on_its_linear_system_without_building() -> None:
    state = MapState()
    updates = [PoseUpdate(0, None, (0.0, 0.0, 0.0), SIGMAS, (0.0, 0.0, 0.0))]
    for node in range(1, 6):  # a loop; 8 updates in all, so iSAM2 does not relinearise
        updates.append(PoseUpdate(node - 1, node, (1.0, 0.0, 0.8), SIGMAS,
                                  (float(node), 0.0, 0.0)))
    for update in updates:
        state.extend(update)
        state.node_region.append(0)
    state.covariance_columns()  # what gating the closure computes on the parent
    child = state.after(PoseUpdate(0, 5, (0.3, -0.2, 0.1), SIGMAS))
    grandchild = child.after(PoseUpdate(2, 4, (1.1, 0.4, 0.2), SIGMAS))
    linear = [(grandchild.linear_pose(j), grandchild.covariance_columns().joint(1, j))
              for j in range(6)]
    assert grandchild.is_lazy and child.is_lazy  # read without solver work
    grandchild.materialise()
    exact = CovarianceColumns.factorised(grandchild.isam, 6)
    moved = 0.0
    for j, (pose, joint) in enumerate(linear):
        built = grandchild.pose(j)
        moved = max(moved, abs(built.x() - state.pose(j).x()))
        # iSAM2 skips back-substitution for changes below its wildfire threshold (1e-3)
        np.testing.assert_allclose([pose.x(), pose.y(), pose.theta()],
                                   [built.x(), built.y(), built.theta()], atol=3e-3)
        np.testing.assert_allclose(joint, exact.joint(1, j), rtol=1e-7, atol=1e-12)
    assert moved > 0.05  # the closures really moved the poses
