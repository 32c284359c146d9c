"""The map with the real credal classifier as its prior source (default ontology)."""

from __future__ import annotations

import numpy as np
import pytest

from credal.classify import classify
from mapping.dirichlet import DEFAULT_STRENGTH, pseudo_counts
from mapping.filter import FilterSettings
from mapping.label_prior import LabelPrior
from mapping.metrics import score_tour
from mapping.sighting import Sighting
from mapping.simulator import SimulationSettings, simulate_tour
from ontology import default_ontology

LABELS = ("Office", "Classroom", "Hallway")


@pytest.fixture(scope="module")
def prior_of():
    ontology = default_ontology()

    def prior(objects):
        intervals = classify(ontology, objects).intervals
        return {label: intervals[label] for label in LABELS}

    return prior


@pytest.mark.parametrize(("objects", "label"), [
    ({"Chair": 2, "Table": 1, "Monitor": 2, "Cabinet": 1, "Door": 1}, "Office"),
    ({"Chair": 4, "Table": 2, "Board": 1}, "Classroom"),
    ({"Sign": 1, "Extinguisher": 1}, "Hallway"),
])
def test_the_classifier_s_intervals_become_a_dirichlet_for_the_right_label(
    prior_of, objects, label
) -> None:
    alpha = pseudo_counts(prior_of(objects), LABELS)
    assert LABELS[int(alpha.argmax())] == label
    # the classifier's upper bounds sum below one: conditioned, every lower bound 0 gives
    # mean width 1/K, so the total strength is s K
    assert alpha.sum() == pytest.approx(DEFAULT_STRENGTH * len(LABELS))
    # and the map's credal point of the sighting is the Dirichlet's mean
    point = LabelPrior(LABELS, prior_of).point(Sighting.of_counts(objects))
    np.testing.assert_allclose(point, alpha / alpha.sum())


def test_a_tour_with_the_real_classifier(prior_of) -> None:
    settings = SimulationSettings(width=12.0, height=6.0, rooms=("Office", "Classroom", "Office"))
    tour = simulate_tour(1, settings)
    score = score_tour(tour.frames, LABELS, prior_of, FilterSettings(particles=10), seed=2)
    assert score.mass_on_true_topology > 0.8
    assert score.label_accuracy > 0.8
    assert score.ate < 0.5 * score.odometry_ate
