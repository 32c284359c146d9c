"""Language evidence on the map: Dirichlet α = credal part + language part, anchored to
nodes so that it follows regions through particles and merges."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.frame import RelativeMeasurement
from mapping.label_prior import LabelPrior
from mapping.language import LabelEvidence
from mapping.language_anchoring import AnchoredEvidence, apply_language
from mapping.particle import Particle
from mapping.regions import add_node, choose_region, join
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap
from tests.support.simulated_maps import straight_walk

LABELS = ("Office", "Classroom", "Hallway", "Room")
HALLWAY = {"Sign": 1, "Extinguisher": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
PRIOR = LabelPrior(LABELS, table_prior)
STOPS = [HALLWAY, HALLWAY, OFFICE, OFFICE, HALLWAY]


def walked(stops: list[dict[str, int]]) -> TopologicalMap:
    return straight_walk(LABELS, stops)


def credal_alpha(stops: list[dict[str, int]]) -> np.ndarray:
    """The oracle: the region's credal part, the IDM base plus the evidence of all the
    region's objects (per concept the largest count seen at one stop)."""
    objects: dict[str, int] = {}
    for stop in stops:
        for name, count in stop.items():
            objects[name] = max(objects.get(name, 0), count)
    return PRIOR.base + PRIOR.evidence(objects)


def dirichlet_mean(alpha: np.ndarray) -> dict[str, float]:
    return dict(zip(LABELS, alpha / alpha.sum(), strict=True))


def test_evidence_adds_its_pseudo_counts_to_the_region() -> None:
    topological_map = walked(STOPS)
    office = next(r for r in topological_map.regions() if r.nodes == (2, 3))
    assert topological_map.label_distribution(office.id) == pytest.approx(
        dirichlet_mean(credal_alpha(STOPS[2:4])))
    topological_map.set_language_evidence([LabelEvidence(office.id, "Classroom", 6.0),
                                           LabelEvidence(office.id, "Office", 1.5)])
    expected = credal_alpha(STOPS[2:4]) + np.array([1.5, 6.0, 0.0, 0.0])
    assert topological_map.label_distribution(office.id) == pytest.approx(
        dirichlet_mean(expected))
    hallway = next(r for r in topological_map.regions() if r.nodes == (0, 1))
    assert topological_map.label_distribution(hallway.id) == pytest.approx(
        dirichlet_mean(credal_alpha(STOPS[:2])))  # other regions untouched


def test_replacing_evidence_undoes_the_old() -> None:
    topological_map = walked(STOPS)
    untouched = topological_map.to_json()
    first = topological_map.regions()[0].id
    last = topological_map.regions()[-1].id
    topological_map.set_language_evidence([LabelEvidence(first, "Office", 5.0)])
    topological_map.set_language_evidence([LabelEvidence(last, "Room", 2.0)])
    only_second = walked(STOPS)
    only_second.set_language_evidence([LabelEvidence(last, "Room", 2.0)])
    assert topological_map.to_json() == only_second.to_json()
    topological_map.set_language_evidence([])
    assert topological_map.to_json() == untouched


@pytest.mark.parametrize(("item", "message"), [
    (LabelEvidence(99, "Office", 1.0), "no region 99"),
    (LabelEvidence(0, "Kitchen", 1.0), "Kitchen"),
    (LabelEvidence(0, "Office", -1.0), "non-negative"),
])
def test_bad_evidence_is_refused_and_changes_nothing(item, message) -> None:
    topological_map = walked(STOPS)
    topological_map.set_language_evidence([LabelEvidence(0, "Hallway", 1.0)])
    before, language = topological_map.to_json(), topological_map.language_evidence
    with pytest.raises(ValueError, match=message):
        topological_map.set_language_evidence([LabelEvidence(0, "Office", 3.0), item])
    assert topological_map.to_json() == before
    assert topological_map.language_evidence == language


def test_evidence_follows_a_region_merge() -> None:
    particle = Particle()
    for objects in [HALLWAY, OFFICE, HALLWAY, HALLWAY]:
        add_node(particle, choose_region(particle, objects, PRIOR, 3.0, 6.0), objects, PRIOR)
    assert particle.node_region == [0, 1, 2, 2]
    evidence = [AnchoredEvidence((2, 3), 2, 4.0), AnchoredEvidence((0,), 0, 1.0)]
    apply_language(particle, evidence, len(LABELS))
    credal = credal_alpha([HALLWAY, HALLWAY, HALLWAY])
    join(particle, 0, 3, PRIOR)  # a loop closure: region 2 merges into region 0
    assert particle.node_region == [0, 1, 0, 0] and 2 not in particle.regions
    merged = particle.regions[0]
    np.testing.assert_allclose(merged.language, [1.0, 0.0, 4.0, 0.0])
    np.testing.assert_allclose(merged.label_distribution,
                               (credal + merged.language) / (credal.sum() + 5.0))
    assert particle.regions[1].language is None  # the office got nothing


def test_evidence_split_between_regions_goes_by_anchor_nodes() -> None:
    particle = Particle()
    for objects in [HALLWAY, HALLWAY, OFFICE, OFFICE]:
        add_node(particle, choose_region(particle, objects, PRIOR, 3.0, 6.0), objects, PRIOR)
    # anchored to a region another particle drew as nodes 1..3: 1 of 3 nodes in region 0
    apply_language(particle, [AnchoredEvidence((1, 2, 3), 1, 3.0)], len(LABELS))
    np.testing.assert_allclose(particle.regions[0].language, [0.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(particle.regions[1].language, [0.0, 2.0, 0.0, 0.0])


def test_evidence_on_the_map_moves_with_a_loop_closure() -> None:
    """Hallway, office, hallway, then a stop measured to be back at stop 1: the particles
    that accept the closure merge the hallways and carry the evidence into the merger."""
    topological_map = walked([HALLWAY, HALLWAY, OFFICE, HALLWAY])
    later = next(r for r in topological_map.regions() if r.nodes == (3,))
    topological_map.set_language_evidence([LabelEvidence(later.id, "Hallway", 3.0)])
    topological_map.observe((3.0, 0.0, 0.0), HALLWAY,
                            [RelativeMeasurement(1, (0.0, 0.0, 0.0), (0.1, 0.1, 0.05))])
    merged = [p for p in topological_map.particles if p.node_region[1] == p.node_region[3]]
    assert merged  # the measurement is exact: the closure is taken
    for particle in topological_map.particles:
        region = particle.region_of(3)
        assert region.language is not None and region.language[2] == pytest.approx(3.0)
        assert sum(r.language.sum() for r in particle.regions.values()
                   if r.language is not None) == pytest.approx(3.0)
