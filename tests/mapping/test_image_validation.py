"""``relative_transform_matcher``: perception's image similarity as a relative pose, on real
photographs moved by a known rotation and shift."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from skimage import data

from mapping.closure_validation import ImageMatchValidator
from mapping.frame import Frame
from perception.relative import relative_transform_matcher

WINDOW = (slice(96, 416), slice(96, 416))
ORIGIN = np.array([96.0, 96.0])
METRES_PER_PIXEL = 0.01


def moved(image: np.ndarray, degrees: float, shift: tuple[float, float]) -> np.ndarray:
    """The 2x3 pixel map (window coordinates) of ``image`` rotated about its centre and
    shifted, as a matrix M with p_new = M [p_old, 1]."""
    full = cv2.getRotationMatrix2D((256.0, 256.0), degrees, 1.0)
    full[:, 2] += shift
    rotation = full[:, :2]
    # both views are cropped at ORIGIN: p' = p - o, so t' = R o + t - o
    return np.column_stack([rotation, rotation @ ORIGIN + full[:, 2] - ORIGIN])


def expected_pose(window_map: np.ndarray) -> tuple[float, float, float]:
    """The new view's pose in the old view's frame: the inverse map, in metres."""
    homogeneous = np.vstack([window_map, [0.0, 0.0, 1.0]])
    inverse = np.linalg.inv(homogeneous)
    theta = math.atan2(inverse[1, 0], inverse[0, 0])
    return (inverse[0, 2] * METRES_PER_PIXEL, inverse[1, 2] * METRES_PER_PIXEL, theta)


@pytest.fixture(scope="module")
def views():
    photo = data.camera()
    full = cv2.getRotationMatrix2D((256.0, 256.0), 6.0, 1.0)
    full[:, 2] += (14.0, -9.0)
    warped = cv2.warpAffine(photo, full, photo.shape[::-1], flags=cv2.INTER_LINEAR)
    return photo[WINDOW].copy(), warped[WINDOW].copy(), moved(photo, 6.0, (14.0, -9.0))


def test_overlapping_photos_give_the_known_relative_pose(views, tmp_path) -> None:
    old, new, window_map = views
    old_path = tmp_path / "old.png"
    cv2.imwrite(str(old_path), old)
    new_bytes = cv2.imencode(".png", new)[1].tobytes()
    validator = ImageMatchValidator(relative_transform_matcher(METRES_PER_PIXEL),
                                    (0.05, 0.05, 0.02))
    measurement = validator(Frame(1, 1.0, (0.0, 0.0, 0.0), image=new_bytes),
                            Frame(0, 0.0, (0.0, 0.0, 0.0), image=str(old_path)))
    assert measurement is not None and measurement.target == 0
    x, y, theta = expected_pose(window_map)
    assert measurement.pose[0] == pytest.approx(x, abs=0.01)  # one pixel
    assert measurement.pose[1] == pytest.approx(y, abs=0.01)
    assert measurement.pose[2] == pytest.approx(theta, abs=math.radians(0.5))
    assert abs(theta) > math.radians(5)  # the rotation is really there, and its sign


def test_photos_of_different_scenes_do_not_match(views) -> None:
    old, _, _ = views
    other = cv2.cvtColor(data.astronaut(), cv2.COLOR_RGB2GRAY)[WINDOW].copy()
    assert relative_transform_matcher(METRES_PER_PIXEL)(old, other) is None


def test_a_non_positive_scale_is_refused() -> None:
    with pytest.raises(ValueError, match="metres_per_pixel"):
        relative_transform_matcher(0.0)
