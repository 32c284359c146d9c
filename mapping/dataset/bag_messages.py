"""What the bag reader takes from each ROS message: a planar pose, an image, a stamp.

Poses come from nav_msgs/Odometry, geometry_msgs/PoseWithCovarianceStamped or
geometry_msgs/PoseStamped (x, y and the yaw of the orientation quaternion). Images come
from sensor_msgs/CompressedImage (its bytes as they are: JPEG or PNG) or sensor_msgs/Image
in any encoding rosbags-image converts (mono8, bgr8, rgb8, bgra8, mono16, Bayer, YUV ...),
made grey, as the detector sees it, and PNG-encoded. A stamp is the header's when it has
one that is set, else the bag's log time.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, Literal

from mapping.errors import MapInputError
from mapping.frame import Pose

ImageType = Literal["raw", "compressed"]
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
POSE_STAMPED_TYPE = "geometry_msgs/msg/PoseStamped"
POSE_COVARIANCE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
POSE_TYPES = (ODOMETRY_TYPE, POSE_COVARIANCE_TYPE, POSE_STAMPED_TYPE)
STRING_TYPE = "std_msgs/msg/String"
RAW_TYPE = "sensor_msgs/msg/Image"
COMPRESSED_TYPE = "sensor_msgs/msg/CompressedImage"
IMAGE_TYPES: dict[str, ImageType] = {RAW_TYPE: "raw", COMPRESSED_TYPE: "compressed"}


class ImageDecodeError(MapInputError):
    """An image message whose pixels cannot be read; the message says why."""


def pose_of(message: Any, msgtype: str) -> Pose:
    """(x, y, yaw) of a pose message of one of ``POSE_TYPES``."""
    pose = message.pose if msgtype == POSE_STAMPED_TYPE else message.pose.pose
    q = pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return (float(pose.position.x), float(pose.position.y), yaw)


def stamp_of(message: Any, log_time: int) -> int:
    """The header stamp in nanoseconds, or ``log_time`` when the message has no header or
    its stamp is zero (not set)."""
    header = getattr(message, "header", None)
    if header is None:
        return log_time
    stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
    return stamp if stamp > 0 else log_time


def image_bytes(message: Any, image_type: ImageType) -> bytes:
    """The encoded image of a message: compressed bytes as they are, raw pixels as a grey
    PNG. ``ImageDecodeError`` when a raw image's encoding or size is wrong."""
    if image_type == "compressed":
        return bytes(message.data)
    import cv2
    from rosbags.image import ImageError, message_to_cvimage

    try:
        grey = message_to_cvimage(_unpadded(message), "mono8")
    except (ImageError, TypeError, ValueError) as error:
        raise ImageDecodeError(f"sensor_msgs/Image ({message.encoding}, "
                               f"{message.width}x{message.height}): {error}") from error
    ok, encoded = cv2.imencode(".png", grey)
    if not ok:
        raise ImageDecodeError("a sensor_msgs/Image could not be PNG-encoded")
    return encoded.tobytes()


def _unpadded(message: Any) -> Any:
    """The image with its rows' padding removed: ``step`` may exceed the bytes of a row's
    pixels (drivers align rows), which the converter does not expect."""
    import numpy as np
    from rosbags.image.image import to_cvtype

    depth, _, _, channels = to_cvtype(message.encoding)
    height, row = int(message.height), int(message.width) * channels * depth // 8
    data = np.asarray(message.data, dtype=np.uint8)
    step = int(message.step)
    if step > row and len(data) >= height * step:
        data = np.ascontiguousarray(data[: height * step].reshape(height, step)[:, :row])
    return SimpleNamespace(height=height, width=int(message.width), encoding=message.encoding,
                           is_bigendian=message.is_bigendian, data=data.reshape(-1))
