"""Recorded tours: the dataset folder format and ROS bags, read and written as frame streams.

* ``mapping.dataset.folder``: ``meta.json`` + ``frames.jsonl`` (+ ``images/``), see there;
* ``mapping.dataset.rosbag``: ROS1 .bag, ROS2 sqlite3 and MCAP: a pose topic, camera
  images and std_msgs/String detections records, paired by their stamps
  (``mapping.dataset.sync``); the topics: ``mapping.dataset.bag_topics``, the messages:
  ``mapping.dataset.bag_messages``;
* ``mapping.dataset.records``: what the readers yield per record; the JSON frame record
  both use is ``mapping.frame_json``.

Readers are generators of ``mapping.frame.Frame`` and raise ``DatasetError`` naming the
file and line (or bag time) of the first bad record; ``iter_records`` and
``iter_bag_records`` give every record instead (a ``Record``: the frame, or why
there is none), for readers that skip bad records.
"""

from mapping.dataset.bag_messages import ImageType
from mapping.dataset.bag_topics import (
    DEFAULT_IMAGE_TOPICS,
    BagLayout,
    BagTopicsError,
    TopicInfo,
    Topics,
)
from mapping.dataset.errors import DatasetError
from mapping.dataset.folder import (
    FRAMES,
    META,
    DatasetInfo,
    iter_frames,
    iter_records,
    read_info,
    write_folder,
)
from mapping.dataset.records import Record
from mapping.dataset.rosbag import (
    BagReading,
    iter_bag_frames,
    iter_bag_records,
    read_layout,
    write_bag,
)
from mapping.dataset.sync import DEFAULT_SLOP

__all__ = [
    "DEFAULT_IMAGE_TOPICS",
    "DEFAULT_SLOP",
    "FRAMES",
    "META",
    "BagLayout",
    "BagReading",
    "BagTopicsError",
    "DatasetError",
    "DatasetInfo",
    "ImageType",
    "Record",
    "TopicInfo",
    "Topics",
    "iter_bag_frames",
    "iter_bag_records",
    "iter_frames",
    "iter_records",
    "read_info",
    "read_layout",
    "write_bag",
    "write_folder",
]
