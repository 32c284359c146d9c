"""Plane geometry for detections: projected outlines, their sanity, overlap and containment.

Coordinates follow OpenCV: x right, y down, pixel centres at integers, so an image of
``w`` x ``h`` pixels spans [-0.5, w - 0.5] x [-0.5, h - 0.5]. Quadrilaterals are (4, 2)
arrays in the order top-left, top-right, bottom-right, bottom-left of the template,
which has positive signed (shoelace) area in these coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


def image_corners(width: int, height: int) -> np.ndarray:
    """The outline of a ``width`` x ``height`` image, (4, 2) float64."""
    right, bottom = width - 0.5, height - 0.5
    return np.array([[-0.5, -0.5], [right, -0.5], [right, bottom], [-0.5, bottom]])


def project(homography: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply a 3x3 homography to (N, 2) points: the projected points and the homogeneous
    scale w of each (w <= 0 means the point went through the horizon line)."""
    homogeneous = np.column_stack([points, np.ones(len(points))]) @ homography.T
    w = homogeneous[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        projected = homogeneous[:, :2] / w[:, None]
    return projected, w


def signed_area(polygon: np.ndarray) -> float:
    """Shoelace area; positive when the vertices run like the template's corners."""
    x, y = polygon[:, 0], polygon[:, 1]
    # The wrap-around term apart: slicing is cheaper than np.roll, and outlines are
    # measured thousands of times per frame.
    return 0.5 * float(x[:-1] @ y[1:] - x[1:] @ y[:-1] + x[-1] * y[0] - x[0] * y[-1])


def _edges(quad: np.ndarray) -> np.ndarray:
    """The sides of a quad as vectors, each from a vertex to the next."""
    return quad[_NEXT] - quad


_NEXT = np.array([1, 2, 3, 0])
"""Each vertex's successor around a quad."""


def _edge_crosses(quad: np.ndarray) -> np.ndarray:
    """z of edge_i x edge_{i+1} at each vertex; all positive iff convex and not mirrored."""
    edges = _edges(quad)
    following = edges[_NEXT]
    return edges[:, 0] * following[:, 1] - edges[:, 1] * following[:, 0]


def _side_lengths(quad: np.ndarray) -> np.ndarray:
    """Lengths of the top, right, bottom and left sides."""
    edges = _edges(quad)
    return np.sqrt(edges[:, 0] ** 2 + edges[:, 1] ** 2)


@dataclass(frozen=True)
class ShapeBounds:
    """Limits on how a template may look in a frame; outside them a homography is taken
    for a coincidence of matches, not a view of the object.

    ``min_scale``/``max_scale`` bound sqrt(projected area / template area); the side
    ratio bounds how much foreshortening one pair of opposite sides may show (3 is a
    plane seen at about 70 degrees); ``max_aspect_change`` bounds how much the
    width/height ratio may change; ``min_side`` (pixels) rejects collapsed outlines.
    """

    min_scale: float = 0.05
    max_scale: float = 10.0
    max_side_ratio: float = 3.0
    max_aspect_change: float = 3.0
    min_side: float = 8.0


def implausibility(homography: np.ndarray, corners: np.ndarray, bounds: ShapeBounds) -> str | None:
    """Why ``homography`` cannot be a view of a template with outline ``corners``, or
    None when it can."""
    if not np.all(np.isfinite(homography)):
        return "homography is not finite"
    quad, w = project(homography, corners)
    if np.any(w <= 0) or not np.all(np.isfinite(quad)):
        return "outline crosses the horizon"
    if np.any(_edge_crosses(quad) <= 0):
        return "outline is not convex or is mirrored"
    scale = np.sqrt(signed_area(quad) / signed_area(corners))
    if not bounds.min_scale <= scale <= bounds.max_scale:
        return f"scale {scale:.3g} outside [{bounds.min_scale}, {bounds.max_scale}]"
    sides = _side_lengths(quad)
    if sides.min() < bounds.min_side:
        return f"side of {sides.min():.1f} px is shorter than {bounds.min_side}"
    top, right, bottom, left = sides
    if (
        max(top, bottom) / min(top, bottom) > bounds.max_side_ratio
        or max(left, right) / min(left, right) > bounds.max_side_ratio
    ):
        return "opposite sides differ too much in length"
    template_top, template_right, _, _ = _side_lengths(corners)
    aspect_change = ((top + bottom) / (left + right)) / (template_top / template_right)
    if not 1 / bounds.max_aspect_change <= aspect_change <= bounds.max_aspect_change:
        return f"width/height ratio changed by a factor {aspect_change:.3g}"
    return None


def points_in_convex_quad(points: np.ndarray, quad: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Boolean mask of the (N, 2) points inside a convex, positively oriented quad,
    grown by ``margin`` pixels."""
    starts = quad
    edges = _edges(quad)
    lengths = np.sqrt(edges[:, 0] ** 2 + edges[:, 1] ** 2)
    relative = points[:, None, :] - starts[None, :, :]
    crosses = edges[None, :, 0] * relative[:, :, 1] - edges[None, :, 1] * relative[:, :, 0]
    return np.all(crosses >= -margin * lengths[None, :], axis=1)


def quad_iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two convex quads."""
    area_a, area_b = abs(signed_area(a)), abs(signed_area(b))
    intersection, _ = cv2.intersectConvexConvex(a.astype(np.float32), b.astype(np.float32))
    union = area_a + area_b - intersection
    return float(intersection / union) if union > 0 else 0.0


def axis_aligned_box(quad: np.ndarray) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of a polygon."""
    (x_min, y_min), (x_max, y_max) = quad.min(axis=0), quad.max(axis=0)
    return float(x_min), float(y_min), float(x_max), float(y_max)
