"""Loop-closure proposals: the spatial proposals and the semantic extras beside them
(label-reweighted spatial ones at other places), by hand and on hard simulated tours
against the spatial-only baseline."""

from __future__ import annotations

from dataclasses import replace
from statistics import fmean

import numpy as np
import pytest

import mapping.filter as filter_module
from mapping.filter import FilterSettings
from mapping.label_prior import LabelPrior
from mapping.metrics import score_tour, true_topology
from mapping.particle import MapState
from mapping.proposals import (
    PLAUSIBLE,
    Proposal,
    SemanticRatios,
    semantic_distribution,
    semantic_extras,
    spatial_distribution,
    spatial_kernel,
)
from mapping.sighting import Sighting
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap
from ontology.errors import InternalError

DRIFT = SimulationSettings(heading_drift_per_metre=0.03, false_match_rate=0.3)
"""Three times the default heading drift and false matches: lap closures sit near the
gate, so a step's few proposals decide whether the loop is found."""
TWO_PROPOSALS = FilterSettings(particles=20, proposals=2)


@pytest.fixture(scope="module")
def office_map() -> tuple[TopologicalMap, np.ndarray]:
    """Hallway stops, an office, hallway again: a map with regions of both kinds, and
    the likelihood of one more office stop."""
    labels = ("Office", "Classroom", "Hallway", "Room")
    topological_map = TopologicalMap(labels, table_prior, settings=FilterSettings(particles=1))
    hallway, office = {"Sign": 1, "Extinguisher": 1}, {"Chair": 2, "Monitor": 2, "Cabinet": 1}
    for x, objects in enumerate([hallway, hallway, office, office, hallway, hallway]):
        topological_map.observe((3.0 * x, 0.0, 0.0), objects)
    return topological_map, LabelPrior(labels, table_prior).likelihood(
        Sighting.of_counts(office))


def test_the_proposal_by_hand(office_map) -> None:
    topological_map, likelihood = office_map
    state: MapState = topological_map.particles[0].state
    new_node = state.node_count - 1
    candidates = np.arange(new_node - 1)
    normals = np.random.default_rng(0).standard_normal((64, 2))
    kernel = spatial_kernel(state, new_node, candidates, normals)
    # the map's label frequencies, node by node, one pseudo-node per label
    means = [np.array(list(topological_map.pose_label_distribution(j).values()))
             for j in range(state.node_count)]
    frequencies = (np.sum(means, axis=0) + 1.0) / (state.node_count + len(likelihood))
    semantic_ratios = SemanticRatios(topological_map.region_map, likelihood)
    assert semantic_ratios.frequencies == pytest.approx(frequencies)
    ratio = np.array([likelihood @ means[j] / (likelihood @ frequencies) for j in candidates])
    assert semantic_ratios.of_node[candidates] == pytest.approx(ratio)
    spatial = kernel / kernel.sum()
    # the labels choose only among the candidates the poses allow
    plausible = kernel >= PLAUSIBLE * kernel.max()
    assert 0 < plausible.sum() < len(candidates)
    semantic = np.where(plausible, kernel * ratio, 0.0)
    semantic /= semantic.sum()
    assert spatial_distribution(state, new_node, candidates, normals) == pytest.approx(spatial)
    found = semantic_distribution(state, new_node, semantic_ratios, candidates, normals)
    assert found == pytest.approx(semantic)
    assert found.sum() == pytest.approx(1.0)
    # the office stops (2, 3) gain against the hallway stops at the same distances
    office_stops = np.isin(candidates, [2, 3])
    assert np.all(ratio[office_stops] > 1.0) and np.all(ratio[~office_stops] < 1.0)
    assert found[office_stops].sum() > spatial[office_stops].sum()


def test_semantic_extras_are_at_places_the_spatial_draws_are_not() -> None:
    places = np.array([0, 0, 1, 2, 2, 3, 4])
    proposal = Proposal(np.array([0.3, 0.3, 0.1, 0.1, 0.1, 0.05, 0.05]))
    sizes = set()
    for seed in range(30):
        drawn = np.array([0, 3])  # places 0 and 2
        extras = semantic_extras(proposal, drawn, places, np.random.default_rng(seed), 2)
        sizes.add(len(extras))
        at = places[extras].tolist()
        assert not set(at) & {0, 2} and len(set(at)) == len(at)
    assert max(sizes) == 2
    assert len(semantic_extras(proposal, np.array([0]), places,
                               np.random.default_rng(0), 0)) == 0


def test_the_extras_take_nothing_from_the_spatial_filter_s_random_stream() -> None:
    """With a validator that measures nothing, no proposal can change a particle: the
    full filter and the spatial-only one must then draw the very same numbers."""
    tour = simulate_tour(1, DRIFT)

    def final_state(semantic_proposals: int) -> dict:
        topological_map = TopologicalMap(
            tour.labels, table_prior, seed=3,
            settings=replace(TWO_PROPOSALS, semantic_proposals=semantic_proposals),
            validator=lambda frame, old: None)
        for frame in tour.frames[:30]:
            topological_map.observe_frame(frame)
        return topological_map._filter.rng.bit_generator.state

    assert final_state(2) == final_state(0)


def test_proposals_hit_true_revisits_more_often_than_spatial_ones(monkeypatch) -> None:
    """On the states a drifting tour passes through, the chance that one draw of the
    semantic proposal is a revisit the data can confirm is above the spatial one's."""
    hits: dict[str, list[float]] = {"semantic": [], "spatial": []}
    real = filter_module.semantic_distribution
    tour = simulate_tour(0, DRIFT)
    truth = true_topology(tour.frames)

    def recording(state, new_node, node_labels, candidates, normals):
        confirmable = [m.target for m in tour.frames[new_node].relative
                       if truth[m.target] == truth[new_node]]
        semantic = real(state, new_node, node_labels, candidates, normals)
        if confirmable:
            hits["semantic"].append(float(semantic[confirmable].sum()))
            spatial = spatial_distribution(state, new_node, candidates, normals)
            hits["spatial"].append(float(spatial[confirmable].sum()))
        return semantic

    monkeypatch.setattr(filter_module, "semantic_distribution", recording)
    topological_map = TopologicalMap(tour.labels, table_prior, seed=0, settings=TWO_PROPOSALS)
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    assert len(hits["semantic"]) > 50
    assert fmean(hits["semantic"]) > 1.05 * fmean(hits["spatial"])


@pytest.mark.slow
def test_the_full_filter_is_not_worse_than_the_baseline_on_a_drifting_tour() -> None:
    """Tour 3 under strong drift with two proposals a step: a proposal whose semantic
    part chooses regions anywhere on the map loses the true topology with every filter
    seed here, while the spatial baseline keeps it (most of the mass on it) with two of
    three. The full filter must keep it with as many seeds."""
    tour = simulate_tour(3, DRIFT)

    def kept(settings: FilterSettings) -> int:
        return sum(score_tour(tour.frames, tour.labels, table_prior, settings,
                              seed=seed).mass_on_true_topology > 0.5 for seed in (0, 1, 2))

    baseline = kept(replace(TWO_PROPOSALS, semantic_proposals=0))
    assert baseline >= 2  # the loops can be found from the poses alone
    assert kept(TWO_PROPOSALS) >= baseline


@pytest.mark.parametrize("seed", range(6))
def test_a_proposal_draws_what_generator_choice_draws(seed: int) -> None:
    """The oracle is numpy's own ``choice(replace=False, p=...)``: the same generator
    state gives the same candidates, also when one candidate holds most of the mass (so
    rounds repeat) and some have none."""
    rng = np.random.default_rng(seed)
    probabilities = rng.random(40) ** 6
    probabilities[rng.integers(0, 40, 5)] = 0.0
    probabilities[seed] = 30.0
    probabilities /= probabilities.sum()
    proposal = Proposal(probabilities)
    for count in (1, 5, proposal.support):
        ours, numpy_s = np.random.default_rng(seed + 100), np.random.default_rng(seed + 100)
        drawn = proposal.draw(ours, count)
        np.testing.assert_array_equal(
            drawn, numpy_s.choice(40, size=count, replace=False, p=probabilities))
        assert len(set(drawn.tolist())) == count
        assert ours.random() == numpy_s.random()  # both used the same draws


def test_a_proposal_refuses_more_draws_than_its_support() -> None:
    proposal = Proposal(np.array([0.5, 0.0, 0.5]))
    with pytest.raises(InternalError, match="cannot draw 3 distinct candidates from 2"):
        proposal.draw(np.random.default_rng(0), 3)
