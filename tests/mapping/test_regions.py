"""Region segmentation: label continuity, blips, and merging when a loop closure joins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapping.filter import FilterSettings
from mapping.frame import RelativeMeasurement
from mapping.label_prior import LabelPrior
from mapping.particle import Particle
from mapping.regions import DECISIVE_ODDS, add_node, choose_region, join, region_label
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

LABELS = ("Office", "Classroom", "Hallway", "Room")
HALLWAY = {"Sign": 1, "Extinguisher": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
PRIOR = LabelPrior(LABELS, table_prior)


def segmented(stops: list[dict[str, int]]) -> Particle:
    """A particle whose nodes were put in regions one after another, 3 m apart."""

    particle = Particle()
    for objects in stops:
        region = choose_region(particle, objects, PRIOR, 3.0, 6.0)
        add_node(particle, region, objects, PRIOR)
    return particle


def test_a_decisive_change_of_label_starts_a_region_and_ambiguity_continues() -> None:
    particle = segmented([HALLWAY, {}, {"Door": 1}, OFFICE, {"Door": 1}, HALLWAY])
    assert particle.node_region == [0, 0, 0, 1, 1, 2]
    assert LABELS[region_label(particle.regions[0])] == "Hallway"
    assert LABELS[region_label(particle.regions[1])] == "Office"


def test_a_one_stop_blip_does_not_split_the_area() -> None:
    # a spurious chair in a hallway: undecided one-stop region, then back to the hallway
    particle = segmented([HALLWAY, HALLWAY, {"Chair": 1}, HALLWAY, HALLWAY])
    assert particle.node_region == [0, 0, 1, 0, 0]
    assert particle.regions[0].nodes == [0, 1, 3, 4]


def test_region_dirichlet_is_the_credal_prior_of_all_its_objects() -> None:
    # one place: a chair seen at one stop and a monitor at the next are both in it, and
    # seeing the chair again adds nothing
    particle = Particle()
    region = particle.new_region(PRIOR.base)
    for objects in [{"Chair": 1}, {"Monitor": 1}, {}, {"Chair": 1}]:
        add_node(particle, region, objects, PRIOR)
    expected = PRIOR.base + PRIOR.evidence({"Chair": 1, "Monitor": 1})
    np.testing.assert_allclose(region.alpha, expected)
    assert not np.allclose(expected, PRIOR.base + PRIOR.evidence({"Chair": 1}))


def test_closure_merges_two_regions_of_the_same_kind_into_the_older() -> None:
    particle = segmented([HALLWAY, OFFICE, HALLWAY, HALLWAY])
    assert particle.node_region == [0, 1, 2, 2]
    join(particle, 0, 3, PRIOR)
    assert particle.node_region == [0, 1, 0, 0]
    assert sorted(particle.regions) == [0, 1]
    assert particle.regions[0].nodes == [0, 2, 3]
    np.testing.assert_allclose(particle.regions[0].alpha, PRIOR.base + PRIOR.evidence(HALLWAY))


def test_closure_between_decided_different_labels_keeps_regions_apart() -> None:
    particle = segmented([HALLWAY, OFFICE, OFFICE])
    join(particle, 0, 2, PRIOR)
    assert particle.node_region == [0, 1, 1]
    assert sorted(particle.regions) == [0, 1]


def test_loop_closure_in_the_filter_merges_the_regions() -> None:
    """Hallway -> office -> back to the same hallway stop, with a measured closure."""
    topological_map = TopologicalMap(LABELS, table_prior, seed=0,
                                     settings=FilterSettings(particles=3))
    topological_map.observe((0.0, 0.0, 0.0), HALLWAY)
    topological_map.observe((0.0, 3.0, math.pi / 2), OFFICE)
    topological_map.observe((0.0, 0.0, -math.pi / 2), HALLWAY)
    before = topological_map.regions()
    info = topological_map.observe(
        (3.0, 0.0, 0.0), HALLWAY)  # walks on: still the new hallway region, no closure
    assert info.closure_probability == {}
    assert len(before) == 3
    topological_map.observe(
        (0.0, 0.0, math.pi), HALLWAY,
        [RelativeMeasurement(0, (0.0, 0.0, math.pi), (0.1, 0.1, 0.05))])
    assert [r.nodes for r in topological_map.regions()] == [(0, 2, 3, 4), (1,)]
    assert topological_map.topology_mass() == {(0, 1, 2, 3, 0): pytest.approx(1.0)}
    office = topological_map.label_distribution(1)
    assert max(office, key=office.__getitem__) == "Office"


def test_the_likelihood_ratio_splits_a_hallway_from_an_office_and_not_a_door() -> None:
    """With the credal classifier: a hallway stop (sign, extinguisher) after an office
    starts a region, a lone door after it does not. Oracle: Λ = max a / (a · m) from
    the classifier's points, m the office region's Dirichlet mean α(office) / Σ α."""
    from credal.labels import label_intervals, region_labels
    from ontology import default_ontology

    ontology = default_ontology()
    labels = tuple(region_labels(ontology))
    prior = LabelPrior(labels, lambda objects: label_intervals(ontology, objects).intervals)
    office = {"Chair": 2, "Table": 1, "Monitor": 2, "Cabinet": 1, "Door": 1}
    hallway, lone_door = {"Sign": 1, "Extinguisher": 1}, {"Door": 1}
    office_alpha, hallway_alpha = (prior.base + prior.evidence(o) for o in (office, hallway))
    a = prior.point(hallway)
    assert float(a.max() / a.dot(office_alpha / office_alpha.sum())) >= DECISIVE_ODDS
    hallway_mean = hallway_alpha / hallway_alpha.sum()
    door = prior.point(lone_door)
    assert float(door.max() / door.dot(hallway_mean)) < DECISIVE_ODDS
    particle = Particle()
    for objects in (office, office, hallway, lone_door, hallway):
        region = choose_region(particle, objects, prior, 3.0, 6.0)
        add_node(particle, region, objects, prior)
    assert particle.node_region == [0, 0, 1, 1, 1]
