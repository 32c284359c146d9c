"""Loop closures from images in offline labeling: a rendered tour that records no
relative measurements gets its closures by matching its stops' images.

The oracle is the tour's ground truth: a closure is right when its two stops are one
true place. Resuming and a Dask run must decide on the same matches (journalled).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from api.labeling import LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from mapping.closure_validation import FirstOf, ViewCriteria, measurement_in_data
from mapping.filter import FilterSettings, ParticleFilter
from mapping.frame import Frame, RelativeMeasurement
from mapping.label_prior import LabelPrior
from mapping.simulator import SimulationSettings

RING = SimulationSettings(width=9.0, height=6.0, laps=2, rooms=("Office", "Classroom"),
                          enter_rate=1.0)


@pytest.fixture(scope="module")
def tour(tmp_path_factory):
    root = tmp_path_factory.mktemp("bare")
    return write_sample_tour(root, seed=4, settings=RING, rendered=True, measurements=False)


@pytest.fixture(scope="module")
def labelled(tour, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    log = io.StringIO()
    summary = label_dataset(LabelingOptions(tour.folder, out), log)
    return out, summary, log.getvalue()


def closures_by_truth(tour, out: Path) -> tuple[int, int]:
    """(closures joining one true place, closures joining two)."""
    document = json.loads((out / "map.json").read_text())
    place = [tour.tour.frames[i].truth.place for i in document["frames"]]
    right = sum(place[a] == place[b] for a, b in document["loop_closures"])
    return right, len(document["loop_closures"]) - right


@pytest.mark.slow
def test_a_tour_without_measurements_gets_its_closures_from_images(tour, labelled, tmp_path):
    out, summary, log = labelled
    assert all(not f.relative for f in tour.tour.frames)
    right, wrong = closures_by_truth(tour, out)
    assert wrong == 0 and right >= 5
    assert summary.closures == {"recorded measurements": 0, "image matches": right}
    assert f"loop closures: {right} (recorded measurements 0, image matches {right})" in log
    page = (out / "report.html").read_text()
    assert f"<td>loop closures from image matches</td><td>{right}</td>" in page
    without = label_dataset(LabelingOptions(tour.folder, tmp_path, image_matching=False),
                            io.StringIO())
    assert without.closures == {"recorded measurements": 0}
    assert summary.accuracy["topological_accuracy"] > without.accuracy["topological_accuracy"]
    assert summary.regions < without.regions


@pytest.mark.slow
def test_image_closures_are_factors_of_the_metric_maps(tour, labelled):
    out, summary, _ = labelled
    timings = json.loads((out / "timings.json").read_text())
    nodes = timings["whole"]["nodes"]
    # a prior, the odometry chain, one factor per closure
    assert timings["whole"]["factors"] == 1 + (nodes - 1) + sum(summary.closures.values())


@pytest.mark.slow
def test_a_resumed_run_takes_its_matches_from_the_journal(tour, labelled, tmp_path):
    out, _, _ = labelled
    copy = tmp_path / "out"
    copy.mkdir()
    for name in ("frames.jsonl", "matches.jsonl"):
        (copy / name).write_bytes((out / name).read_bytes())
    log = io.StringIO()
    label_dataset(LabelingOptions(tour.folder, copy), log)
    pairs = len((out / "matches.jsonl").read_text().splitlines()) - 1
    assert f"image pairs matched {pairs}; image pairs taken from matches.jsonl {pairs}" in (
        log.getvalue())
    for name in ("labels.csv", "map.json", "matches.jsonl"):
        assert (copy / name).read_bytes() == (out / name).read_bytes()


@pytest.mark.slow
def test_a_dask_run_gives_the_same_outputs(tour, labelled, tmp_path):
    """The frames run on two Dask workers; the matches come from the journal of the
    in-process run (a match does not depend on where frames ran: the resume test checks
    the journal gives the same map)."""
    out, _, _ = labelled
    (tmp_path / "matches.jsonl").write_bytes((out / "matches.jsonl").read_bytes())
    label_dataset(LabelingOptions(tour.folder, tmp_path, workers=2, dask_processes=False,
                                  batch_size=3), io.StringIO())
    for name in ("labels.csv", "map.json"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes()


@pytest.fixture(scope="module")
def look_alikes(tmp_path_factory):
    """Four offices with the same furniture: their walls show the same template pictures."""
    root = tmp_path_factory.mktemp("offices")
    settings = SimulationSettings(width=9.0, height=6.0, laps=2, rooms=("Office",) * 4,
                                  enter_rate=1.0)
    return write_sample_tour(root, seed=7, settings=settings, rendered=True,
                             measurements=False)


@pytest.mark.slow
def test_look_alike_rooms_are_not_merged(look_alikes, tmp_path):
    label_dataset(LabelingOptions(look_alikes.folder, tmp_path / "strict"), io.StringIO())
    right, wrong = closures_by_truth(look_alikes, tmp_path / "strict")
    assert wrong == 0 and right > 0
    loose = ViewCriteria(min_inliers=12, min_coverage=0.0, ratio=1.0)
    (tmp_path / "loose").mkdir()  # the matches do not depend on the criteria: reuse them
    (tmp_path / "loose" / "matches.jsonl").write_bytes(
        (tmp_path / "strict" / "matches.jsonl").read_bytes())
    label_dataset(LabelingOptions(look_alikes.folder, tmp_path / "loose", image_criteria=loose),
                  io.StringIO())
    assert closures_by_truth(look_alikes, tmp_path / "loose")[1] > 0, (
        "without the whole-view and ratio tests some look-alike rooms merge")


# -- the filter's ratio test -------------------------------------------------------------

class Scored:
    """A ranking validator with given scores: it confirms every pair with a measurement
    and finds a pair clearly best when its score is twice every rival's."""

    def __init__(self, scores: dict[int, float]) -> None:
        self.scores = scores
        self.asked: list[tuple[int, list[int]]] = []

    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None:
        return RelativeMeasurement(old.index, (0.0, 0.0, 0.0), (2.0, 2.0, 1.0))

    def clearly_best(self, new: Frame, chosen: Frame, rivals) -> bool:
        self.asked.append((chosen.index, sorted(r.index for r in rivals)))
        return self.scores[chosen.index] >= 2 * max((self.scores[r.index] for r in rivals),
                                                    default=0.0)


def flat_prior() -> LabelPrior:
    return LabelPrior(("Office", "Hallway"), lambda objects: {"Office": (0.2, 0.8),
                                                             "Hallway": (0.2, 0.8)})


def closures_of(validator) -> set[int]:
    """Stops 0 and 1, 10 m apart (too far for the loose same-place measurement to join),
    then a stop between them that the gate lets join either: which it closes with."""
    settings = FilterSettings(particles=8, proposals=5, min_gap=1)
    particles = ParticleFilter(flat_prior(), settings, validator, seed=0)
    for i, x in enumerate((0.0, 10.0, 5.0)):
        info = particles.step(Frame(i, float(i), (x, 0.0, 0.0), {"Chair": 1}))
    return set(info.closure_probability)


def test_a_match_counts_only_when_clearly_better_than_the_other_places():
    clear = Scored({0: 100.0, 1: 10.0})
    assert closures_of(clear) == {0}
    assert any(rivals for _, rivals in clear.asked)
    assert closures_of(Scored({0: 100.0, 1: 90.0})) == set()


def test_validators_without_a_ranking_are_unchanged():
    """The recorded measurements validate as before: no ratio test."""
    chained = FirstOf([("recorded measurements", measurement_in_data)])
    measured = RelativeMeasurement(0, (0.1, 0.0, 0.0))
    settings = FilterSettings(particles=8, min_gap=1)
    for validator in (measurement_in_data, chained):
        particles = ParticleFilter(flat_prior(), settings, validator, seed=0)
        particles.step(Frame(0, 0.0, (0.0, 0.0, 0.0), {"Chair": 1}))
        info = particles.step(Frame(1, 1.0, (0.1, 0.0, 0.0), {"Chair": 1}, (measured,)))
        assert set(info.closure_probability) == {0}
    assert chained.counts([(0, 1)]) == {"recorded measurements": 1}
