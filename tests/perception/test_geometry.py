"""Homography sanity checks, outline overlap and containment, against hand-worked cases."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from perception.geometry import (
    ShapeBounds,
    image_corners,
    implausibility,
    points_in_convex_quad,
    project,
    quad_iou,
    signed_area,
)

TEMPLATE = image_corners(200, 100)  # spans [-0.5, 199.5] x [-0.5, 99.5]
BOUNDS = ShapeBounds()


def _homography_to(quad: list[list[float]]) -> np.ndarray:
    return cv2.getPerspectiveTransform(
        TEMPLATE.astype(np.float32), np.array(quad, dtype=np.float32)
    ).astype(np.float64)


def _similarity(scale: float, angle: float, tx: float = 300.0, ty: float = 200.0) -> np.ndarray:
    c, s = scale * math.cos(angle), scale * math.sin(angle)
    return np.array([[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]])


def test_template_outline_is_positively_oriented() -> None:
    assert signed_area(TEMPLATE) == pytest.approx(200 * 100)


@pytest.mark.parametrize("angle", [0.0, 0.7, math.pi / 2, 2.5, -2.0])
@pytest.mark.parametrize("scale", [0.3, 1.0, 1.5])
def test_rotated_and_scaled_views_are_plausible(scale: float, angle: float) -> None:
    assert implausibility(_similarity(scale, angle), TEMPLATE, BOUNDS) is None


def test_moderate_perspective_is_plausible() -> None:
    quad = [[100, 100], [300, 120], [290, 200], [110, 210]]
    assert implausibility(_homography_to(quad), TEMPLATE, BOUNDS) is None


@pytest.mark.parametrize(
    ("homography", "reason"),
    [
        (np.diag([-1.0, 1.0, 1.0]) + [[0, 0, 300], [0, 0, 0], [0, 0, 0]], "mirrored"),
        # A homography keeps a convex outline convex unless it sends part of it
        # through the horizon line, so the bow-tie is caught there.
        (
            _homography_to([[100, 100], [300, 100], [150, 130], [100, 200]]),
            "horizon",
        ),
        (_similarity(0.01, 0.3), "scale"),
        (_similarity(20.0, 0.3), "scale"),
        (
            _homography_to([[100, 100], [300, 100], [300, 104], [100, 104]]),
            "shorter than",
        ),
        (
            _homography_to([[100, 100], [400, 60], [400, 340], [100, 110]]),
            "opposite sides",
        ),
        (
            _homography_to([[100, 100], [130, 100], [130, 300], [100, 300]]),
            "width/height",
        ),
        (np.array([[1.0, 0, 0], [0, 1, 0], [-0.01, 0, 1]]), "horizon"),
        (np.full((3, 3), np.nan), "not finite"),
    ],
    ids=[
        "mirror",
        "bow-tie",
        "tiny",
        "huge",
        "collapsed",
        "foreshortened",
        "squashed",
        "behind-camera",
        "nan",
    ],
)
def test_implausible_views_are_rejected_with_the_reason(homography, reason: str) -> None:
    why = implausibility(homography, TEMPLATE, BOUNDS)
    assert why is not None and reason in why


def test_project_applies_the_homography() -> None:
    points, w = project(_similarity(2.0, 0.0, 10, 20), np.array([[1.0, 2.0], [0.0, 0.0]]))
    np.testing.assert_allclose(points, [[12, 24], [10, 20]])
    np.testing.assert_allclose(w, [1, 1])


def test_iou_of_shifted_squares_has_the_closed_form() -> None:
    square = image_corners(10, 10)
    # Shifted by 4 px: intersection 6 x 10 = 60, union 200 - 60 = 140.
    assert quad_iou(square, square + [4, 0]) == pytest.approx(60 / 140)
    assert quad_iou(square, square) == pytest.approx(1.0)
    assert quad_iou(square, square + [20, 0]) == 0.0


def test_iou_of_a_square_and_its_45_degree_rotation() -> None:
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    diamond = np.array([[0.0, -math.sqrt(2)], [math.sqrt(2), 0.0], [0.0, math.sqrt(2)]])
    diamond = np.vstack([diamond, [[-math.sqrt(2), 0.0]]])
    # Intersection is a regular octagon of inradius 1: area 8 tan(pi/8).
    octagon = 8 * math.tan(math.pi / 8)
    assert quad_iou(square, diamond) == pytest.approx(octagon / (8 - octagon), rel=1e-5)


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-20, 220, allow_nan=False),
    y=st.floats(-20, 120, allow_nan=False),
)
def test_containment_agrees_with_opencv(x: float, y: float) -> None:
    quad = np.array([[0.0, 0.0], [200.0, 10.0], [190.0, 100.0], [5.0, 90.0]])
    inside = points_in_convex_quad(np.array([[x, y]]), quad)[0]
    distance = cv2.pointPolygonTest(quad.astype(np.float32), (x, y), True)
    if abs(distance) > 1e-3:
        assert inside == (distance > 0)


def test_containment_margin_grows_the_quad() -> None:
    quad = image_corners(10, 10)
    outside = np.array([[12.0, 5.0]])  # 2.5 px right of the right edge
    assert not points_in_convex_quad(outside, quad)[0]
    assert not points_in_convex_quad(outside, quad, margin=2.0)[0]
    assert points_in_convex_quad(outside, quad, margin=3.0)[0]
