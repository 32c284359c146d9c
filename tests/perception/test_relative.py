"""Frame-to-frame matching for loop closures: known motions are recovered, unrelated
frames are not matched."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.errors import ImageNotFoundError
from perception.relative import Similarity2D, relative_transform
from perception.synthetic.photos import photo


def test_a_known_similarity_is_recovered() -> None:
    image = photo("balbianello-1")
    truth = Similarity2D(tx=40.0, ty=-25.0, rotation=math.radians(12.0), scale=0.85)
    moved = cv2.warpAffine(image, truth.matrix, (image.shape[1], image.shape[0]))
    match = relative_transform(image, moved)
    assert match.matched and match.inliers > 100
    found = match.similarity
    assert found.scale == pytest.approx(0.85, abs=0.01)
    assert math.degrees(found.rotation) == pytest.approx(12.0, abs=0.5)
    assert (found.tx, found.ty) == pytest.approx((40.0, -25.0), abs=3.0)
    # the homography agrees with the similarity on the image corners
    corners = np.array([[0.0, 0.0], [600.0, 0.0], [600.0, 400.0]])
    by_h = cv2.perspectiveTransform(corners[None], match.homography)[0]
    by_s = corners @ truth.matrix[:, :2].T + truth.matrix[:, 2]
    np.testing.assert_allclose(by_h, by_s, atol=3.0)


def test_two_real_views_of_one_place_match(tmp_path: Path) -> None:
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    cv2.imwrite(str(a), photo("balbianello-1"))
    cv2.imwrite(str(b), photo("balbianello-2"))
    match = relative_transform(a, b)
    assert match.matched and match.inliers >= 30


@pytest.mark.slow
def test_unrelated_frames_do_not_match() -> None:
    match = relative_transform(photo("balbianello-1"), photo("gravel"))
    assert not match.matched and match.similarity is None and match.homography is None
    assert match.inliers < 12


def test_bad_inputs_are_reported(tmp_path: Path) -> None:
    with pytest.raises(ImageNotFoundError):
        relative_transform(tmp_path / "nothing.png", photo("moon"))
    with pytest.raises(ValueError, match="2-D uint8"):
        relative_transform(np.zeros((4, 4, 3), np.uint8), photo("moon"))
