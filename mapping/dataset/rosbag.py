"""Reader and writer of tours as ROS bags (ROS1 .bag, ROS2 sqlite3 and MCAP) via ``rosbags``.

Topics (``Topics``): nav_msgs/Odometry, an optional sensor_msgs/CompressedImage (or Image)
and std_msgs/String detections holding one frame record as JSON (``mapping.frame_json``).
A frame is one detections message, with the latest odometry at or before its time and the
image of exactly its time. The topics and the pairing: docs/datasets.md, "ROS bags".
"""

from __future__ import annotations

import json
import math
import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from mapping.dataset.errors import DatasetError
from mapping.dataset.records import Record, claimed_index, strict_frames
from mapping.frame import Frame, Pose
from mapping.frame_json import RecordError, frame_from_record, frame_to_record

BagKind = Literal["ros1", "sqlite3", "mcap"]
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
STRING_TYPE = "std_msgs/msg/String"
COMPRESSED_TYPE = "sensor_msgs/msg/CompressedImage"
RAW_TYPE = "sensor_msgs/msg/Image"


@dataclass(frozen=True)
class Topics:
    odometry: str = "/odom"
    detections: str = "/detections"
    image: str = "/camera/image/compressed"
    raw_images: bool = False


def write_bag(
    path: str | os.PathLike[str], frames: Iterable[Frame], kind: BagKind = "ros1",
    topics: Topics = Topics(), image_root: str | os.PathLike[str] | None = None,
) -> None:
    """Write frames as a bag. Images given as paths are read relative to ``image_root``."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    target = Path(path)
    writer: Writer1 | Writer2
    if kind == "ros1":
        typestore = get_typestore(Stores.ROS1_NOETIC)
        writer = Writer1(target)
        serialize = typestore.serialize_ros1
    elif kind in ("sqlite3", "mcap"):
        typestore = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(target, version=9, storage_plugin=plugin)
        serialize = typestore.serialize_cdr
    else:
        raise DatasetError(str(target), f"unknown bag kind {kind!r}; choose ros1, sqlite3 "
                                        "or mcap")
    image_type = RAW_TYPE if topics.raw_images else COMPRESSED_TYPE
    with writer:
        odometry = writer.add_connection(topics.odometry, ODOMETRY_TYPE, typestore=typestore)
        detections = writer.add_connection(topics.detections, STRING_TYPE, typestore=typestore)
        images = writer.add_connection(topics.image, image_type, typestore=typestore)
        for frame in frames:
            stamp = round(frame.timestamp * 1e9)
            writer.write(odometry, stamp, serialize(
                _odometry_message(typestore, frame.odometry, stamp, kind), ODOMETRY_TYPE))
            image = _image_bytes(frame.image, image_root)
            if image is not None:
                try:
                    message = _image_message(typestore, image, stamp, kind, topics.raw_images)
                except RecordError as error:
                    raise DatasetError(str(target), f"frame {frame.index}: {error}") from error
                writer.write(images, stamp, serialize(message, image_type))
            record = frame_to_record(frame, with_odometry=False)
            record.pop("image", None)
            text = typestore.types[STRING_TYPE](data=json.dumps(record))
            writer.write(detections, stamp, serialize(text, STRING_TYPE))


def iter_bag_frames(path: str | os.PathLike[str], topics: Topics = Topics()) -> Iterator[Frame]:
    """The bag's frames in time order, one at a time; the first bad record raises
    ``DatasetError`` naming the bag and its time stamp."""
    return strict_frames(iter_bag_records(path, topics))


def iter_bag_records(path: str | os.PathLike[str], topics: Topics = Topics()) -> Iterator[Record]:
    """Every detections message of the bag as a ``Record``, bad ones included (in time
    order, no order checks), for readers that skip bad records. A bag that cannot be
    opened, has no detections topic or holds a message that cannot be deserialised
    raises ``DatasetError``: what follows such a message cannot be trusted."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    source = Path(path)
    try:
        reader = AnyReader([source], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except (AnyReaderError, FileNotFoundError) as error:
        raise DatasetError(str(source), f"not a readable ROS bag ({error})") from error
    try:
        wanted = {topics.odometry, topics.detections, topics.image}
        connections = [c for c in reader.connections if c.topic in wanted]
        if not any(c.topic == topics.detections for c in connections):
            raise DatasetError(str(source), f"no {topics.detections!r} topic; topics are "
                                            f"{sorted({c.topic for c in reader.connections})}")
        state = _Assembler(source, topics)
        group: list[tuple[str, object]] = []
        group_stamp: int | None = None
        for connection, stamp, raw in reader.messages(connections=connections):
            if group_stamp is not None and stamp != group_stamp:
                yield from state.records(group, group_stamp)
                group = []
            group_stamp = stamp
            try:
                message = reader.deserialize(raw, connection.msgtype)
            except (ValueError, IndexError, struct.error) as error:
                raise DatasetError(f"{source}@{stamp}ns", f"a {connection.topic!r} message "
                                   f"cannot be deserialised ({error})") from error
            group.append((connection.topic, message))
        if group_stamp is not None:
            yield from state.records(group, group_stamp)
    finally:
        reader.close()


class _Assembler:
    """Turns the messages of one time stamp into records, remembering the odometry."""

    def __init__(self, source: Path, topics: Topics) -> None:
        self.source = source
        self.topics = topics
        self.odometry: Pose | None = None

    def records(self, group: list[tuple[str, object]], stamp: int) -> Iterator[Record]:
        where = f"{self.source}@{stamp}ns"
        image: bytes | None = None
        image_problem = ""
        texts: list[object] = []
        for topic, message in group:
            if topic == self.topics.odometry:
                self.odometry = _pose_of(message)
            elif topic == self.topics.image:
                try:
                    image = _decoded_image(message, self.topics.raw_images)
                except RecordError as error:
                    image_problem = f"its image: {error}"
            else:
                texts.append(getattr(message, "data", None))
        for text in texts:
            yield self._record(where, text, image, image_problem)

    def _record(self, where: str, text: object, image: bytes | None, image_problem: str
                ) -> Record:
        if not isinstance(text, str):
            return Record(where, None, "detections are not text (std_msgs/String)")
        try:
            record = json.loads(text)
        except json.JSONDecodeError as error:
            return Record(where, None, f"detections are not valid JSON ({error})")
        claimed = claimed_index(record)
        if self.odometry is None:
            return Record(where, None, f"detections before any {self.topics.odometry!r} "
                                       "message: no odometry for this frame", claimed)
        if image_problem:
            return Record(where, None, image_problem, claimed)
        try:
            frame = frame_from_record(record, self.odometry, image)
        except RecordError as error:
            return Record(where, None, str(error), claimed)
        return Record(where, frame, index=frame.index)


def _odometry_message(typestore, pose: Pose, stamp: int, kind: BagKind):
    types = typestore.types
    x, y, theta = pose
    header = _header(typestore, stamp, kind, "odom")
    orientation = types["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0))
    position = types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0)
    zero = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return types[ODOMETRY_TYPE](
        header=header,
        child_frame_id="base_link",
        pose=types["geometry_msgs/msg/PoseWithCovariance"](
            pose=types["geometry_msgs/msg/Pose"](position=position, orientation=orientation),
            covariance=np.zeros(36)),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](
            twist=types["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
            covariance=np.zeros(36)),
    )


def _header(typestore, stamp: int, kind: BagKind, frame_id: str):
    time = typestore.types["builtin_interfaces/msg/Time"](sec=stamp // 10**9,
                                                          nanosec=stamp % 10**9)
    header_type = typestore.types["std_msgs/msg/Header"]
    if kind == "ros1":
        return header_type(seq=0, stamp=time, frame_id=frame_id)
    return header_type(stamp=time, frame_id=frame_id)


def _pose_of(message) -> Pose:
    pose = message.pose.pose
    q = pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return (float(pose.position.x), float(pose.position.y), yaw)


def _image_bytes(image: str | bytes | None, root: str | os.PathLike[str] | None) -> bytes | None:
    if image is None or isinstance(image, bytes):
        return image
    return (Path(root or ".") / image).read_bytes()


def _image_message(typestore, data: bytes, stamp: int, kind: BagKind, raw: bool):
    header = _header(typestore, stamp, kind, "camera")
    if not raw:
        fmt = "png" if data.startswith(b"\x89PNG") else "jpeg"
        return typestore.types[COMPRESSED_TYPE](
            header=header, format=fmt, data=np.frombuffer(data, dtype=np.uint8))
    import cv2

    pixels = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if pixels is None:
        raise RecordError("image: cannot be decoded, so not written as sensor_msgs/Image")
    height, width = pixels.shape[:2]
    return typestore.types[RAW_TYPE](
        header=header, height=height, width=width, encoding="bgr8", is_bigendian=0,
        step=width * 3, data=pixels.reshape(-1))


def _decoded_image(message, raw: bool) -> bytes:
    if not raw:
        return bytes(message.data)
    import cv2

    channels = {"bgr8": 3, "rgb8": 3, "mono8": 1}.get(message.encoding)
    if channels is None:
        raise RecordError(f"unsupported image encoding {message.encoding!r}")
    data = np.asarray(message.data, dtype=np.uint8)
    if data.size != message.height * message.width * channels:
        raise RecordError(f"{data.size} bytes for a {message.width} x {message.height} "
                          f"{message.encoding} image")
    pixels = data.reshape(message.height, message.width, channels)
    if message.encoding == "rgb8":
        pixels = pixels[:, :, ::-1]
    ok, encoded = cv2.imencode(".png", pixels)
    if not ok:
        raise RecordError("could not PNG-encode a sensor_msgs/Image")
    return encoded.tobytes()
