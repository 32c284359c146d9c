"""Confirming a pose by the template's pixels, for templates with too few keypoints.

A texture-poor template rarely gets the inliers a homography needs, but two or three
matches that agree on a pose in the Hough bins do occur. That pose is refined by ECC
(enhanced correlation coefficient alignment, Evangelidis and Psarakis 2008) of a small
copy of the template, the thumbnail, against the frame sampled at the instance's scale,
and kept when the aligned correlation is high: chance poses of a few matches do not
align (docs/design.md §4.2).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.geometry import image_corners, project, signed_area

THUMBNAIL_SIDE = 48
"""Pixels along a thumbnail's longer side: coarse enough that a pose from a few matches
is within ECC's reach, fine enough to hold the template's shapes."""


def thumbnail(gray: np.ndarray) -> np.ndarray:
    """The template shrunk (area averaging) to ``THUMBNAIL_SIDE`` pixels along its longer
    side, uint8."""
    height, width = gray.shape
    factor = THUMBNAIL_SIDE / max(width, height)
    size = (max(8, round(width * factor)), max(8, round(height * factor)))
    return cv2.resize(gray, size, interpolation=cv2.INTER_AREA)


@dataclass(frozen=True)
class ConfirmParams:
    """``min_correlation``: the aligned correlation that confirms a pose (tuned on
    generated scenes, docs/design.md §4.2); ``margin``: the frame around the predicted
    outline that ECC may move into, as a fraction of the thumbnail; ``iterations``: of
    ECC; ``blur``: the Gaussian sigma (thumbnail pixels) both images get, so that ECC's
    gradients reach a pose a pixel or two away; ``min_start_correlation``: the correlation
    at the proposed pose below which ECC is not run (poses of confirmed instances start
    above it, most chance poses below: it saves most of the alignments' time)."""

    min_correlation: float = 0.93
    min_start_correlation: float = 0.25
    margin: float = 0.25
    iterations: int = 30
    blur: float = 1.0


class FramePyramid:
    """The frame halved repeatedly (OpenCV's Gaussian pyramid), so that the frame is
    sampled at about the thumbnail's resolution without aliasing."""

    def __init__(self, gray: np.ndarray, levels: int = 4) -> None:
        self.levels: list[np.ndarray] = [gray.astype(np.float32)]
        for _ in range(levels):
            if min(self.levels[-1].shape) < 16:
                break
            self.levels.append(cv2.pyrDown(self.levels[-1]))

    def level_for(self, frame_pixels_per_sample: float) -> tuple[np.ndarray, np.ndarray]:
        """The finest level no coarser than ``frame_pixels_per_sample`` frame pixels per
        pixel, and the 3x3 map from frame pixels to that level's pixels."""
        number = int(np.clip(np.floor(np.log2(max(frame_pixels_per_sample, 1.0))),
                             0, len(self.levels) - 1))
        factor = 2.0**number
        # pyrDown centres its kernel on even pixels: x_level = x_frame / factor
        to_level = np.diag([1 / factor, 1 / factor, 1.0])
        return self.levels[number], to_level


def confirm(
    small: np.ndarray,
    template_size: tuple[int, int],
    pyramid: FramePyramid,
    homography: np.ndarray,
    params: ConfirmParams,
) -> tuple[float, np.ndarray] | None:
    """Align the thumbnail ``small`` of a ``template_size`` (width, height) template to
    the frame, starting from ``homography`` (template pixels to frame pixels): the
    aligned correlation and the refined homography, or None when ECC finds no
    alignment (it diverges or the images are flat)."""
    rows, cols = small.shape
    mx, my = round(params.margin * cols), round(params.margin * rows)
    patch, patch_to_level, to_level = sample(pyramid, homography, template_size,
                                             (rows, cols), (mx, my))
    reference: np.ndarray = small.astype(np.float32)
    if params.blur > 0:
        reference = cv2.GaussianBlur(reference, (0, 0), params.blur)
        patch = cv2.GaussianBlur(patch, (0, 0), params.blur)
    if _correlation(reference, patch[my : my + rows, mx : mx + cols]) < (
        params.min_start_correlation
    ):
        return None
    warp: np.ndarray = _shift(mx, my).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, params.iterations, 1e-4)
    try:
        correlation, warp = cv2.findTransformECC(
            reference, patch, warp, cv2.MOTION_HOMOGRAPHY, criteria,
            np.full(patch.shape, 255, np.uint8), 1,  # every pixel; no extra blur
        )
    except cv2.error:  # OpenCV raises when the iteration diverges or an image is flat
        return None
    to_template = _grid_map(cols, rows, *template_size)
    refined = (
        np.linalg.inv(to_level) @ patch_to_level @ warp.astype(np.float64)
        @ np.linalg.inv(to_template)
    )
    return float(correlation), refined / refined[2, 2]


def sample(
    pyramid: FramePyramid,
    homography: np.ndarray,
    template_size: tuple[int, int],
    shape: tuple[int, int],
    margin: tuple[int, int] = (0, 0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The frame where ``homography`` (template pixels to frame pixels) puts a
    ``template_size`` (width, height) template, sampled on the grid of its ``shape``
    (rows, cols) thumbnail grown by ``margin`` (columns, rows) on each side, from the
    pyramid level nearest that grid's resolution: the float32 patch, the map from
    patch pixels to level pixels and from frame pixels to level pixels."""
    width, height = template_size
    rows, cols = shape
    mx, my = margin
    outline, _ = project(homography, image_corners(width, height))
    scale = np.sqrt(abs(signed_area(outline)) / (width * height))
    level, to_level = pyramid.level_for(scale * width / cols)
    patch_to_level = to_level @ homography @ _grid_map(cols, rows, width, height) @ _shift(-mx, -my)
    patch = cv2.warpPerspective(
        level, patch_to_level, (cols + 2 * mx, rows + 2 * my),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
    )
    return patch, patch_to_level, to_level


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two same-shape images (0 when either is flat)."""
    x, y = a.ravel() - a.mean(), b.ravel() - b.mean()
    norm = float(np.sqrt(np.dot(x, x) * np.dot(y, y)))
    return float(np.dot(x, y)) / norm if norm > 0 else 0.0


def _shift(dx: float, dy: float) -> np.ndarray:
    return np.array([[1.0, 0.0, dx], [0.0, 1.0, dy], [0.0, 0.0, 1.0]])


def _grid_map(cols: int, rows: int, width: int, height: int) -> np.ndarray:
    """Thumbnail pixels to template pixels (pixel centres to pixel centres)."""
    sx, sy = width / cols, height / rows
    return np.array([[sx, 0.0, (sx - 1) / 2], [0.0, sy, (sy - 1) / 2], [0.0, 0.0, 1.0]])
