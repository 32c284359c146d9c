"""End-to-end labeling of simulated tours: outputs, workers, corrupt frames.

The oracle for the per-frame intervals is the classifier called directly on the
frame's recorded objects; for the Dirichlet means the map's own posterior; for the
accuracy, the metrics computed afresh from the tour's ground truth.
"""

from __future__ import annotations

import base64
import csv
import io
import json
import re

import numpy as np
import pytest
from PIL import Image

from api.labeling import LabelingError, LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from credal.classify import classify
from mapping.simulator import SimulationSettings
from ontology import default_ontology
from perception.library import MIN_KEYPOINTS
from perception.synthetic.scenes import make_template_set

SMALL = SimulationSettings(laps=1, rooms=("Office", "Classroom"), enter_rate=1.0)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    root = tmp_path_factory.mktemp("tour")
    return write_sample_tour(root, seed=3, settings=SMALL, bag=root / "tour.bag")


@pytest.fixture(scope="module")
def labelled(sample, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    summary = label_dataset(LabelingOptions(sample.folder, out), io.StringIO())
    return out, summary


def read_csv(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def outputs(out):
    return (out / "labels.csv").read_bytes(), (out / "map.json").read_bytes()


def test_labels_csv_has_a_row_per_frame_with_the_classifiers_intervals(sample, labelled):
    out, summary = labelled
    rows = read_csv(out / "labels.csv")
    frames = sample.tour.frames
    assert summary.frames == len(rows) == len(frames) and summary.skipped == 0
    concepts = list(classify(default_ontology(), {}).intervals)
    expected = ["frame", "time", "area", "region", "label"]
    expected += [f"{c}_{end}" for c in concepts for end in ("lower", "upper")]
    expected += [f"{label}_mean" for label in sample.tour.labels]
    assert list(rows[0]) == expected
    for row, frame in zip(rows, frames, strict=True):
        assert int(row["frame"]) == frame.index and float(row["time"]) == frame.timestamp
        direct = classify(default_ontology(), frame.objects).intervals
        for concept, (lower, upper) in direct.items():
            assert float(row[f"{concept}_lower"]) == pytest.approx(lower, rel=1e-5, abs=1e-12)
            assert float(row[f"{concept}_upper"]) == pytest.approx(upper, rel=1e-5, abs=1e-12)
        means = [float(row[f"{label}_mean"]) for label in sample.tour.labels]
        assert sum(means) == pytest.approx(1.0, abs=1e-5)


def test_map_json_regions_cover_every_frame_and_match_the_csv(sample, labelled):
    out, _ = labelled
    document = json.loads((out / "map.json").read_text())
    for key in ("labels", "nodes", "regions", "topologies", "loop_closures", "frames",
                "areas", "map_topology", "metric_poses"):
        assert key in document
    n = len(sample.tour.frames)
    assert sorted(node for r in document["regions"] for node in r["nodes"]) == list(range(n))
    assert len(document["metric_poses"]) == n == len(document["map_topology"])
    assert sum(t["probability"] for t in document["topologies"]) == pytest.approx(1.0, 1e-4)
    region_of = {node: r["id"] for r in document["regions"] for node in r["nodes"]}
    rows = read_csv(out / "labels.csv")
    assert [int(row["region"]) for row in rows] == [region_of[i] for i in range(n)]
    for area in document["areas"]:
        assert len(area["poses"]) == len(area["nodes"])
        assert {rows[i]["area"] for i in area["nodes"]} == {str(area["id"])}


def test_images_decode_and_the_report_embeds_them(labelled):
    out, _ = labelled
    with Image.open(out / "map.png") as picture:
        assert picture.format == "PNG" and picture.size[0] > 100
        picture.load()
    page = (out / "report.html").read_text()
    embedded = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    assert len(embedded) == 3
    for data in embedded:
        png = base64.b64decode(data)
        assert png.startswith(PNG_MAGIC)
        Image.open(io.BytesIO(png)).verify()
    assert "http://" not in page and "https://" not in page


def test_timings_and_accuracy_are_reported(sample, labelled):
    out, summary = labelled
    timings = json.loads((out / "timings.json").read_text())
    assert len(timings["areas"]) == summary.areas >= 2
    assert timings["whole"]["nodes"] == len(sample.tour.frames)
    assert timings["area_seconds_sum"] == pytest.approx(
        sum(a["seconds"] for a in timings["areas"]), rel=1e-3, abs=1e-6)
    assert sum(a["nodes"] for a in timings["areas"]) <= len(sample.tour.frames)
    accuracy = json.loads((out / "accuracy.json").read_text())
    assert set(accuracy) >= {"label_accuracy", "segmentation_jaccard", "topology_mass"}
    assert accuracy == pytest.approx(summary.accuracy, rel=1e-5)
    rows = read_csv(out / "labels.csv")
    predicted = [max(sample.tour.labels, key=lambda k, r=r: float(r[f"{k}_mean"]))
                 for r in rows]
    assert [r["label"] for r in rows] == predicted
    truth = [f.truth.label for f in sample.tour.frames]
    assert accuracy["label_accuracy"] == pytest.approx(
        np.mean([p == t for p, t in zip(predicted, truth, strict=True)]), abs=1e-6)


@pytest.mark.slow
def test_the_same_outputs_in_process_and_on_two_dask_worker_threads(sample, labelled,
                                                                    tmp_path):
    out, _ = labelled
    options = LabelingOptions(sample.folder, tmp_path, workers=2, dask_processes=False,
                              batch_size=3)
    label_dataset(options, io.StringIO())
    assert outputs(tmp_path) == outputs(out)


@pytest.mark.slow
def test_an_existing_scheduler_is_used_by_address(sample, labelled, tmp_path):
    from distributed import LocalCluster

    out, _ = labelled
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        log = io.StringIO()
        label_dataset(LabelingOptions(sample.folder, tmp_path,
                                      scheduler=cluster.scheduler_address), log)
    assert f"Dask scheduler {cluster.scheduler_address}" in log.getvalue()
    assert outputs(tmp_path) == outputs(out)


@pytest.mark.slow
def test_a_bag_gives_the_same_outputs_in_process_and_on_two_dask_processes(sample, tmp_path):
    bag = sample.folder.parent / "tour.bag"
    label_dataset(LabelingOptions(bag, tmp_path / "local"), io.StringIO())
    label_dataset(LabelingOptions(bag, tmp_path / "dask", workers=2, batch_size=4),
                  io.StringIO())
    assert outputs(tmp_path / "local") == outputs(tmp_path / "dask")
    rows = read_csv(tmp_path / "local" / "labels.csv")
    assert [int(r["frame"]) for r in rows] == [f.index for f in sample.tour.frames]


def test_corrupt_frames_are_skipped_and_reported(sample, tmp_path):
    dataset = tmp_path / "tour"
    dataset.mkdir()
    (dataset / "meta.json").write_bytes((sample.folder / "meta.json").read_bytes())
    # the tour's first eight frames: two to spoil, six to label
    lines = (sample.folder / "frames.jsonl").read_text().splitlines()[:8]
    lines[2] = lines[2][: len(lines[2]) // 2]
    record = json.loads(lines[4])
    record["objects"] = {"Unicorn": 1}
    lines[4] = json.dumps(record)
    (dataset / "frames.jsonl").write_text("\n".join(lines) + "\n")
    log = io.StringIO()
    summary = label_dataset(LabelingOptions(dataset, tmp_path / "out"), log)
    assert (summary.frames, summary.skipped) == (len(lines) - 2, 2)
    skipped = read_csv(tmp_path / "out" / "skipped.csv")
    assert skipped[0]["frame"] == ""
    assert re.search(r"frames\.jsonl:3:\d+$", skipped[0]["where"])
    assert skipped[1]["frame"] == "4" and "Unicorn" in skipped[1]["reason"]
    frames = [int(r["frame"]) for r in read_csv(tmp_path / "out" / "labels.csv")]
    assert frames == [i for i in range(len(lines)) if i not in (2, 4)]
    assert "skipped frame 4" in log.getvalue() and "Unicorn" in log.getvalue()
    total = len(lines)
    assert re.search(rf"label: {total}/{total} frames \(100%\), [\d.]+ frames/s, ETA",
                     log.getvalue()), "no plain progress line when the log is not a terminal"


def test_an_unusable_dataset_is_a_labeling_error(tmp_path):
    with pytest.raises(LabelingError, match="not a dataset"):
        label_dataset(LabelingOptions(tmp_path, tmp_path / "out"), io.StringIO())


@pytest.mark.slow
def test_texture_poor_templates_are_warned_about_before_labeling(sample, tmp_path):
    templates = make_template_set(["Chair"], seed=4).write(tmp_path / "templates")
    plain = templates / "Cabinet" / "plain.png"
    plain.parent.mkdir()
    Image.fromarray(np.full((160, 160), 128, np.uint8)).save(plain)
    dataset = tmp_path / "tour"
    dataset.mkdir()
    (dataset / "meta.json").write_bytes((sample.folder / "meta.json").read_bytes())
    lines = (sample.folder / "frames.jsonl").read_text().splitlines()[:4]
    (dataset / "frames.jsonl").write_text("\n".join(lines) + "\n")
    log = io.StringIO()
    summary = label_dataset(LabelingOptions(dataset, tmp_path / "out", templates=templates),
                            log)
    assert summary.frames == len(lines)
    warnings = [line for line in log.getvalue().splitlines() if "warning" in line]
    assert warnings == [f"label: warning: {plain}: only 0 SIFT keypoints, fewer than the "
                        f"minimum of {MIN_KEYPOINTS} for reliable detection: this "
                        "texture-poor template will be found less often, mostly when large "
                        "in the frame and not partly hidden (a larger, sharper or more "
                        "textured view of the object helps)"]
