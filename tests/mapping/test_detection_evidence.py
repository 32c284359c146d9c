"""Detections with likelihoods as map input: a doubtful one moves a region's label less.

Oracle: the credal classifier called directly (``credal.labels.label_intervals``) on the
same ``ObjectEvidence``: a stop's likelihood is its point relative to the empty place's,
and a region's interval classifies its contents with every doubtful concept soft.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from credal.labels import label_intervals, region_labels
from credal.objects import ObjectEvidence
from mapping.dirichlet import conditioned, interval_point
from mapping.evidence import StopEvidence
from mapping.filter import FilterSettings
from mapping.label_prior import LabelPrior
from mapping.sighting import Sighting
from mapping.snapshot import SnapshotError
from mapping.topological_map import TopologicalMap
from ontology import default_ontology

ONTOLOGY = default_ontology()
LABELS = tuple(region_labels(ONTOLOGY))
SETTINGS = FilterSettings(particles=2)
DOUBT = (1.2, 2.0)


def prior_of(objects):
    return label_intervals(ONTOLOGY, objects).intervals


def oracle_likelihood(objects) -> np.ndarray:
    """The point of the classifier's answer relative to the empty place's, normalised."""
    def point(query):
        bounds = np.array([label_intervals(ONTOLOGY, query).intervals[k] for k in LABELS])
        lower, upper = conditioned(bounds)
        return interval_point(lower, upper)

    ratio = point(objects) / point({})
    return ratio / ratio.sum()


def office(likelihood: tuple[float, float] | None) -> list[ObjectEvidence]:
    return [ObjectEvidence(name, likelihood)
            for name in ("Chair", "Chair", "Table", "Monitor", "Cabinet")]


def one_region_map(*stops) -> TopologicalMap:
    """Stops 0.5 m apart (one region unless the objects argue otherwise)."""
    topological_map = TopologicalMap(LABELS, prior_of, seed=3, settings=SETTINGS)
    for i, objects in enumerate(stops):
        topological_map.observe((0.5 * i, 0.0, 0.0), objects)
    return topological_map


def distance_from_uniform(distribution: dict[str, float]) -> float:
    return float(np.abs(np.array(list(distribution.values())) - 1 / len(LABELS)).sum())


def test_a_stop_is_read_with_its_detections_likelihoods() -> None:
    prior = LabelPrior(LABELS, prior_of)
    for likelihood in (None, DOUBT):
        detections = office(likelihood)
        evidence = StopEvidence.read(Sighting.of(detections), prior)
        np.testing.assert_allclose(evidence.likelihood, oracle_likelihood(detections),
                                   rtol=1e-12)


def test_a_region_keeps_its_concepts_doubt_and_its_interval_classifies_it() -> None:
    """Seen only doubtfully, a concept stays doubtful in the region's contents (its most
    confident detection's bounds); seen surely once, it is sure."""
    first = [ObjectEvidence("Chair"), ObjectEvidence("Monitor", DOUBT)]
    second = [ObjectEvidence("Chair", DOUBT), ObjectEvidence("Chair", (1.5, 4.0)),
              ObjectEvidence("Monitor", (1.1, 1.5))]
    topological_map = one_region_map(first, second)
    (region,) = topological_map.regions()
    assert region.objects == {"Chair": 2, "Monitor": 1}
    assert sorted((e.label, e.likelihood) for e in region.evidence) == [
        ("Chair", None), ("Chair", None), ("Monitor", DOUBT)]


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


def test_a_doubtful_office_stays_an_office_closer_to_uniform() -> None:
    """Doubt about every piece of an office's furniture weakens what it says without
    turning it into a classroom: its likelihood, relative to the empty place, still
    favours Office."""
    sure, doubtful = one_region_map(office(None)), one_region_map(office(DOUBT))
    assert sure.regions()[0].label == doubtful.regions()[0].label == "Office"
    assert distance_from_uniform(doubtful.label_distribution(0)) < \
        distance_from_uniform(sure.label_distribution(0))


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


def test_a_snapshot_whose_doubtful_sighting_does_not_count_as_its_frame_is_refused() -> None:
    data = one_region_map(office(DOUBT)).snapshot().decode()
    broken = data.replace(f'["Chair",[{DOUBT[0]},{DOUBT[1]}]],', "", 1)
    assert broken != data
    with pytest.raises(SnapshotError, match="regions.*does not count as its frame"):
        TopologicalMap.restore(broken.encode(), LABELS, prior_of)


def test_a_malformed_detection_is_refused_and_changes_nothing() -> None:
    topological_map = one_region_map(office(None))
    before = topological_map.snapshot()
    with pytest.raises(ValueError, match="detection 1 .*'Chair'.*likelihood"):
        topological_map.observe((0.5, 0.0, 0.0), [ObjectEvidence("Chair"),
                                                  ObjectEvidence("Chair", (3.0, 1.0))])
    assert topological_map.snapshot() == before
