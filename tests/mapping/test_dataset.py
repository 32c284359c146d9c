"""Dataset folder and ROS bag round trips through the real readers, and clear errors."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from mapping.dataset import (
    DatasetError,
    Topics,
    iter_bag_frames,
    iter_bag_records,
    iter_frames,
    read_info,
    rosbag,
    write_bag,
    write_folder,
)
from mapping.simulator import SimulationSettings, simulate_tour

IMAGE = cv2.imencode(".png", np.arange(6 * 8 * 3, dtype=np.uint8).reshape(6, 8, 3))[1].tobytes()


@pytest.fixture(scope="module")
def tour():
    settings = SimulationSettings(width=9.0, height=3.0, rooms=("Office", "Classroom"))
    return simulate_tour(11, settings, render_frame=lambda label, objects: IMAGE)


def test_the_simulated_tour_has_what_the_readers_must_carry(tour) -> None:
    frames = tour.frames
    assert any(f.relative for f in frames) and any(f.objects for f in frames)
    assert all(f.truth is not None and f.image == IMAGE for f in frames)


def test_folder_round_trip(tour, tmp_path: Path) -> None:
    write_folder(tmp_path / "tour", tour.frames, tour.labels)
    assert read_info(tmp_path / "tour").labels == tour.labels
    back = list(iter_frames(tmp_path / "tour"))
    assert len(back) == len(tour.frames)
    for original, read in zip(tour.frames, back, strict=True):
        assert (tmp_path / "tour" / read.image).read_bytes() == IMAGE
        assert read.image == f"images/{original.index:06d}.png"
        assert read == replace(original, image=read.image)


def test_folder_reader_streams_and_names_the_bad_line(tour, tmp_path: Path) -> None:
    folder = tmp_path / "bad"
    write_folder(folder, tour.frames[:3])
    lines = (folder / "frames.jsonl").read_text().splitlines()
    record = json.loads(lines[2])
    record["objects"] = {"Chair": -2}
    lines[2] = json.dumps(record)
    (folder / "frames.jsonl").write_text("\n".join(lines) + "\n")
    frames = iter_frames(folder)
    assert next(frames).index == 0 and next(frames).index == 1  # a generator: lazy
    with pytest.raises(DatasetError, match=r"frames\.jsonl:3: objects\.Chair: count"):
        next(frames)


@pytest.mark.parametrize(("text", "message"), [
    ('{"index": 0, "odometry": [0, 0]}', r":1: odometry: must be \[x, y, theta\]"),
    ('{"index": 1, "odometry": [0, 0, 0]}', r":1: frame index 1, expected 0"),
    ('{"index": 0, "odometry": [0, 0, 0], "relative": [{"target": 0, "pose": [0, 0, 0]}]}',
     r":1: relative\[0\]\.target: must be an earlier frame"),
    ('{"index": 0, "odometry": [0, 0, 0]', r":1:\d+: not valid JSON"),
])
def test_folder_errors_say_where_and_why(tmp_path: Path, text: str, message: str) -> None:
    write_folder(tmp_path, [])
    (tmp_path / "frames.jsonl").write_text(text + "\n")
    with pytest.raises(DatasetError, match=message):
        list(iter_frames(tmp_path))


def test_folder_without_meta_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="meta.json: missing"):
        list(iter_frames(tmp_path))


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
@pytest.mark.parametrize("raw_images", [False, True])
def test_bag_round_trip(tour, tmp_path: Path, kind: str, raw_images: bool) -> None:
    topics = Topics(odometry="/robot/odom", detections="/robot/objects",
                    image="/robot/camera", raw_images=raw_images)
    path = tmp_path / ("tour.bag" if kind == "ros1" else "tour")
    write_bag(path, tour.frames, kind, topics)
    back = list(iter_bag_frames(path, topics))
    assert len(back) == len(tour.frames)
    for original, read in zip(tour.frames, back, strict=True):
        np.testing.assert_allclose(read.odometry, original.odometry, atol=1e-12)
        pixels = cv2.imdecode(np.frombuffer(read.image, np.uint8), cv2.IMREAD_COLOR)
        np.testing.assert_array_equal(pixels, cv2.imdecode(np.frombuffer(IMAGE, np.uint8),
                                                           cv2.IMREAD_COLOR))
        # everything else is exact: the odometry went through a quaternion
        assert replace(read, image=None, odometry=original.odometry) == replace(original,
                                                                               image=None)


def test_bag_without_the_detections_topic_is_refused(tour, tmp_path: Path) -> None:
    write_bag(tmp_path / "t.bag", tour.frames[:2], "ros1")
    with pytest.raises(DatasetError, match="no '/objects' topic"):
        list(iter_bag_frames(tmp_path / "t.bag", Topics(detections="/objects")))


def test_missing_bag_is_a_dataset_error(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="not a readable ROS bag"):
        list(iter_bag_frames(tmp_path / "nothing.bag"))


def bag_with_a_bad_record(frames, path: Path, monkeypatch, bad: int) -> Path:
    """A ROS1 bag of ``frames`` whose frame ``bad`` has a timestamp that is not a number."""
    encode = rosbag.frame_to_record

    def record(frame, with_odometry: bool = True) -> dict:
        written = encode(frame, with_odometry)
        return {**written, "timestamp": "soon"} if frame.index == bad else written

    with monkeypatch.context() as patched:
        patched.setattr(rosbag, "frame_to_record", record)
        write_bag(path, frames, "ros1")
    return path


def test_a_bad_bag_record_is_reported_and_the_rest_is_read(tour, tmp_path: Path,
                                                          monkeypatch) -> None:
    path = bag_with_a_bad_record(tour.frames[:6], tmp_path / "t.bag", monkeypatch, bad=2)
    records = list(iter_bag_records(path))
    assert [r.index for r in records] == [0, 1, 2, 3, 4, 5]
    assert [r.frame is None for r in records] == [False, False, True, False, False, False]
    assert "timestamp" in records[2].problem and "@" in records[2].where
    for record in records:
        if record.frame is not None:  # as written, but for the odometry's quaternion trip
            original = tour.frames[record.index]
            assert replace(record.frame, odometry=original.odometry) == original
    with pytest.raises(DatasetError, match=r"t\.bag@\d+ns.*timestamp"):
        list(iter_bag_frames(path))  # the strict reader stops at it


def test_labeling_skips_a_bad_bag_record_and_goes_on(tour, tmp_path: Path,
                                                    monkeypatch) -> None:
    from api.labeling.source import Skipped, open_dataset

    path = bag_with_a_bad_record(tour.frames[:6], tmp_path / "t.bag", monkeypatch, bad=2)
    items = list(open_dataset(path).items())
    assert [item.frame if isinstance(item, Skipped) else item.index for item in items] == \
        [0, 1, 2, 3, 4, 5]
    assert isinstance(items[2], Skipped) and "timestamp" in items[2].reason
