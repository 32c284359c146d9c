"""Image matching as a loop-closure validator, on real photographs: ``downward_motion``
reads a known rotation and shift back as a relative pose; a forward view gives the
same-place constraint; the ratio test over rivals."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from skimage import data

from mapping.closure_validation import (
    SAME_PLACE_SIGMAS,
    ImageMatchValidator,
    ViewCriteria,
    ViewMatch,
)
from mapping.frame import Frame
from perception.errors import PerceptionInputError
from perception.images import decode_gray, read_gray
from perception.relative import (
    FrameMatcher,
    Similarity2D,
    downward_motion,
    relative_transform,
)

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


def grey(image: str | bytes) -> np.ndarray:
    return decode_gray(image, "test") if isinstance(image, bytes) else read_gray(image)


def downward(new: Frame, old: Frame) -> ViewMatch:
    """A camera looking at the floor: the match is a metric relative pose."""
    found = relative_transform(grey(old.image), grey(new.image))
    pose = None if found.similarity is None else downward_motion(found.similarity,
                                                                 METRES_PER_PIXEL)
    return ViewMatch(found.inliers, found.coverage, pose)


def test_overlapping_photos_give_the_known_relative_pose(views, tmp_path) -> None:
    old, new, window_map = views
    old_path = tmp_path / "old.png"
    cv2.imwrite(str(old_path), old)
    new_bytes = cv2.imencode(".png", new)[1].tobytes()
    validator = ImageMatchValidator(downward, ViewCriteria(metric_sigmas=(0.05, 0.05, 0.02)))
    measurement = validator(Frame(1, 1.0, (0.0, 0.0, 0.0), image=new_bytes),
                            Frame(0, 0.0, (0.0, 0.0, 0.0), image=str(old_path)))
    assert measurement is not None and measurement.target == 0
    x, y, theta = expected_pose(window_map)
    assert measurement.pose[0] == pytest.approx(x, abs=0.01)  # one pixel
    assert measurement.pose[1] == pytest.approx(y, abs=0.01)
    assert measurement.pose[2] == pytest.approx(theta, abs=math.radians(0.5))
    assert abs(theta) > math.radians(5)  # the rotation is really there, and its sign


    assert measurement.sigmas == (0.05, 0.05, 0.02)


def frames_of(*images: np.ndarray) -> list[Frame]:
    return [Frame(i, float(i), (0.0, 0.0, 0.0), image=cv2.imencode(".png", image)[1].tobytes())
            for i, image in enumerate(images)]


def forward(matcher: FrameMatcher):
    """A forward camera: a match says "the same view" only."""
    def match(new: Frame, old: Frame) -> ViewMatch:
        found = matcher.match(old.index, old.image, new.index, new.image)
        return ViewMatch(found.inliers, found.coverage)
    return match


def test_a_forward_view_gives_the_same_place_constraint_and_other_scenes_nothing(views):
    old, new, _ = views
    other = cv2.cvtColor(data.astronaut(), cv2.COLOR_RGB2GRAY)[WINDOW].copy()
    first, revisit, elsewhere = frames_of(old, new, other)
    validator = ImageMatchValidator(forward(FrameMatcher()))
    measurement = validator(revisit, first)
    assert measurement.pose == (0.0, 0.0, 0.0) and measurement.sigmas == SAME_PLACE_SIGMAS
    assert validator.view(revisit, first).coverage > 0.5
    assert validator(elsewhere, first) is None
    assert validator(revisit, Frame(5, 5.0, (0.0, 0.0, 0.0))) is None  # no image


def test_one_shared_object_is_no_confirmation(views):
    """Two scenes that share one object (a photo pasted on unrelated backgrounds): many
    inliers, all on the object, spanning a small share of the frame."""
    photo = data.camera()
    patch = cv2.resize(photo[100:300, 150:350], (120, 120))
    scenes = []
    for background in (data.brick(), data.gravel()):
        scene = cv2.resize(background, (320, 320))
        scene[40:160, 150:270] = patch
        scenes.append(scene)
    first, second = frames_of(*scenes)
    validator = ImageMatchValidator(forward(FrameMatcher()))
    view = validator.view(second, first)
    assert view.inliers >= ViewCriteria().min_inliers  # the object matches well
    assert view.coverage < ViewCriteria().min_coverage
    assert validator(second, first) is None


def test_the_ratio_test_wants_the_match_clearly_better_than_every_rival():
    views = {(3, 0): ViewMatch(300, 0.8), (3, 1): ViewMatch(160, 0.7),
             (3, 2): ViewMatch(40, 0.1)}
    validator = ImageMatchValidator(lambda new, old: views[(new.index, old.index)])
    frames = [Frame(i, float(i), (0.0, 0.0, 0.0), image=b"x") for i in range(4)]
    assert validator.clearly_best(frames[3], frames[0], [frames[2]])  # 300 >= 2 x 40
    assert not validator.clearly_best(frames[3], frames[0], frames[1:3])  # 300 < 2 x 160
    assert validator.clearly_best(frames[3], frames[0], [])


def test_a_non_positive_scale_is_refused() -> None:
    with pytest.raises(PerceptionInputError, match="metres_per_pixel"):
        downward_motion(Similarity2D(0.0, 0.0, 0.0, 1.0), 0.0)
