"""Frames made by pasting a real photo, warped onto a known outline, onto another: the
known homography is the oracle of detection and confirmation tests."""

from __future__ import annotations

import cv2
import numpy as np

from perception.geometry import image_corners
from perception.synthetic.photos import photo


def background(name: str = "balbianello-3", size: tuple[int, int] = (640, 480)) -> np.ndarray:
    """A real photo (by default a lake-side villa) at ``size`` (width, height)."""
    return cv2.resize(photo(name), size, interpolation=cv2.INTER_AREA)


def homography(template: np.ndarray, quad: np.ndarray) -> np.ndarray:
    """Template pixels to the frame pixels of ``quad``."""
    height, width = template.shape
    return cv2.getPerspectiveTransform(
        image_corners(width, height).astype(np.float32), quad.astype(np.float32)
    ).astype(np.float64)


def paste(frame: np.ndarray, template: np.ndarray, quad: np.ndarray) -> np.ndarray:
    """``frame`` with ``template`` warped onto ``quad`` (a copy)."""
    to_frame = homography(template, quad)
    size = (frame.shape[1], frame.shape[0])
    # shrink first (area averaging), as a camera integrates light
    scale = np.sqrt(cv2.contourArea(quad.astype(np.float32)) / template.size)
    small = cv2.resize(template, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    to_frame = to_frame @ np.linalg.inv(
        homography(template, image_corners(small.shape[1], small.shape[0]))
    )
    warped = cv2.warpPerspective(small, to_frame, size, flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(np.full_like(small, 255), to_frame, size) > 127
    out = frame.copy()
    out[mask] = warped[mask]
    return out


def similarity(template: np.ndarray, scale: float, angle: float,
               centre: tuple[float, float]) -> np.ndarray:
    """A quad: the template scaled, rotated by ``angle`` degrees and centred."""
    height, width = template.shape
    corners = image_corners(width, height) - [(width - 1) / 2, (height - 1) / 2]
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    return corners @ (scale * np.array([[c, -s], [s, c]])).T + centre
