"""Loop-closure validators: does the new frame really see the place of an older frame?

A validator gets the new frame and an older one and returns the measured relative pose
(the new frame in the older frame's coordinates) or None. The filter only asks about the
pairs its proposals pick, because real validators (image or scan matching) are costly.

``measurement_in_data`` reads the relative-pose measurements recorded with the frame;
``ImageMatchValidator`` adapts an image matcher returning (x, y, theta) or None, and
``relative_transform_matcher`` makes one from ``perception.relative_transform``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mapping.frame import Frame, Pose, RelativeMeasurement

if TYPE_CHECKING:
    from perception.relative import RelativeParams

ImageMatcher = Callable[[object, object], Pose | None]


class LoopClosureValidator(Protocol):
    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None: ...


def measurement_in_data(new: Frame, old: Frame) -> RelativeMeasurement | None:
    """The measurement the data records from ``new`` to ``old``, if any."""
    return next((m for m in new.relative if m.target == old.index), None)


class ImageMatchValidator:
    """Validates a pair by matching the two frames' images.

    ``match(old_image, new_image)`` returns the pose of the new view in the old view's
    frame, or None when the images do not match; ``sigmas`` is the matcher's accuracy.
    """

    def __init__(self, match: ImageMatcher, sigmas: Pose) -> None:
        self._match = match
        self._sigmas = sigmas

    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None:
        if new.image is None or old.image is None:
            return None
        pose = self._match(old.image, new.image)
        if pose is None:
            return None
        return RelativeMeasurement(old.index, tuple(float(v) for v in pose), self._sigmas)


def relative_transform_matcher(
    metres_per_pixel: float,
    params: RelativeParams | None = None,
    max_scale_change: float = 0.2,
) -> ImageMatcher:
    """An ``ImageMatchValidator`` matcher from ``perception.relative_transform``.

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
        raise ValueError(f"metres_per_pixel must be positive, got {metres_per_pixel}")

    def match(old_image: object, new_image: object) -> Pose | None:
        from perception.relative import relative_transform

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
        from perception.images import decode_gray

        return decode_gray(image, "<frame image bytes>")
    if isinstance(image, str | Path | np.ndarray):
        return image
    raise TypeError(f"a frame image must be a path or bytes, got {type(image).__name__}")
