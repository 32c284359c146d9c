"""The particle filter on simulated tours: mass on the true topology, replay, validators."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from mapping.closure_validation import (
    ImageMatchValidator,
    ViewCriteria,
    ViewMatch,
    measurement_in_data,
)
from mapping.filter import FilterSettings, ParticleFilter
from mapping.frame import Frame, RelativeMeasurement
from mapping.geometry import gaussian_log_density
from mapping.label_prior import LabelPrior
from mapping.metrics import score_map, true_topology
from mapping.particle import Particle
from mapping.proposals import semantic_ratio
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

SMALL = SimulationSettings(width=12.0, height=6.0, rooms=("Office", "Classroom", "Room"))
FAST = FilterSettings(particles=6)


@pytest.fixture(scope="module")
def tour():
    return simulate_tour(5, SMALL)


@pytest.fixture(scope="module")
def mapped(tour) -> TopologicalMap:
    topological_map = TopologicalMap(tour.labels, table_prior, seed=2, settings=FAST)
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    return topological_map


def test_the_tour_revisits_places_after_drift(tour) -> None:
    truth = true_topology(tour.frames)
    assert len(set(truth)) < len(truth) - 10  # plenty of revisits
    end = np.array(tour.frames[-1].odometry[:2])
    true_end = np.array(tour.frames[-1].truth.pose[:2])
    assert np.linalg.norm(end - true_end) > 0.5  # odometry alone has drifted


def test_most_mass_is_on_the_true_topology(tour, mapped) -> None:
    score = score_map(mapped, tour.frames)
    assert score.mass_on_true_topology > 0.8
    assert score.ate < 0.5 * score.odometry_ate
    assert score.label_accuracy > 0.75


def test_replay_with_the_same_seed_gives_the_same_state(tour, mapped) -> None:
    again = TopologicalMap(tour.labels, table_prior, seed=2, settings=FAST)
    for frame in tour.frames:
        again.observe_frame(frame)
    assert json.dumps(again.to_json(), sort_keys=True) == json.dumps(mapped.to_json(),
                                                                     sort_keys=True)


def test_posterior_queries_are_distributions(tour, mapped) -> None:
    for node in (0, len(tour.frames) - 1):
        assert sum(mapped.pose_label_distribution(node).values()) == pytest.approx(1.0)
    assert sum(mapped.topology_mass().values()) == pytest.approx(1.0)
    assert mapped.map_topology() == next(iter(mapped.topology_mass()))
    regions = mapped.regions()
    assert sorted(n for r in regions for n in r.nodes) == list(range(len(tour.frames)))
    with pytest.raises(ValueError, match="no region 999"):
        mapped.label_distribution(999)
    with pytest.raises(ValueError, match="out of range"):
        mapped.pose_label_distribution(len(tour.frames))


def test_without_measurements_no_loop_is_closed(tour) -> None:
    topological_map = TopologicalMap(tour.labels, table_prior, seed=0, settings=FAST)
    for frame in tour.frames[:30]:
        topological_map.observe_frame(replace(frame, relative=()))
    assert topological_map.topology_mass() == {tuple(range(30)): pytest.approx(1.0)}


def test_an_injected_image_matcher_is_asked_once_per_pair_within_the_budget(tour) -> None:
    """An oracle matcher reading the truth stands in for perception's frame matching: it
    is asked about each pair at most once, however many particles propose it, and never
    more often than the particles' proposals allow."""
    frames = [replace(f, relative=(), image=f"frame{f.index}") for f in tour.frames]
    calls: list[tuple[str, str]] = []

    def match(new: Frame, old: Frame) -> ViewMatch:
        calls.append((str(old.image), str(new.image)))
        if old.truth.place != new.truth.place:
            return ViewMatch(0, 0.0)
        import gtsam

        relative = gtsam.Pose2(*old.truth.pose).between(gtsam.Pose2(*new.truth.pose))
        return ViewMatch(100, 1.0, (relative.x(), relative.y(), relative.theta()))

    settings = FilterSettings(particles=4, proposals=2)
    validator = ImageMatchValidator(match, ViewCriteria(metric_sigmas=(0.1, 0.1, 0.05)))
    topological_map = TopologicalMap(tour.labels, table_prior, seed=0, settings=settings,
                                     validator=validator)
    for frame in frames:
        topological_map.observe_frame(frame)
    eligible_steps = len(frames) - settings.min_gap
    assert 0 < len(calls) <= eligible_steps * settings.particles * settings.proposals
    assert len(set(calls)) == len(calls)
    assert topological_map.loop_closures()  # some revisits were recognised
    truth = true_topology(frames)
    topology = topological_map.map_topology()
    # every closure the map believes is a true one: the oracle never lies
    assert all(truth[a] == truth[b] for a, b in topological_map.loop_closures())
    assert sum(t == truth[i] for i, t in enumerate(topology)) > 0.8 * len(frames)


def test_measurement_in_data_looks_up_the_target() -> None:
    m = RelativeMeasurement(1, (0.0, 0.0, 0.0))
    new = Frame(3, 3.0, (0.0, 0.0, 0.0), relative=(m,))
    assert measurement_in_data(new, Frame(1, 1.0, (0.0, 0.0, 0.0))) is m
    assert measurement_in_data(new, Frame(0, 0.0, (0.0, 0.0, 0.0))) is None


def test_semantic_ratio_by_hand() -> None:
    region = np.array([0.6, 0.2, 0.2])  # the region's label distribution
    frequencies = np.array([0.5, 0.25, 0.25])
    # a node sure of label 0: 0.6 if it is that region, 0.5 if it is some other place
    assert semantic_ratio(np.array([1.0, 0.0, 0.0]), region, frequencies) == \
        pytest.approx(0.6 / 0.5)
    # the same agreement on a rare label says more: label 0 in 10% of the map
    assert semantic_ratio(np.array([1.0, 0.0, 0.0]), region, np.array([0.1, 0.45, 0.45])) == \
        pytest.approx(0.6 / 0.1)
    # a node that prefers label 1: predictive (0.6 0.2 + 0.2 0.8) vs (0.5 0.2 + 0.25 0.8)
    assert semantic_ratio(np.array([0.2, 0.8, 0.0]), region, frequencies) == \
        pytest.approx((0.12 + 0.16) / (0.1 + 0.2))


class _Draw:
    """A generator stand-in whose uniform draw is ``value``."""

    def __init__(self, value: float) -> None:
        self.value = value

    def random(self) -> float:
        return self.value


def test_the_closure_decision_by_hand() -> None:
    # innovation e = (0.3, -0.4, 0.1), S = diag(0.25, 0.25, 0.04): Mahalanobis² 0.36 + 0.64
    # + 0.25 = 1.25, det S = 0.0025, log N = -0.625 - 0.5 (3 log 2π + log 0.0025) = -0.38608
    log_density, mahalanobis2 = gaussian_log_density(
        np.array([0.3, -0.4, 0.1]), np.diag([0.25, 0.25, 0.04]))
    assert (log_density, mahalanobis2) == (pytest.approx(-0.386083), pytest.approx(1.25))
    # same: 0.2 · 0.8 · e^-0.38608 = 0.108754; different: 0.8 · 0.05 / (400 · 2π)
    # = 1.591549e-5; r = 1 + 6833.229 = 6834.229, posterior 1 - 1/r = 0.9998537
    prior = LabelPrior(("Office", "Hallway"), table_prior)
    decide = ParticleFilter(prior, FilterSettings())._decide
    particle = Particle()
    assert decide(particle, log_density, 1.0, _Draw(0.99985)) is True  # type: ignore[arg-type]
    assert particle.log_weight == pytest.approx(math.log(6834.229))
    assert decide(Particle(), log_density, 1.0, _Draw(0.99986)) is False  # type: ignore[arg-type]
    # a semantic ratio of 2 doubles "same", an area of 100 m² quadruples ρ:
    # r = 1 + 2 · 6833.229 / 4 = 3417.615
    particle = Particle()
    ParticleFilter(prior, FilterSettings(outlier_area=100.0))._decide(
        particle, log_density, 2.0, _Draw(0.0))  # type: ignore[arg-type]
    assert particle.log_weight == pytest.approx(math.log(3417.615))


@pytest.mark.parametrize(("odometry", "objects", "message"), [
    ((0.0, 0.0), {}, "three finite numbers"),
    ((0.0, float("nan"), 0.0), {}, "three finite numbers"),
    ((0.0, 0.0, 0.0), {"Chair": -1}, "non-negative integer"),
    ((0.0, 0.0, 0.0), {"Chair": 1.5}, "non-negative integer"),
])
def test_bad_observations_are_refused_and_change_nothing(odometry, objects, message) -> None:
    topological_map = TopologicalMap(("Office", "Hallway"), table_prior, settings=FAST)
    with pytest.raises(ValueError, match=message):
        topological_map.observe(odometry, objects)
    assert topological_map.node_count == 0


def test_a_measurement_to_a_future_frame_is_refused() -> None:
    topological_map = TopologicalMap(("Office", "Hallway"), table_prior, settings=FAST)
    topological_map.observe((0.0, 0.0, 0.0), {})
    with pytest.raises(ValueError, match="only frames 0..0 exist before frame 1"):
        topological_map.observe((1.0, 0.0, 0.0), {}, [RelativeMeasurement(1, (0, 0, 0))])
    assert topological_map.node_count == 1


def test_render_png_draws_the_map(mapped) -> None:
    png = mapped.render_png()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 5000


def test_a_map_whose_stops_saw_nothing_is_unknown_and_drawn() -> None:
    topological_map = TopologicalMap(("Office", "Hallway"), table_prior, settings=FAST)
    topological_map.observe((0.0, 0.0, 0.0), {})
    [region] = topological_map.regions()
    assert region.label == "unknown"
    assert region.label_distribution == pytest.approx({"Office": 0.5, "Hallway": 0.5})
    assert topological_map.render_png().startswith(b"\x89PNG\r\n\x1a\n")


def test_objects_the_prior_source_refuses_change_nothing() -> None:
    def strict_prior(objects):
        if "Unicorn" in objects:
            raise ValueError("unknown object label 'Unicorn'")
        return table_prior(objects)

    topological_map = TopologicalMap(("Office", "Hallway"), strict_prior, settings=FAST)
    topological_map.observe((0.0, 0.0, 0.0), {"Chair": 1})
    before = json.dumps(topological_map.to_json(), sort_keys=True)
    with pytest.raises(ValueError, match="Unicorn"):
        topological_map.observe((1.0, 0.0, 0.0), {"Unicorn": 1})
    assert json.dumps(topological_map.to_json(), sort_keys=True) == before
