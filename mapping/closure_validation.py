"""Loop-closure validators: does the new frame really see the place of an older frame?

A validator returns the new frame's measured pose in the older frame's coordinates, or
None. ``measurement_in_data`` reads the measurements recorded with the frame;
``ImageMatchValidator`` matches the two frames' images (the matcher, a ``ViewMatcher``,
comes from perception); ``FirstOf`` asks validators in turn and remembers which one
confirmed each pair. Which pairs are asked about, and what an image confirmation means
for a camera that gives no metric pose: docs/design.md §6.4.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from mapping.frame import Frame, Pose, RelativeMeasurement

SAME_PLACE_SIGMAS: Pose = (0.5, 0.5, 0.25)
"""How far apart (metres, metres, radians) two stops that see one view may be: a forward
camera recognises a view from within about half a metre and facing within about 15
degrees of where it was seen."""


class LoopClosureValidator(Protocol):
    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None: ...


@runtime_checkable
class RankingValidator(Protocol):
    """A validator that can tell whether its match of ``new`` with ``chosen`` is clearly
    better than with each of ``rivals`` (the other places the filter considers): a
    confirmation counts only then (docs/design.md §6.4)."""

    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None: ...

    def clearly_best(self, new: Frame, chosen: Frame, rivals: Sequence[Frame]) -> bool: ...


def measurement_in_data(new: Frame, old: Frame) -> RelativeMeasurement | None:
    """The measurement the data records from ``new`` to ``old``, if any."""
    return next((m for m in new.relative if m.target == old.index), None)


@dataclass(frozen=True)
class ViewMatch:
    """How two frames' images match: RANSAC ``inliers``, the share of the new frame the
    inliers span (``coverage``), and the new view's ``pose`` in the old view's frame
    when the camera's geometry gives one (a camera looking at the floor), else None."""

    inliers: int
    coverage: float
    pose: Pose | None = None


ViewMatcher = Callable[[Frame, Frame], ViewMatch]
"""(new, old) -> their images' match; both frames have images."""


@dataclass(frozen=True)
class ViewCriteria:
    """When a match confirms a closure: at least ``min_inliers`` inliers spanning at
    least ``min_coverage`` of the frame (the whole view, not one object that look-alike
    rooms share), and ``ratio`` times the inliers of every rival. ``same_place_sigmas``:
    the constraint a confirmation without a metric pose adds; ``metric_sigmas``: the
    accuracy of a metric pose."""

    min_inliers: int = 40
    min_coverage: float = 0.4
    ratio: float = 2.0
    same_place_sigmas: Pose = SAME_PLACE_SIGMAS
    metric_sigmas: Pose = (0.05, 0.05, 0.02)


class ImageMatchValidator:
    """Validates a pair by matching the two frames' images; each pair is matched once.

    A confirmed match of a forward-looking camera says "the same view", not where the
    robot stood: the measurement is the identity pose with ``same_place_sigmas``, a
    loose prior on the relative pose (docs/design.md §6.4). A match with a metric pose
    gives that pose with ``metric_sigmas``.
    """

    def __init__(self, match: ViewMatcher, criteria: ViewCriteria | None = None) -> None:
        self._match = match
        self.criteria = criteria or ViewCriteria()
        self._views: dict[tuple[int, int], ViewMatch] = {}

    def view(self, new: Frame, old: Frame) -> ViewMatch:
        key = (new.index, old.index)
        if key not in self._views:
            self._views[key] = self._match(new, old)
        return self._views[key]

    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None:
        if new.image is None or old.image is None:
            return None
        found = self.view(new, old)
        c = self.criteria
        if found.inliers < c.min_inliers or found.coverage < c.min_coverage:
            return None
        if found.pose is None:
            return RelativeMeasurement(old.index, (0.0, 0.0, 0.0), c.same_place_sigmas)
        x, y, theta = found.pose
        return RelativeMeasurement(old.index, (float(x), float(y), float(theta)),
                                   c.metric_sigmas)

    def clearly_best(self, new: Frame, chosen: Frame, rivals: Sequence[Frame]) -> bool:
        rival = max((self.view(new, r).inliers for r in rivals if r.image is not None),
                    default=0)
        return self.view(new, chosen).inliers >= self.criteria.ratio * rival


class FirstOf:
    """Validators asked in order: the first measurement found is the answer, and the
    validator that gave it is remembered per pair (``confirmed_by``, ``counts``)."""

    def __init__(self, validators: Sequence[tuple[str, LoopClosureValidator]]) -> None:
        self.validators = tuple(validators)
        self.confirmed_by: dict[tuple[int, int], str] = {}

    def __call__(self, new: Frame, old: Frame) -> RelativeMeasurement | None:
        for name, validator in self.validators:
            measurement = validator(new, old)
            if measurement is not None:
                self.confirmed_by[(new.index, old.index)] = name
                return measurement
        return None

    def clearly_best(self, new: Frame, chosen: Frame, rivals: Sequence[Frame]) -> bool:
        """The ratio test of the validator that confirmed the pair, if it has one."""
        name = self.confirmed_by.get((new.index, chosen.index))
        validator = None if name is None else dict(self.validators).get(name)
        if isinstance(validator, RankingValidator):
            return validator.clearly_best(new, chosen, rivals)
        return True

    def counts(self, pairs: Sequence[tuple[int, int]]) -> Counter[str]:
        """How many of the (old, new) ``pairs`` (a map's loop closures) each validator
        confirmed."""
        return Counter(self.confirmed_by.get((new, old), "") for old, new in pairs)
