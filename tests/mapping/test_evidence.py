"""The evidence model: a stop's likelihood relative to the empty sighting, the presence
likelihood of a region's concepts (against its closed form), robust contents, and the
labels of regions seen partially or with a spurious object (bundled ontology)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from credal.labels import label_intervals, region_labels
from mapping.evidence import (
    Contents,
    EvidenceSettings,
    StopEvidence,
    label_distribution,
    presence_likelihood,
    quantised,
    robust_sighting,
)
from mapping.label_prior import EMPTY, LabelPrior
from mapping.posterior import UNKNOWN, most_probable_label
from mapping.regions import Regions
from mapping.sighting import Sighting
from ontology import default_ontology

ONTOLOGY = default_ontology()
LABELS = tuple(region_labels(ONTOLOGY))
SETTINGS = EvidenceSettings()


@pytest.fixture(scope="module")
def prior() -> LabelPrior:
    return LabelPrior(LABELS, lambda objects: label_intervals(ONTOLOGY, objects).intervals)


def contents_of(prior: LabelPrior, stops: list[dict[str, int]]) -> Contents:
    contents = Contents(len(LABELS))
    for objects in stops:
        contents = contents.plus(StopEvidence.read(Sighting.of_counts(objects), prior))
    return contents


@pytest.mark.parametrize(("seen", "stops"), [(0, 1), (1, 1), (1, 2), (1, 20), (2, 20),
                                             (5, 20), (3, 3)])
def test_presence_likelihood_against_its_integral(seen: int, stops: int) -> None:
    """Present: visibility uniform on [0, 1], integrated numerically; absent: spurious
    sightings, a binomial."""
    eps = SETTINGS.spurious_rate
    present, _ = integrate.quad(lambda v: stats.binom.pmf(seen, stops, v), 0.0, 1.0)
    absent = stats.binom.pmf(seen, stops, eps)
    assert presence_likelihood(seen, stops, eps) == pytest.approx(present / absent, rel=1e-6)


def test_one_sighting_among_many_stops_is_doubted_and_many_are_sure() -> None:
    eps = SETTINGS.spurious_rate
    assert presence_likelihood(1, 1, eps) == pytest.approx(SETTINGS.sure_likelihood)
    assert quantised(presence_likelihood(1, 1, eps), SETTINGS) is None  # one stop: sure
    assert presence_likelihood(1, 20, eps) < 1.0  # once in twenty: more likely spurious
    assert presence_likelihood(4, 20, eps) > SETTINGS.sure_likelihood
    assert quantised(presence_likelihood(1, 20, eps), SETTINGS) == 1.0
    assert quantised(12.0, SETTINGS) == 10.0
    assert quantised(1e6, SETTINGS) is None
    with pytest.raises(ValueError, match="seen at 3 of 2"):
        presence_likelihood(3, 2, eps)


def test_the_empty_sighting_is_uniform_and_only_its_likelihood_cancels_the_bias(prior) -> None:
    """The ontology's answer for nothing seen favours Classroom (fewer conjuncts): the
    point keeps that bias, the likelihood relative to it does not."""
    point = prior.point(EMPTY)
    assert LABELS[int(np.argmax(point))] == "Classroom" and point.max() > 0.5
    np.testing.assert_allclose(prior.likelihood(EMPTY), np.full(len(LABELS), 1 / len(LABELS)))
    # by hand: the likelihood is the ratio of points, normalised
    sighting = Sighting.of_counts({"Sign": 1, "Door": 1})
    ratio = prior.point(sighting) / point
    np.testing.assert_allclose(prior.likelihood(sighting), ratio / ratio.sum())
    assert LABELS[int(np.argmax(prior.likelihood(sighting)))] == "Hallway"


def corridor(rng: np.random.Generator, length: int) -> list[dict[str, int]]:
    """Corridor stops with one or two of a corridor's objects (and doors) each."""
    stops = []
    for _ in range(length):
        names = rng.choice(["Sign", "Extinguisher", "Switchbox", "Door"],
                           size=int(rng.integers(1, 3)), replace=False)
        stops.append({str(n): 1 for n in names})
    return stops


def test_a_corridor_with_one_spurious_table_among_twenty_stops_stays_hallway(prior) -> None:
    stops = corridor(np.random.default_rng(4), 20)
    stops[10] = {**stops[10], "Table": 1}
    regions = Regions(prior)
    for k, objects in enumerate(stops):
        regions.observe(StopEvidence.read(Sighting.of_counts(objects), prior),
                        (3.0 * k, 0.0, 0.0), {})
    assert len(regions.ids) == 1, regions.region
    (region,) = regions.ids
    distribution = dict(zip(LABELS, regions.label_distribution(region), strict=True))
    assert most_probable_label(distribution) == "Hallway"
    # the table is soft evidence in the region's contents: seen at one stop of twenty
    table = [b for name, b in regions.sighting(region).instances if name == "Table"]
    assert table == [(1.0, 1.0)]


@pytest.mark.parametrize("office", [
    [{"Chair": 1, "Table": 1, "Monitor": 1, "Door": 1}],
    [{"Chair": 1, "Table": 1, "Monitor": 1, "Door": 1}, {"Chair": 2, "Monitor": 1},
     {"Table": 1, "Monitor": 1, "Chair": 1}],
])
def test_an_office_whose_cabinet_no_stop_saw_is_still_an_office(prior, office) -> None:
    """A desk (a table and a chair) and a monitor: the conjunctive ontology's Office also
    wants a cabinet, and the union alone classifies Classroom; the stops' likelihoods
    relative to the empty place carry the office through."""
    union = contents_of(prior, office).union_sighting
    assert LABELS[int(np.argmax(prior.point(union)))] == "Classroom"
    distribution = label_distribution(contents_of(prior, office), prior, SETTINGS)
    assert LABELS[int(np.argmax(distribution))] == "Office"


def test_whole_rooms_and_corridors_read_as_what_they_are(prior) -> None:
    cases = {
        "Classroom": [{"Chair": 4, "Table": 2, "Board": 1, "Door": 1}, {"Chair": 3, "Table": 1}],
        "Office": [{"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1}],
        "Hallway": [{"Sign": 1, "Door": 1}, {"Extinguisher": 1, "Switchbox": 1}],
    }
    for label, stops in cases.items():
        distribution = label_distribution(contents_of(prior, stops), prior, SETTINGS)
        assert LABELS[int(np.argmax(distribution))] == label, (label, distribution)


def test_a_region_whose_stops_saw_nothing_is_unknown(prior) -> None:
    contents = contents_of(prior, [{}, {}, {}])
    distribution = label_distribution(contents, prior, SETTINGS)
    np.testing.assert_allclose(distribution, np.full(len(LABELS), 1 / len(LABELS)))
    assert most_probable_label(dict(zip(LABELS, distribution, strict=True))) == UNKNOWN
    assert not robust_sighting(contents, SETTINGS)


def test_ties_are_unknown_and_not_broken_by_label_order() -> None:
    assert most_probable_label({"Office": 0.4, "Hallway": 0.4, "Classroom": 0.2}) == UNKNOWN
    assert most_probable_label({"Office": 0.2, "Hallway": 0.4, "Classroom": 0.4}) == UNKNOWN
    assert most_probable_label({"Office": 0.5, "Hallway": 0.3, "Classroom": 0.2}) == "Office"
    assert most_probable_label({"Office": 1 / 3, "Hallway": 1 / 3,
                                "Classroom": 1 / 3}) == UNKNOWN


def test_robust_contents_keep_the_largest_count_and_doubt_the_rare(prior) -> None:
    contents = contents_of(prior, [{"Chair": 2, "Monitor": 1}, {"Chair": 3}, {"Chair": 1}] * 4)
    sighting = robust_sighting(contents, SETTINGS)
    assert sighting.counts == {"Chair": 3, "Monitor": 1}
    likelihoods = dict(sighting.instances)
    assert likelihoods["Chair"] is None  # seen at every stop: sure
    level = quantised(presence_likelihood(4, 12, SETTINGS.spurious_rate), SETTINGS)
    assert likelihoods["Monitor"] == (None if level is None else (level, level))
    assert math.isfinite(contents.pooled_likelihood().sum())


def test_contents_minus_a_stop_counts_and_sums_as_the_other_stops(prior: LabelPrior) -> None:
    """``minus`` takes one stop's counts and sums back out: the other stops' contents,
    but for ``largest`` of a concept other stops still saw."""
    stops = [{"Chair": 2, "Table": 1}, {"Chair": 1}, {}, {"Monitor": 1, "Chair": 1}]
    evidence = [StopEvidence.read(Sighting.of_counts(s), prior) for s in stops]
    for k in range(len(stops)):
        everything, others = Contents(len(LABELS)), Contents(len(LABELS))
        for j, e in enumerate(evidence):
            everything = everything.plus(e)
            others = others if j == k else others.plus(e)
        less = everything.minus(evidence[k])
        assert (less.stops, less.informative, less.seen) == (
            others.stops, others.informative, others.seen)
        assert set(less.largest) == set(others.largest)
        for a, b in ((less.log_likelihood, others.log_likelihood),
                     (less.log_point, others.log_point)):
            assert np.allclose(a, b)
