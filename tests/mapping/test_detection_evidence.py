"""Detections with likelihoods as map input: a doubtful one moves a region's label less.

Oracle: the credal classifier called directly (``credal.labels.label_intervals``) on the
same ``ObjectEvidence``, turned into IDM pseudo-counts by ``mapping.dirichlet``; the
region's credal part must be exactly those pseudo-counts (``LabelPrior.evidence`` clips
at the prior share, so the oracle does too).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from credal.labels import label_intervals, region_labels
from credal.objects import ObjectEvidence
from mapping.dirichlet import DEFAULT_STRENGTH, pseudo_counts
from mapping.filter import FilterSettings
from mapping.snapshot import SnapshotError
from mapping.topological_map import TopologicalMap
from ontology import default_ontology

ONTOLOGY = default_ontology()
LABELS = tuple(region_labels(ONTOLOGY))
SETTINGS = FilterSettings(particles=2)
DOUBT = (1.2, 2.0)


def prior_of(objects):
    return label_intervals(ONTOLOGY, objects).intervals


def oracle_alpha(objects) -> np.ndarray:
    """s/K + max(α(objects) - s/K, 0): what one region holding ``objects`` must have."""
    base = DEFAULT_STRENGTH / len(LABELS)
    alpha = pseudo_counts(label_intervals(ONTOLOGY, objects).intervals, LABELS)
    return base + np.maximum(alpha - base, 0.0)


def office(likelihood: tuple[float, float] | None) -> list[ObjectEvidence]:
    return [ObjectEvidence(name, likelihood)
            for name in ("Chair", "Chair", "Table", "Monitor", "Cabinet")]


def one_region_map(*stops) -> TopologicalMap:
    """Stops 0.5 m apart (one region unless the objects argue otherwise)."""
    topological_map = TopologicalMap(LABELS, prior_of, seed=3, settings=SETTINGS)
    for i, objects in enumerate(stops):
        topological_map.observe((0.5 * i, 0.0, 0.0), objects)
    return topological_map


def only_region(topological_map: TopologicalMap):
    regions = [r for p in topological_map.particles for r in p.regions.values()]
    assert len({r.id for r in regions}) == 1
    return regions[0]


def distance_from_uniform(distribution: dict[str, float]) -> float:
    return float(np.abs(np.array(list(distribution.values())) - 1 / len(LABELS)).sum())


def test_a_region_s_credal_part_is_the_classification_of_its_detections() -> None:
    detections = office(DOUBT)
    region = only_region(one_region_map(detections))
    np.testing.assert_allclose(region.alpha, oracle_alpha(detections), rtol=1e-12)
    assert region.objects == {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1}
    assert region.likelihoods["Chair"] == (DOUBT, DOUBT)


@pytest.mark.parametrize(("names", "label"), [
    (("Sign", "Extinguisher"), "Hallway"),
    (("Board", "Chair", "Chair"), "Classroom"),
])
def test_doubtful_detections_leave_the_label_closer_to_uniform_than_sure_ones(
    names: tuple[str, ...], label: str
) -> None:
    """Sure, fairly sure (ratio 2..5) and doubtful (1.2..2) sightings at two stops."""
    distances = []
    for likelihood in (None, (2.0, 5.0), DOUBT):
        detections = [ObjectEvidence(name, likelihood) for name in names]
        labels = one_region_map(detections, detections).label_distribution(0)
        assert max(labels, key=labels.get) == label
        distances.append(distance_from_uniform(labels))
    assert distances[0] > distances[1] > distances[2]


def test_doubting_the_object_that_tells_an_office_from_a_classroom_leans_to_classroom(
) -> None:
    """Not every doubt flattens: the classifier reads a doubtful cabinet as maybe no
    cabinet, and without one chairs and a table say classroom. The map follows it."""
    sure, doubtful = one_region_map(office(None)), one_region_map(office(DOUBT))
    assert sure.regions()[0].label == "Office"
    assert doubtful.regions()[0].label == "Classroom"


def test_per_concept_the_stop_with_the_largest_count_is_kept_with_its_likelihoods() -> None:
    first = [ObjectEvidence("Chair"), ObjectEvidence("Monitor", DOUBT)]
    second = [ObjectEvidence("Chair", DOUBT), ObjectEvidence("Chair", (1.5, 4.0)),
              ObjectEvidence("Monitor")]  # a tie on Monitor: the first stop's stays
    region = only_region(one_region_map(first, second))
    kept = [ObjectEvidence("Chair", DOUBT), ObjectEvidence("Chair", (1.5, 4.0)),
            ObjectEvidence("Monitor", DOUBT)]
    assert region.objects == {"Chair": 2, "Monitor": 1}
    np.testing.assert_allclose(region.alpha, oracle_alpha(kept), rtol=1e-12)


def test_sure_detections_are_exactly_their_counts() -> None:
    counts = one_region_map({"Chair": 2, "Board": 1}, {"Chair": 1, "Door": 1})
    sure = one_region_map([ObjectEvidence("Board"), ObjectEvidence("Chair"),
                           ObjectEvidence("Chair")],
                          [ObjectEvidence("Door"), ObjectEvidence("Chair")])
    # the whole state (frames, prior cache, particles) is the same, up to key order
    assert json.loads(sure.snapshot()) == json.loads(counts.snapshot())


def test_a_snapshot_keeps_the_likelihoods_and_continues_like_the_full_run() -> None:
    stops = [office(DOUBT), [ObjectEvidence("Chair", (0.5, 3.0))], {"Chair": 3}]
    full = one_region_map(*stops)
    partial = one_region_map(*stops[:2])
    restored = TopologicalMap.restore(partial.snapshot(), LABELS, prior_of)
    restored.observe((1.0, 0.0, 0.0), stops[2])
    assert restored.snapshot() == full.snapshot()
    assert restored.label_distribution(0) == full.label_distribution(0)


def test_a_snapshot_with_likelihoods_that_do_not_match_its_counts_is_refused() -> None:
    data = one_region_map(office(DOUBT)).snapshot().decode()
    broken = data.replace(f'"Chair":[[{DOUBT[0]},{DOUBT[1]}],[{DOUBT[0]},{DOUBT[1]}]]',
                          f'"Chair":[[{DOUBT[0]},{DOUBT[1]}]]', 1)
    assert broken != data
    with pytest.raises(SnapshotError, match=r"particles\[0\].*likelihoods"):
        TopologicalMap.restore(broken.encode(), LABELS, prior_of)


def test_a_malformed_detection_is_refused_and_changes_nothing() -> None:
    topological_map = one_region_map(office(None))
    before = topological_map.snapshot()
    with pytest.raises(ValueError, match="detection 1 .*'Chair'.*likelihood"):
        topological_map.observe((0.5, 0.0, 0.0), [ObjectEvidence("Chair"),
                                                  ObjectEvidence("Chair", (3.0, 1.0))])
    assert topological_map.snapshot() == before
