"""Cached marginals and shared solver states give what fresh iSAM2 queries give."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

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
