"""Reader and writer of tours as ROS bags (ROS1 .bag, ROS2 sqlite3 and MCAP) via ``rosbags``.

Topics (``Topics``, ``mapping.dataset.bag_topics``): a pose topic (nav_msgs/Odometry,
geometry_msgs/PoseStamped or PoseWithCovarianceStamped), camera images
(sensor_msgs/Image or CompressedImage) and std_msgs/String detections records, each one
frame record as JSON (``mapping.frame_json``). Frames are the images, each with the
detections record and odometry of its time (``mapping.dataset.sync``), and the records no
image is near. A frame's index is its place in that stream, 0, 1, 2, ...; a record's own
``index`` only names it for the ``relative`` measurements of later records. The topics,
the pairing and the writer: docs/datasets.md, "ROS bags".
"""

from __future__ import annotations

import json
import math
import os
import struct
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from mapping.dataset.bag_messages import (
    COMPRESSED_TYPE,
    ODOMETRY_TYPE,
    RAW_TYPE,
    STRING_TYPE,
    ImageDecodeError,
    image_bytes,
    pose_of,
    stamp_of,
)
from mapping.dataset.bag_topics import WRITTEN_IMAGE_TOPICS, BagLayout, Topics, bag_layout
from mapping.dataset.errors import DatasetError
from mapping.dataset.records import Record, claimed_index, strict_frames
from mapping.dataset.sync import (
    DEFAULT_HORIZON,
    DEFAULT_SLOP,
    NS,
    Kind,
    Message,
    Synced,
    synchronise,
)
from mapping.errors import MapInputError
from mapping.frame import Frame, Pose
from mapping.frame_json import RecordError, frame_from_record, frame_to_record
from ontology.errors import InternalError

BagKind = Literal["ros1", "sqlite3", "mcap"]


@dataclass(frozen=True)
class BagReading:
    """How a bag becomes frames: its topics, the pairing slop (seconds), and whether an
    image needs a detections record to be a frame (it does unless the caller detects
    objects in images itself)."""

    topics: Topics = Topics()
    slop: float = DEFAULT_SLOP
    require_records: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.slop) and self.slop >= 0.0):
            raise MapInputError(f"slop must be a number of seconds >= 0, got {self.slop}")


def read_layout(path: str | os.PathLike[str], topics: Topics | None = None) -> BagLayout:
    """What the bag offers for a tour (``BagTopicsError`` when it cannot make one)."""
    with _open(Path(path)) as reader:
        return bag_layout(Path(path), reader.connections, topics or Topics())


def iter_bag_frames(path: str | os.PathLike[str], reading: BagReading = BagReading()
                    ) -> Iterator[Frame]:
    """The bag's frames in time order, one at a time; the first bad record raises
    ``DatasetError`` naming the bag and its time stamp."""
    return strict_frames(iter_bag_records(path, reading))


def iter_bag_records(path: str | os.PathLike[str], reading: BagReading = BagReading()
                     ) -> Iterator[Record]:
    """Every frame of the bag as a ``Record``, bad ones included, in stamp order. A bag
    that cannot be opened or lacks the topics raises ``DatasetError`` before the first;
    a message that cannot be deserialised raises it after the frames before it: what
    follows such a message cannot be trusted."""
    source = Path(path)
    with _open(source) as reader:
        layout = bag_layout(source, reader.connections, reading.topics)
        stream = _Messages(reader, layout)
        framer = _Framer(source, layout, reading)
        streams: list[Kind] = ["odometry"]
        if layout.image_count:
            streams.append("image")
        if layout.record_count:
            streams.append("record")
        for synced in synchronise(stream, reading.slop, DEFAULT_HORIZON, streams):
            yield framer.record(synced)
        if stream.error is not None:
            raise stream.error


@contextmanager
def _open(source: Path) -> Iterator[Any]:
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    try:
        reader = AnyReader([source], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except (AnyReaderError, OSError) as error:
        raise DatasetError(str(source), f"not a readable ROS bag ({error})") from error
    try:
        yield reader
    finally:
        reader.close()


class _Messages:
    """The tour's messages in log-time order as ``sync.Message``s; iteration ends at a
    message that cannot be deserialised, kept in ``error``."""

    def __init__(self, reader, layout: BagLayout) -> None:
        self.reader = reader
        self.layout = layout
        self.error: DatasetError | None = None

    def __iter__(self) -> Iterator[Message]:
        layout = self.layout
        roles = {layout.odometry.name: "odometry"}
        if layout.image is not None:
            roles[layout.image.name] = "image"
        if layout.detections is not None:
            roles[layout.detections.name] = "record"
        chosen = {(t.name, t.msgtype) for t in (layout.odometry, layout.image,
                                                layout.detections) if t is not None}
        connections = [c for c in self.reader.connections if (c.topic, c.msgtype) in chosen]
        for connection, log_time, raw in self.reader.messages(connections=connections):
            try:
                message = self.reader.deserialize(raw, connection.msgtype)
            except (ValueError, IndexError, KeyError, struct.error) as error:
                self.error = DatasetError(f"{layout.path}@{log_time}ns", (
                    f"a {connection.topic!r} message cannot be deserialised ({error})"))
                return
            role = roles[connection.topic]
            if role == "odometry":
                yield Message("odometry", stamp_of(message, log_time), log_time,
                              pose_of(message, connection.msgtype))
            elif role == "image":
                yield Message("image", stamp_of(message, log_time), log_time, message)
            else:
                parsed = _parsed_record(message.data)
                stamp = _record_stamp(parsed)
                yield Message("record", log_time if stamp is None else stamp, log_time,
                              parsed)


def _parsed_record(text: str) -> dict | str:
    """The record's JSON object, or why it is none."""
    try:
        record = json.loads(text)
    except json.JSONDecodeError as error:
        return f"detections are not valid JSON ({error})"
    if not isinstance(record, dict):
        return f"a frame record is a JSON object, got {type(record).__name__}"
    return record


def _record_stamp(record: dict | str) -> int | None:
    """A record's stamp: its ``timestamp`` (seconds), which a detector copies from the
    header of the image it ran on; None when it has none that is a finite number."""
    value = record.get("timestamp") if isinstance(record, dict) else None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value):
        return None
    return round(value * NS)


class _Framer:
    """Numbers the synchronised frames and turns each into a ``Record``."""

    def __init__(self, source: Path, layout: BagLayout, reading: BagReading) -> None:
        self.source = source
        self.layout = layout
        self.reading = reading
        self.next_index = 0
        self.frame_of_record: dict[int, int] = {}  # a record's own index -> frame index

    def record(self, synced: Synced) -> Record:
        index = self.next_index
        self.next_index += 1
        where = f"{self.source}@{synced.stamp}ns"
        parts = frozenset(p for p, m in (("image", synced.image), ("record", synced.record),
                                         ("odometry", synced.odometry)) if m is not None)
        record = synced.record.value if synced.record is not None else None
        claimed = claimed_index(record)
        if claimed is not None:
            self.frame_of_record.setdefault(claimed, index)
        try:
            frame = self._frame(synced, index, record)
        except RecordError as error:
            return Record(where, None, str(error), index, parts)
        return Record(where, frame, index=index, parts=parts)

    def _frame(self, synced: Synced, index: int, record: dict | str | None) -> Frame:
        slop = self.reading.slop
        if isinstance(record, str):
            raise RecordError(record)
        if synced.odometry is None:
            nearest = ("the bag has no odometry message" if synced.odometry_gap is None
                       else f"the nearest is {synced.odometry_gap:.3f} s away")
            raise RecordError(f"no odometry within {slop:g} s of its stamp ({nearest})")
        image = None
        if synced.image is not None:
            if self.layout.image_type is None:
                raise InternalError("an image from a bag layout without an image type")
            try:
                image = image_bytes(synced.image.value, self.layout.image_type)
            except ImageDecodeError as error:
                raise RecordError(f"its image: {error}") from error
        timestamp = synced.stamp / NS
        if record is None:
            if self.reading.require_records and self.layout.detections is not None:
                raise RecordError(f"image without a detections record within {slop:g} s")
            return Frame(index, timestamp, synced.odometry, image=image)
        if "timestamp" in record and _record_stamp(record) is None:
            raise RecordError("timestamp: must be a finite number of seconds, got "
                              f"{record['timestamp']!r}")
        renumbered = {**record, "index": index, "timestamp": timestamp,
                      "relative": self._relative(record.get("relative", []))}
        return frame_from_record(renumbered, synced.odometry, image)

    def _relative(self, measurements: object) -> object:
        """The measurements with their targets (records' own indices) as frame indices;
        what is not a list of measurements is left for the frame reader to refuse."""
        if not isinstance(measurements, list):
            return measurements
        renumbered = []
        for position, m in enumerate(measurements):
            target = m.get("target") if isinstance(m, dict) else None
            if isinstance(target, int) and not isinstance(target, bool):
                if target not in self.frame_of_record:
                    raise RecordError(f"relative[{position}].target: {target} names no "
                                      "earlier record of this bag")
                m = {**m, "target": self.frame_of_record[target]}
            renumbered.append(m)
        return renumbered


# -- writing ----------------------------------------------------------------------------

def write_bag(
    path: str | os.PathLike[str], frames: Iterable[Frame], kind: BagKind = "ros1",
    topics: Topics | None = None, image_root: str | os.PathLike[str] | None = None,
) -> None:
    """Write frames as a bag, every topic at the frame's time (header stamps and log
    times alike). Images given as paths are read relative to ``image_root``."""
    topics = topics or Topics()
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
    raw = topics.image_type == "raw"
    image_type = RAW_TYPE if raw else COMPRESSED_TYPE
    image_topic = topics.image or WRITTEN_IMAGE_TOPICS["raw" if raw else "compressed"]
    with writer:
        odometry = writer.add_connection(topics.odometry, ODOMETRY_TYPE, typestore=typestore)
        detections = writer.add_connection(topics.detections, STRING_TYPE, typestore=typestore)
        images = writer.add_connection(image_topic, image_type, typestore=typestore)
        for frame in frames:
            stamp = round(frame.timestamp * NS)
            writer.write(odometry, stamp, serialize(
                odometry_message(typestore, frame.odometry, stamp, kind), ODOMETRY_TYPE))
            image = _image_bytes(frame.image, image_root)
            if image is not None:
                try:
                    message = _image_message(typestore, image, stamp, kind, raw)
                except RecordError as error:
                    raise DatasetError(str(target), f"frame {frame.index}: {error}") from error
                writer.write(images, stamp, serialize(message, image_type))
            record = frame_to_record(frame, with_odometry=False)
            record.pop("image", None)
            text = typestore.types[STRING_TYPE](data=json.dumps(record))
            writer.write(detections, stamp, serialize(text, STRING_TYPE))


def odometry_message(typestore, pose: Pose, stamp: int, kind: BagKind):
    """A nav_msgs/Odometry of ``pose`` stamped ``stamp`` (ns) in frame ``odom``."""
    import numpy as np

    types = typestore.types
    x, y, theta = pose
    header = header_message(typestore, stamp, kind, "odom")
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


def header_message(typestore, stamp: int, kind: BagKind, frame_id: str):
    """A std_msgs/Header stamped ``stamp`` (ns); ROS 1 headers also have ``seq``."""
    time = typestore.types["builtin_interfaces/msg/Time"](sec=stamp // NS, nanosec=stamp % NS)
    header_type = typestore.types["std_msgs/msg/Header"]
    if kind == "ros1":
        return header_type(seq=0, stamp=time, frame_id=frame_id)
    return header_type(stamp=time, frame_id=frame_id)


def _image_bytes(image: str | bytes | None, root: str | os.PathLike[str] | None) -> bytes | None:
    if image is None or isinstance(image, bytes):
        return image
    return (Path(root or ".") / image).read_bytes()


def _image_message(typestore, data: bytes, stamp: int, kind: BagKind, raw: bool):
    import numpy as np

    header = header_message(typestore, stamp, kind, "camera")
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
