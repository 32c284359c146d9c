"""Bags recorded the way robots record them, labelled end to end
(``tests.support.recorded_bags``).

The oracle for what each image holds is the same tour as a dataset folder: its frames
are the same pictures, so detection must find the same objects in each, whatever the
bag's format, timing and topic names.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from api.cli import main
from api.labeling import LabelingError, LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from mapping.dataset import (
    BagReading,
    BagTopicsError,
    Topics,
    iter_bag_records,
    iter_frames,
    read_layout,
)
from mapping.simulator import SimulationSettings
from tests.support.recorded_bags import Recording, write_recorded_bag

pytestmark = pytest.mark.slow  # rendered tours, detected frame by frame
SMALL = SimulationSettings(laps=1, rooms=("Office", "Classroom"), enter_rate=1.0)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    root = tmp_path_factory.mktemp("tour")
    return write_sample_tour(root, seed=3, settings=SMALL, rendered=True)


@pytest.fixture(scope="module")
def frames(sample):
    return list(iter_frames(sample.folder))


@pytest.fixture(scope="module")
def folder_results(sample, tmp_path_factory):
    """Per frame, what detection found in the folder's images."""
    out = tmp_path_factory.mktemp("folder")
    label_dataset(LabelingOptions(sample.folder, out, templates=sample.templates),
                  io.StringIO())
    return journal(out)


def journal(out: Path) -> dict[int, dict]:
    lines = (out / "frames.jsonl").read_text().splitlines()[1:]
    return {r["frame"]: r for r in map(json.loads, lines)}


def read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def bag_path(root: Path, kind: str) -> Path:
    return root / ("tour.bag" if kind == "ros1" else f"tour-{kind}")


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
def test_a_recorded_bag_is_labelled_with_every_image_detected(
        sample, frames, folder_results, tmp_path, kind, capsys):
    bag = bag_path(tmp_path, kind)
    written = write_recorded_bag(bag, frames, kind, seed=1, image_root=sample.folder)
    log = io.StringIO()
    summary = label_dataset(LabelingOptions(bag, tmp_path / "out",
                                            templates=sample.templates), log)
    assert (summary.frames, summary.skipped) == (len(frames), 0)
    results = journal(tmp_path / "out")
    assert sorted(results) == list(range(len(frames)))
    assert all(r["detected"] for r in results.values())
    assert {i: r["objects"] for i, r in results.items()} == {
        i: r["objects"] for i, r in folder_results.items()}
    rows = read_csv(tmp_path / "out" / "labels.csv")
    assert [float(r["time"]) for r in rows] == pytest.approx(
        [s / 1e9 for s in written.frame_stamps], abs=1e-3)
    assert (f"bag: images {len(frames)}, images with a detections record {len(frames)}, "
            "images labelled without a record 0, images not paired (skipped) 0, "
            "records without an image 0") in log.getvalue()
    assert "label: warning" not in capsys.readouterr().err


def test_the_odometry_of_a_frame_is_interpolated_at_its_image_s_stamp(frames, tmp_path):
    """Oracle: the robot's pose at the camera time is the stop's odometry; interpolation
    between the bracketing samples is exact while the robot stands (both samples at the
    stop), and off by less than the samples' spread when one was taken on the move."""
    bag = tmp_path / "tour.bag"
    written = write_recorded_bag(bag, frames, "ros1", seed=2,
                                 recording=Recording(pose_type="pose", with_images=False))
    read = [r.frame for r in iter_bag_records(bag)]
    stamps = np.array([s for s, _ in written.odometry])
    poses = np.array([p for _, p in written.odometry])
    exact = 0
    for frame, original, stamp in zip(read, frames, written.frame_stamps, strict=True):
        after = int(np.searchsorted(stamps, stamp))
        bracket = poses[after - 1: after + 1]
        error = np.hypot(*np.subtract(frame.odometry[:2], original.odometry[:2]))
        if np.allclose(bracket, original.odometry, atol=1e-9):
            exact += 1
            assert error < 1e-9
        else:
            assert error <= np.ptp(bracket[:, :2], axis=0).max() * 1.5
        assert frame.objects == original.objects and frame.truth == original.truth
    assert exact >= len(frames) // 4  # both samples at the stop


def test_raw_padded_images_and_pose_stamped_are_read(sample, frames, tmp_path):
    bag = tmp_path / "raw.bag"
    recording = Recording(pose_type="pose_covariance",
                          cameras=(("/camera/image_raw", "raw"),))
    write_recorded_bag(bag, frames, "ros1", seed=4, recording=recording,
                       image_root=sample.folder)
    summary = label_dataset(LabelingOptions(bag, tmp_path / "out",
                                            templates=sample.templates), io.StringIO())
    assert (summary.frames, summary.skipped) == (len(frames), 0)
    assert all(r["detected"] for r in journal(tmp_path / "out").values())


def test_images_on_another_clock_are_not_paired_and_the_run_says_so(
        sample, frames, tmp_path, capsys):
    """The camera stamps its images from its own clock (seconds since it booted), the
    odometry and the detector from ROS time: no image has odometry or a record near it.
    The images are skipped and listed; the records are labelled from their objects."""
    bag = tmp_path / "clocks.bag"
    write_recorded_bag(bag, frames, "ros1", seed=5, image_root=sample.folder,
                       recording=Recording(camera_clock="device"))
    out = tmp_path / "out"
    summary = label_dataset(LabelingOptions(bag, out), io.StringIO())
    err = capsys.readouterr().err
    assert f"none of the {len(frames)} images of {bag} was paired" in err
    assert f"none of the {len(frames)} images of {bag} could be paired" in err
    skipped = read_csv(out / "skipped.csv")
    assert len(skipped) == summary.skipped == len(frames)
    assert all(s["reason"].startswith("no odometry within 0.1 s of its stamp (the nearest "
                                      "is 1699999") for s in skipped)
    assert summary.frames == len(frames)  # the records, alone
    page = (out / "report.html").read_text()
    assert f"<td>images not paired (skipped)</td><td>{len(frames)}</td>" in page
    assert f"<td>records without an image</td><td>{len(frames)}</td>" in page


def test_a_bag_of_images_without_detections_is_labelled_from_its_images(
        sample, frames, tmp_path):
    bag = tmp_path / "images"
    write_recorded_bag(bag, frames, "mcap", seed=6, image_root=sample.folder,
                       recording=Recording(detections_topic=None))
    summary = label_dataset(LabelingOptions(bag, tmp_path / "out",
                                            templates=sample.templates), io.StringIO())
    assert (summary.frames, summary.skipped) == (len(frames), 0)
    assert all(r["detected"] for r in journal(tmp_path / "out").values())
    with pytest.raises(LabelingError, match="with --templates"):
        label_dataset(LabelingOptions(bag, tmp_path / "without"), io.StringIO())


def test_topics_are_remapped_from_the_command_line(sample, frames, tmp_path, capsys):
    bag = tmp_path / "robot.bag"
    recording = Recording(odometry_topic="/robot/pose", pose_type="pose",
                          cameras=(("/robot/front/image", "compressed"),),
                          detections_topic="/robot/objects")
    write_recorded_bag(bag, frames[:6], "ros1", seed=7, image_root=sample.folder,
                       recording=recording)
    out = tmp_path / "out"
    assert main(["label", str(bag), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    for topic, msgtype in (("/robot/pose", "geometry_msgs/msg/PoseStamped"),
                           ("/robot/front/image", "sensor_msgs/msg/CompressedImage"),
                           ("/robot/objects", "std_msgs/msg/String")):
        assert any(line.split()[:2] == [topic, msgtype] for line in err.splitlines())
    assert "no odometry topic '/odom'" in err
    assert "--odom-topic" in err and "--image-topic" in err and "--detections-topic" in err
    status = main(["label", str(bag), "--out", str(out), "--odom-topic", "/robot/pose",
                   "--image-topic", "/robot/front/image", "--detections-topic",
                   "/robot/objects", "--templates", str(sample.templates)])
    assert status == 0, capsys.readouterr().err
    assert all(r["detected"] for r in journal(out).values()) and len(journal(out)) == 6


def test_a_ros2_demo_bag_without_a_tour_lists_its_topics(tmp_path, capsys):
    """What ``ros2 bag record`` of the talker demo holds: no odometry, no images."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(tmp_path / "talker", version=9) as writer:
        chatter = writer.add_connection("/topic", "std_msgs/msg/String", typestore=store)
        writer.add_connection("/rosout", "rcl_interfaces/msg/Log", typestore=store)
        for i in range(3):
            text = store.types["std_msgs/msg/String"](data=f"Hello World: {i}")
            writer.write(chatter, i * 500_000_000, store.serialize_cdr(text,
                                                                       "std_msgs/msg/String"))
    assert main(["label", str(tmp_path / "talker"), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"credalmap label: {tmp_path / 'talker'}: no odometry topic '/odom'")
    listed = [line.split() for line in err.splitlines() if line.startswith("  ")]
    assert listed == [["/rosout", "rcl_interfaces/msg/Log", "0", "messages"],
                      ["/topic", "std_msgs/msg/String", "3", "messages"]]
    assert "--odom-topic" in err and "Traceback" not in err


def test_image_type_picks_one_of_a_camera_s_streams(frames, sample, tmp_path):
    """A camera driver with image_transport records raw and compressed streams."""
    bag = tmp_path / "both.bag"
    cameras = (("/camera/image_raw", "raw"), ("/camera/image_raw/compressed", "compressed"))
    write_recorded_bag(bag, frames[:3], "ros1", seed=8, image_root=sample.folder,
                       recording=Recording(cameras=cameras))
    assert read_layout(bag).image.name == "/camera/image_raw/compressed"
    layout = read_layout(bag, Topics(image_type="raw"))
    assert (layout.image.name, layout.image_type) == ("/camera/image_raw", "raw")
    read = [r.frame for r in iter_bag_records(bag, BagReading(Topics(image_type="raw")))]
    assert len(read) == 3 and all(f.image.startswith(b"\x89PNG") for f in read)
    with pytest.raises(BagTopicsError, match="'/camera/image_raw' is sensor_msgs/msg/Image, "
                                             "not compressed image topic"):
        read_layout(bag, Topics(image="/camera/image_raw", image_type="compressed"))


def test_images_under_other_names_are_not_silently_ignored(frames, sample, tmp_path,
                                                           capsys):
    bag = tmp_path / "front.bag"
    write_recorded_bag(bag, frames[:4], "ros1", seed=9, image_root=sample.folder,
                       recording=Recording(cameras=(("/front/color", "compressed"),)))
    label_dataset(LabelingOptions(bag, tmp_path / "out"), io.StringIO())
    assert ("the bag's image topics ['/front/color'] have none of the default names"
            in capsys.readouterr().err)
    with pytest.raises(LabelingError, match="no image topic to detect objects in"):
        label_dataset(LabelingOptions(bag, tmp_path / "t", templates=sample.templates),
                      io.StringIO())


def test_slop_is_checked(sample, tmp_path):
    with pytest.raises(LabelingError, match="slop"):
        label_dataset(replace(LabelingOptions(sample.folder, tmp_path), slop=-1.0),
                      io.StringIO())
