"""Recorded tours: the dataset folder format and ROS bags, read and written as frame streams.

* ``mapping.dataset.folder``: ``meta.json`` + ``frames.jsonl`` (+ ``images/``), see there;
* ``mapping.dataset.rosbag``: ROS1 .bag, ROS2 sqlite3 and MCAP with nav_msgs/Odometry,
  an image topic and a std_msgs/String detections topic;
* ``mapping.dataset.records``: what the readers yield per record; the JSON frame record
  both use is ``mapping.frame_json``.

Readers are generators of ``mapping.frame.Frame`` and raise ``DatasetError`` naming the
file and line (or bag time) of the first bad record; ``iter_records`` and
``iter_bag_records`` give every record instead (a ``Record``: the frame, or why
there is none), for readers that skip bad records.
"""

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
from mapping.dataset.rosbag import Topics, iter_bag_frames, iter_bag_records, write_bag

__all__ = [
    "FRAMES",
    "META",
    "DatasetError",
    "DatasetInfo",
    "Record",
    "Topics",
    "iter_bag_frames",
    "iter_bag_records",
    "iter_frames",
    "iter_records",
    "read_info",
    "write_bag",
    "write_folder",
]
