"""Loop-closure validators: does the new frame really see the place of an older frame?

A validator returns the new frame's measured pose in the older frame's coordinates, or
None. ``measurement_in_data`` reads the measurements recorded with the frame;
``ImageMatchValidator`` adapts an image matcher (``perception.relative``). Which pairs
are asked about: docs/design.md §6.4.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from mapping.frame import Frame, Pose, RelativeMeasurement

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
        x, y, theta = pose
        return RelativeMeasurement(old.index, (float(x), float(y), float(theta)), self._sigmas)
