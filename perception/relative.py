"""Matching two frames with the detector's SIFT pipeline, for loop-closure checks.

``relative_transform`` fits a 2-D similarity to the RANSAC inliers of two frames (the
inlier count alone decides a match: no outline check); ``relative_transform_matcher``
reads it as the robot's motion for a camera looking straight up or down, the image
matcher the map's loop-closure validator takes (docs/design.md §4.6).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from perception.errors import PerceptionInputError
from perception.features import SiftParams, compute_features
from perception.images import decode_gray, read_gray
from perception.limits import DEFAULT_MAX_PIXELS
from perception.matching import DescriptorIndex, MatchParams, RansacParams, fit_homography

FRAME_MATCH_MIN_INLIERS = 12
"""Inliers that make two whole frames one scene. Higher than the detector's minimum
(``perception.detector``): a frame has several times a template's keypoints, so chance
agreements between unrelated frames reach more inliers (two unrelated photographs of
the tests, camera and astronaut, reach 10)."""


@dataclass(frozen=True)
class RelativeParams:
    sift: SiftParams = field(default_factory=lambda: SiftParams(max_side=1024))
    matching: MatchParams = field(default_factory=MatchParams)
    ransac: RansacParams = field(default_factory=RansacParams)
    min_inliers: int = FRAME_MATCH_MIN_INLIERS
    max_pixels: int = DEFAULT_MAX_PIXELS


@dataclass(frozen=True)
class Similarity2D:
    """x_b = scale * R(rotation) x_a + (tx, ty), pixels of image b from pixels of image a;
    ``rotation`` in radians, counter-clockwise in a y-up view (clockwise on screen)."""

    tx: float
    ty: float
    rotation: float
    scale: float

    @property
    def matrix(self) -> np.ndarray:
        """The 2x3 affine matrix."""
        c = self.scale * math.cos(self.rotation)
        s = self.scale * math.sin(self.rotation)
        return np.array([[c, -s, self.tx], [s, c, self.ty]])


@dataclass(frozen=True, eq=False)
class FrameMatch:
    """``inliers``: RANSAC homography inliers (0 when nothing matched). ``similarity``
    and ``homography`` map image a to image b; both are None unless ``inliers``
    reached the minimum."""

    inliers: int
    similarity: Similarity2D | None
    homography: np.ndarray | None

    @property
    def matched(self) -> bool:
        return self.similarity is not None


def relative_transform(
    image_a: str | Path | np.ndarray,
    image_b: str | Path | np.ndarray,
    params: RelativeParams | None = None,
) -> FrameMatch:
    """How image b sees what image a sees; arguments are file paths or 2-D uint8 arrays."""
    params = params or RelativeParams()
    features_a = compute_features(_gray(image_a, params), params.sift)
    features_b = compute_features(_gray(image_b, params), params.sift)
    index = DescriptorIndex(features_b.descriptors, params.matching)
    idx_a, idx_b = index.ratio_matches(features_a.descriptors)
    points_a, points_b = features_a.points[idx_a], features_b.points[idx_b]
    fit = fit_homography(points_a, points_b, params.ransac)
    if fit is None:
        return FrameMatch(0, None, None)
    homography, inlier_mask = fit
    inliers = int(inlier_mask.sum())
    if inliers < params.min_inliers:
        return FrameMatch(inliers, None, None)
    affine, _ = cv2.estimateAffinePartial2D(
        points_a[inlier_mask], points_b[inlier_mask], method=cv2.LMEDS
    )
    if affine is None:
        return FrameMatch(inliers, None, None)
    similarity = Similarity2D(
        tx=float(affine[0, 2]),
        ty=float(affine[1, 2]),
        rotation=math.atan2(affine[1, 0], affine[0, 0]),
        scale=math.hypot(affine[0, 0], affine[1, 0]),
    )
    return FrameMatch(inliers, similarity, homography)


def _gray(image: str | Path | np.ndarray, params: RelativeParams) -> np.ndarray:
    if isinstance(image, np.ndarray):
        if image.ndim != 2 or image.dtype != np.uint8:
            raise PerceptionInputError(
                f"expected a 2-D uint8 image, got {image.dtype} {image.shape}")
        return image
    return read_gray(image, params.max_pixels)


def relative_transform_matcher(
    metres_per_pixel: float,
    params: RelativeParams | None = None,
    max_scale_change: float = 0.2,
) -> Callable[[object, object], tuple[float, float, float] | None]:
    """An ``ImageMatchValidator`` matcher (``mapping.closure_validation``) from
    ``relative_transform``.

    For a camera looking straight up or down, the image plane is parallel to the floor,
    so the 2-D similarity S that maps pixels of the old image to pixels of the new one
    is the robot's motion seen from the image: a scene point at p_old in the old view is
    at p_new = S p_old in the new one, so the new view's pose in the old view's frame is
    S^{-1}, in pixel axes (x right, y down) and scaled by ``metres_per_pixel``. A match
    whose scale is off by more than ``max_scale_change`` cannot be such a view (the
    camera's height does not change) and counts as no match. Images are file paths or
    encoded bytes (``Frame.image``).
    """
    if not metres_per_pixel > 0.0:
        raise PerceptionInputError(f"metres_per_pixel must be positive, got {metres_per_pixel}")

    def match(old_image: object, new_image: object) -> tuple[float, float, float] | None:
        found = relative_transform(_image(old_image), _image(new_image), params)
        similarity = found.similarity
        if (similarity is None or not similarity.scale > 0.0  # a degenerate fit
                or abs(math.log(similarity.scale)) > math.log1p(max_scale_change)):
            return None
        c, s = math.cos(similarity.rotation), math.sin(similarity.rotation)
        # S^{-1}: rotation -θ, translation -R(θ)^T t / scale
        x = -(c * similarity.tx + s * similarity.ty) / similarity.scale
        y = -(-s * similarity.tx + c * similarity.ty) / similarity.scale
        return (x * metres_per_pixel, y * metres_per_pixel, -similarity.rotation)

    return match


def _image(image: object) -> str | Path | np.ndarray:
    """A path or a decoded array for ``relative_transform`` (which reads paths itself)."""
    if isinstance(image, bytes):
        return decode_gray(image, "<frame image bytes>")
    if isinstance(image, str | Path | np.ndarray):
        return image
    raise TypeError(f"a frame image must be a path or bytes, got {type(image).__name__}")
