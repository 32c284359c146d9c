"""The bundled sample tour (``api/sample/tour.json``): it is the simulator's default tour,
and the map over the bundled ontology's region labels gets it right against ground truth."""

from __future__ import annotations

import json

import pytest

from api.sample.generate import TOUR_PATH, sample_tour_json
from credal.labels import label_intervals, region_labels
from mapping.filter import FilterSettings
from mapping.language import parse
from mapping.metrics import TourScore, score_tour
from mapping.simulator import simulate_tour
from ontology import default_ontology

#: The whole bundled tour simulated and mapped.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def bundled() -> dict:
    return json.loads(TOUR_PATH.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def scores(bundled: dict) -> tuple[TourScore, TourScore]:
    """(full filter, baseline without semantic proposals) on the sample tour."""
    ontology = default_ontology()
    labels = tuple(region_labels(ontology))

    def prior_of(objects):
        return label_intervals(ontology, objects).intervals

    frames = simulate_tour(bundled["seed"]).frames
    return tuple(score_tour(frames, labels, prior_of, FilterSettings(), seed=bundled["seed"],
                            semantic=semantic) for semantic in (True, False))


def test_the_bundled_tour_is_the_simulator_s_tour(bundled: dict) -> None:
    assert bundled == json.loads(json.dumps(sample_tour_json(bundled["seed"])))
    truth = {item["label"] for item in bundled["truth"]}
    assert truth <= set(region_labels(default_ontology()))  # labels a map can output


def test_the_descriptions_are_readable(bundled: dict) -> None:
    texts = [o["label_text"] for o in bundled["observations"] if "label_text" in o]
    assert texts
    for text in texts:
        parse(text)


def test_labels_regions_and_topology_on_the_sample_tour(scores) -> None:
    full, _ = scores
    assert full.label_accuracy >= 0.9
    assert full.region_jaccard >= 0.85
    assert full.mass_on_true_topology >= 0.9


def test_semantic_proposals_match_the_baseline_on_the_sample_tour(scores) -> None:
    # Every revisit has a measurement to the latest visit and drift stays within the
    # gate, so spatial proposals alone find the loops: the topology leaves the semantic
    # proposals no room to win, and they must not lose.
    full, baseline = scores
    assert baseline.mass_on_true_topology >= 0.9
    assert full.mass_on_true_topology >= baseline.mass_on_true_topology - 1e-3
    assert full.region_jaccard >= baseline.region_jaccard
