"""Language evidence on the map: the region's Dirichlet is its credal part plus the
language's pseudo-counts, anchored to nodes so that it follows regions through merges."""

from __future__ import annotations

import numpy as np
import pytest

from mapping.filter import FilterSettings
from mapping.frame import RelativeMeasurement
from mapping.language import LabelEvidence
from mapping.language_anchoring import AnchoredEvidence, language_counts
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

LABELS = ("Office", "Classroom", "Hallway", "Room")
HALLWAY = {"Sign": 1, "Extinguisher": 1}
OFFICE = {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
STOPS = [HALLWAY, HALLWAY, OFFICE, OFFICE, HALLWAY]


def walked(stops: list[dict[str, int]]) -> TopologicalMap:
    """A straight walk, 10 m a stop, no loop closures."""
    topological_map = TopologicalMap(LABELS, table_prior, seed=1,
                                     settings=FilterSettings(particles=3))
    for i, objects in enumerate(stops):
        topological_map.observe((10.0 * i, 0.0, 0.0), objects)
    return topological_map


def vector(named: dict[str, float]) -> np.ndarray:
    return np.array([named[label] for label in LABELS])


def test_evidence_adds_its_pseudo_counts_to_the_region() -> None:
    topological_map = walked(STOPS)
    office = next(r for r in topological_map.regions() if r.nodes == (2, 3))
    hallway = next(r for r in topological_map.regions() if 0 in r.nodes)
    credal = vector(topological_map.dirichlet(office.id))
    untouched = topological_map.label_distribution(hallway.id)
    topological_map.set_language_evidence([LabelEvidence(office.id, "Classroom", 6.0),
                                           LabelEvidence(office.id, "Office", 1.5)])
    expected = credal + np.array([1.5, 6.0, 0.0, 0.0])
    np.testing.assert_allclose(vector(topological_map.dirichlet(office.id)), expected)
    np.testing.assert_allclose(vector(topological_map.label_distribution(office.id)),
                               expected / expected.sum())
    assert topological_map.label_distribution(hallway.id) == pytest.approx(untouched)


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


def test_evidence_split_between_regions_goes_by_anchor_nodes() -> None:
    """Anchored to nodes 1..3 while node 1 is in region 0 and nodes 2, 3 in region 1:
    one third of the weight each node."""
    counts = language_counts([0, 0, 1, 1], [AnchoredEvidence((1, 2, 3), 1, 3.0),
                                            AnchoredEvidence((0,), 2, 1.0)], len(LABELS))
    np.testing.assert_allclose(counts[0], [0.0, 1.0, 1.0, 0.0])
    np.testing.assert_allclose(counts[1], [0.0, 2.0, 0.0, 0.0])


def test_evidence_follows_its_nodes_into_the_region_that_holds_them_later() -> None:
    """Hallway, office, then hallway stops, the language naming the later corridor; later
    stops (one measured back at stop 1) move and merge regions: the evidence stays with
    its nodes, all of its weight, and only the language part changes."""
    topological_map = walked([HALLWAY, HALLWAY, OFFICE, HALLWAY, HALLWAY])
    later = topological_map.region_of_pose(4)
    topological_map.set_language_evidence([LabelEvidence(later.id, "Hallway", 3.0)])
    for k in range(4):
        topological_map.observe((10.0 * (5 + k), 0.0, 0.0), HALLWAY,
                                [RelativeMeasurement(1, (0.0, 0.0, 0.0), (0.1, 0.1, 0.05))]
                                if k == 0 else None)
    regions = topological_map.region_map
    anchor = topological_map.language_evidence[0].nodes
    share = {r: sum(regions.region[n] == r for n in anchor) / len(anchor) for r in regions.ids}
    with_language = {r: regions.dirichlet(r) for r in regions.ids}
    for region in regions.ids:
        language = regions.language(region)
        assert (0.0 if language is None else language[2]) == pytest.approx(3.0 * share[region])
    topological_map.set_language_evidence([])
    for region in regions.ids:
        added = with_language[region] - regions.dirichlet(region)
        np.testing.assert_allclose(added, [0.0, 0.0, 3.0 * share[region], 0.0], atol=1e-12)
    assert sum(share.values()) == pytest.approx(1.0)
