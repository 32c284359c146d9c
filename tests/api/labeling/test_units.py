"""Unit tests of the labeling parts: journal, dataset source, pose graphs, frame labels."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from api.labeling.errors import LabelingError
from api.labeling.journal import Journal
from api.labeling.outputs import LabelRow, write_labels
from api.labeling.perceive import FrameResult
from api.labeling.pipeline import LabelingOptions, best_label, run_filter
from api.labeling.posegraphs import optimise, problem_for
from api.labeling.source import Skipped, open_dataset
from credal.labels import label_intervals, region_labels
from credal.objects import ObjectEvidence
from mapping.dataset import write_folder
from mapping.filter import FilterSettings
from mapping.frame import Frame, RelativeMeasurement
from mapping.topological_map import TopologicalMap
from ontology import default_ontology

LABELS = ("Office", "Classroom", "Hallway")


def result(index: int, error: str | None = None) -> FrameResult:
    return FrameResult(index, {"Chair": index}, {"Office": (0.1 / (index + 3), 1 / 3)},
                       detected=False, error=error)


# -- journal ---------------------------------------------------------------------------

def test_journal_round_trips_results_exactly(tmp_path):
    path = tmp_path / "frames.jsonl"
    with Journal(path, "abc") as journal:
        journal.append([result(0), result(1)])
        journal.append([result(2, error="image: broken")])
    with Journal(path, "abc") as again:
        assert again.results == {0: result(0), 1: result(1), 2: result(2, error="image: broken")}


def test_journal_drops_a_half_written_last_line_and_appends_after_the_good_ones(tmp_path):
    path = tmp_path / "frames.jsonl"
    with Journal(path, "abc") as journal:
        journal.append([result(0), result(1)])
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"frame": 2, "objects": {"Ch')
    with Journal(path, "abc") as journal:
        assert sorted(journal.results) == [0, 1]
        assert path.read_bytes() == whole
        journal.append([result(2)])
    with Journal(path, "abc") as journal:
        assert sorted(journal.results) == [0, 1, 2]
    assert len(path.read_bytes().splitlines()) == 4


def test_journal_of_other_inputs_is_refused_and_left_alone(tmp_path):
    path = tmp_path / "frames.jsonl"
    with Journal(path, "abc") as journal:
        journal.append([result(0)])
    before = path.read_bytes()
    with pytest.raises(LabelingError, match="other inputs"):
        Journal(path, "xyz")
    assert path.read_bytes() == before


# -- source ----------------------------------------------------------------------------

def frame(index: int, x: float = 0.0, objects: dict | None = None, relative=()) -> Frame:
    return Frame(index, float(index), (x, 0.0, 0.0), objects or {}, tuple(relative))


def test_folder_source_skips_bad_lines_and_names_them(tmp_path):
    write_folder(tmp_path / "d", [frame(i, float(i)) for i in range(4)], LABELS)
    lines = (tmp_path / "d" / "frames.jsonl").read_text().splitlines()
    lines[1] = '{"index": 1, "timestamp": 1.0, "odometry": [1.0, 0.0]}'
    lines[2] = "{not json"
    (tmp_path / "d" / "frames.jsonl").write_text("\n".join(lines) + "\n")
    dataset = open_dataset(tmp_path / "d")
    assert (dataset.kind, dataset.records, dataset.labels) == ("folder", 4, LABELS)
    items = list(dataset.items())
    assert [i.index for i in items if isinstance(i, Frame)] == [0, 3]
    skipped = [i for i in items if isinstance(i, Skipped)]
    assert [s.frame for s in skipped] == [1, None]
    assert skipped[0].where.endswith("frames.jsonl:2") and "odometry" in skipped[0].reason
    assert skipped[1].where.endswith("frames.jsonl:3:2") and "JSON" in skipped[1].reason


@pytest.mark.parametrize("make", [
    lambda p: p / "missing",
    lambda p: (p / "notes.txt").write_text("x") and p / "notes.txt",
    lambda p: p,
])
def test_paths_that_are_no_dataset_are_refused(tmp_path, make):
    with pytest.raises(LabelingError, match=str(tmp_path)):
        open_dataset(make(tmp_path))


# -- pose graphs -------------------------------------------------------------------------

def test_a_chain_without_closures_is_optimal_at_dead_reckoning():
    frames = [frame(0, 0.0), frame(1, 1.0), frame(2, 2.5)]
    solution = optimise(problem_for("chain", frames, [0, 1, 2], [], FilterSettings()))
    assert solution.final_error == pytest.approx(0.0, abs=1e-12)
    assert [p[0] for p in solution.poses] == pytest.approx([0.0, 1.0, 2.5], abs=1e-6)
    assert solution.factors == 3


def test_a_closure_pulls_the_pose_to_the_precision_weighted_mean():
    """Node 1: odometry says x = 1 (sigma 0.05 + 0.05 * 1 = 0.1), a measurement from node 0
    says x = 2 (sigma 0.2); the optimum is the inverse-variance mean."""
    measurement = RelativeMeasurement(0, (2.0, 0.0, 0.0), (0.2, 0.2, 0.05))
    frames = [frame(0, 0.0), frame(1, 1.0, relative=[measurement])]
    solution = optimise(problem_for("pair", frames, [0, 1], [(0, 1)], FilterSettings()))
    expected = (1.0 / 0.1**2 + 2.0 / 0.2**2) / (1 / 0.1**2 + 1 / 0.2**2)
    assert solution.poses[1][0] == pytest.approx(expected, abs=1e-4)
    assert solution.factors == 3


def test_an_area_keeps_only_the_closures_inside_it():
    measurement = RelativeMeasurement(0, (0.0, 0.0, 0.0))
    frames = [frame(0), frame(1, 1.0), frame(2, 2.0), frame(3, 0.1, relative=[measurement])]
    inside = problem_for("area", frames, [1, 2, 3], [(0, 3)], FilterSettings())
    whole = problem_for("whole", frames, [0, 1, 2, 3], [(0, 3)], FilterSettings())
    assert (len(inside.closures), len(whole.closures)) == (0, 1)


# -- frame labels ------------------------------------------------------------------------

def test_best_label_is_none_without_objects_and_the_dominant_label_otherwise():
    # label intervals go in ``labels``; ``intervals`` (per place concept) must not matter
    labels = {"Office": (0.0, 0.2), "Classroom": (0.0, 0.7), "Hallway": (0.0, 0.1)}
    concepts = {"Office": (0.6, 0.9)}
    assert best_label(FrameResult(0, {}, concepts, labels=labels), LABELS) is None
    assert best_label(FrameResult(0, {"Door": 0}, concepts, labels=labels), LABELS) is None
    assert best_label(FrameResult(0, {"Chair": 1}, concepts, labels=labels),
                      LABELS) == "Classroom"


def test_frame_result_json_keeps_floats_bit_exact():
    value = FrameResult(3, {"Chair": 2}, {"Office": (math.pi / 10, 1 / 7)}, True)
    assert FrameResult.from_json(json.loads(json.dumps(value.to_json()))) == value


def test_frame_result_json_keeps_doubtful_detections_and_reads_records_without_them():
    detections = (ObjectEvidence("Chair", (math.pi / 3, 2.5)), ObjectEvidence("Chair"))
    value = FrameResult(3, {"Chair": 2}, {}, True, detections=detections)
    assert value.map_objects == detections
    assert FrameResult.from_json(json.loads(json.dumps(value.to_json()))) == value
    older = FrameResult(3, {"Chair": 2}, {}, True).to_json()
    assert "detections" not in older
    assert FrameResult.from_json(older).map_objects == {"Chair": 2}


def test_the_labeler_s_map_takes_the_frames_doubtful_detections():
    """Oracle: the same stops fed to a map directly, detections and all."""
    ontology = default_ontology()
    labels = tuple(region_labels(ontology))
    stops = [(ObjectEvidence("Sign", (1.2, 2.0)), ObjectEvidence("Extinguisher")),
             (ObjectEvidence("Sign"),)]
    counts = [{"Sign": 1, "Extinguisher": 1}, {"Sign": 1}]
    nodes = [Frame(i, float(i), (0.5 * i, 0.0, 0.0), counts[i]) for i in range(2)]
    results = [FrameResult(i, nodes[i].objects, {}, True, detections=stops[i])
               for i in range(2)]
    options = LabelingOptions(Path("unused"), Path("unused"),
                              filter_settings=FilterSettings(particles=2))
    labelled = run_filter(nodes, labels, ontology, options, results)
    direct = TopologicalMap(labels, lambda objects: label_intervals(ontology, objects).intervals,
                            settings=FilterSettings(particles=2))
    for node, detections in zip(nodes, stops, strict=True):
        direct.observe(node.odometry, list(detections), timestamp=node.timestamp)
    assert labelled.snapshot() == direct.snapshot()
    counted = run_filter(nodes, labels, ontology, options)
    assert counted.label_distribution(0) != labelled.label_distribution(0)


def test_a_frame_whose_region_saw_nothing_is_labelled_unknown(tmp_path):
    """labels.csv keeps its columns; a region without evidence (uniform) reads unknown,
    never the first label."""
    labels = ("Office", "Classroom", "Hallway")
    flat = {label: 1 / 3 for label in labels}
    rows = [LabelRow(0, 0.0, None, 0, {"Office": (0.0, 1.0)}, flat),
            LabelRow(1, 1.0, None, 1, {"Office": (0.2, 0.9)},
                     {"Office": 0.7, "Classroom": 0.2, "Hallway": 0.1})]
    write_labels(tmp_path / "labels.csv", rows, ["Office"], labels)
    lines = (tmp_path / "labels.csv").read_text().splitlines()
    assert lines[0].split(",")[:5] == ["frame", "time", "area", "region", "label"]
    assert [line.split(",")[4] for line in lines[1:]] == ["unknown", "Office"]
