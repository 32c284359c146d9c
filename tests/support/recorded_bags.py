"""Bags written the way a robot records them, with rosbags' own writers (not the
project's ``write_bag``, so the reader is tested against data it did not make).

Timing of ``write_recorded_bag``: the tour's stops are camera frames at 3-5 Hz with
jitter; the robot stands at each stop for the middle 70% of the time around its frame
and drives between stops along SE(2) geodesics; odometry is sampled at 10 Hz (with
jitter) from that motion; each header stamp is the sensor's time and the log time is
later by a transport latency; the detector's std_msgs/String record (its "timestamp"
the image's header stamp) is logged 35 ms after its image. A camera on its own clock
(``camera_clock="device"``) stamps seconds since it booted; a detector then stamps its
records with the time it received the image.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from mapping.dataset.sync import interpolate
from mapping.frame import Frame, Pose
from mapping.frame_json import frame_to_record

NS = 1_000_000_000
START = 1_700_000_000.0  # an epoch time, as a robot's clock gives
IMAGE_TYPES = {"compressed": "sensor_msgs/msg/CompressedImage", "raw": "sensor_msgs/msg/Image"}
ODOMETRY_TYPES = {"odometry": "nav_msgs/msg/Odometry",
                  "pose": "geometry_msgs/msg/PoseStamped",
                  "pose_covariance": "geometry_msgs/msg/PoseWithCovarianceStamped"}


@dataclass(frozen=True)
class Recording:
    """What a recording is: its topics and types, and its clocks."""

    odometry_topic: str = "/odom"
    pose_type: str = "odometry"
    cameras: tuple[tuple[str, str], ...] = (("/camera/image/compressed", "compressed"),)
    """(topic, "compressed" or "raw") per stream of the camera, each of every image;
    raw is sensor_msgs/Image in bgr8 with padded rows."""
    detections_topic: str | None = "/detections"
    record_delay: float = 0.035
    camera_clock: str = "ros"  # "device": the camera stamps from its own clock, since boot
    with_images: bool = True


@dataclass(frozen=True)
class Written:
    """The stamps the bag holds: each frame's camera time, and the odometry samples."""

    frame_stamps: list[int]
    odometry: list[tuple[int, Pose]]


def write_recorded_bag(path: Path, frames: list[Frame], kind: str, seed: int,
                       recording: Recording = Recording(), image_root: Path | None = None
                       ) -> Written:
    rng = np.random.default_rng(seed)
    times = [START + 0.5]
    for _ in frames[1:]:
        times.append(times[-1] + 1.0 / rng.uniform(3.0, 5.0))
    messages: list[tuple[int, str, object]] = []  # (log time ns, topic, message)
    store, serialize, writer = _writer(path, kind)
    odometry = []
    t = START
    while t < times[-1] + 0.5:
        pose = _robot_pose(frames, times, t)
        stamp = round(t * NS)
        odometry.append((stamp, pose))
        messages.append((stamp + _latency(rng, 0.002, 0.01), recording.odometry_topic,
                         _pose_message(store, recording.pose_type, pose, stamp, kind)))
        t += 0.1 + rng.normal(0.0, 0.004)
    device = recording.camera_clock == "device"
    for frame, time in zip(frames, times, strict=True):
        stamp = round(time * NS)
        image_log = stamp + _latency(rng, 0.01, 0.03)
        camera_stamp = stamp - round((START - 12.0) * NS) if device else stamp
        if recording.with_images and frame.image is not None:
            data = frame.image if isinstance(frame.image, bytes) else (
                (image_root / frame.image).read_bytes())
            for topic, image_type in recording.cameras:
                messages.append((image_log, topic, _image_message(
                    store, image_type, data, camera_stamp, kind)))
        if recording.detections_topic is not None:
            record_log = image_log + round(recording.record_delay * NS)
            record = frame_to_record(frame, with_odometry=False)
            record.pop("image", None)
            record["timestamp"] = (record_log if device else camera_stamp) / NS
            text = store.types["std_msgs/msg/String"](data=json.dumps(record))
            messages.append((record_log, recording.detections_topic, text))
    types = {recording.odometry_topic: ODOMETRY_TYPES[recording.pose_type]}
    if recording.detections_topic is not None:
        types[recording.detections_topic] = "std_msgs/msg/String"
    if recording.with_images:
        types |= {topic: IMAGE_TYPES[image_type] for topic, image_type in recording.cameras}
    with writer:
        connections = {topic: writer.add_connection(topic, msgtype, typestore=store)
                       for topic, msgtype in types.items()}
        for log_time, topic, message in sorted(messages, key=lambda m: m[0]):
            writer.write(connections[topic], log_time, serialize(message, types[topic]))
    return Written([round(time * NS) for time in times], odometry)


def _writer(path: Path, kind: str):
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    if kind == "ros1":
        store = get_typestore(Stores.ROS1_NOETIC)
        return store, store.serialize_ros1, Writer1(path)
    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
    return store, store.serialize_cdr, Writer2(path, version=9, storage_plugin=plugin)


def _latency(rng: np.random.Generator, low: float, high: float) -> int:
    return round(rng.uniform(low, high) * NS)


def _robot_pose(frames: list[Frame], times: list[float], t: float) -> Pose:
    """Standing at stop k for the middle 70% of the time around its frame, driving the
    geodesic to stop k + 1 in between."""
    k = int(np.searchsorted(times, t, side="right")) - 1
    if k < 0:
        return frames[0].odometry
    if k >= len(frames) - 1:
        return frames[-1].odometry
    span = times[k + 1] - times[k]
    leave, arrive = times[k] + 0.35 * span, times[k + 1] - 0.35 * span
    fraction = min(max((t - leave) / (arrive - leave), 0.0), 1.0)
    return interpolate(frames[k].odometry, frames[k + 1].odometry, fraction)


def _header(store, stamp: int, kind: str, frame_id: str):
    time = store.types["builtin_interfaces/msg/Time"](sec=stamp // NS, nanosec=stamp % NS)
    fields = {"stamp": time, "frame_id": frame_id}
    if kind == "ros1":
        fields["seq"] = 0
    return store.types["std_msgs/msg/Header"](**fields)


def _pose_message(store, pose_type: str, pose: Pose, stamp: int, kind: str):
    types = store.types
    x, y, theta = pose
    geometry = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
        orientation=types["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2)))
    header = _header(store, stamp, kind, "odom")
    if pose_type == "pose":
        return types["geometry_msgs/msg/PoseStamped"](header=header, pose=geometry)
    with_covariance = types["geometry_msgs/msg/PoseWithCovariance"](
        pose=geometry, covariance=np.eye(6).reshape(-1) * 0.01)
    if pose_type == "pose_covariance":
        return types["geometry_msgs/msg/PoseWithCovarianceStamped"](header=header,
                                                                     pose=with_covariance)
    still = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = types["geometry_msgs/msg/TwistWithCovariance"](
        twist=types["geometry_msgs/msg/Twist"](linear=still, angular=still),
        covariance=np.zeros(36))
    return types["nav_msgs/msg/Odometry"](header=header, child_frame_id="base_link",
                                           pose=with_covariance, twist=twist)


def _image_message(store, image_type: str, data: bytes, stamp: int, kind: str):
    header = _header(store, stamp, kind, "camera")
    if image_type == "compressed":
        return store.types["sensor_msgs/msg/CompressedImage"](
            header=header, format="png", data=np.frombuffer(data, np.uint8))
    pixels = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    height, width = pixels.shape[:2]
    padded = np.zeros((height, width * 3 + 4), np.uint8)  # rows aligned, as drivers do
    padded[:, : width * 3] = pixels.reshape(height, -1)
    return store.types["sensor_msgs/msg/Image"](
        header=header, height=height, width=width, encoding="bgr8", is_bigendian=0,
        step=width * 3 + 4, data=padded.reshape(-1))
