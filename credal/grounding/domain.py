"""The objects of a place as evidence classes: who is in the grounded domain.

Objects with identical evidence (same label, same likelihood) are exchangeable, so a
lifted grounding keeps one representative per class and counts the rest; an unlifted one
gives every object its own class of size one. Classes come in a canonical order, so the
same objects listed in another order ground to the same network.
"""

from __future__ import annotations

import math
import operator
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import SupportsIndex

from credal.grounding.errors import GroundingError, UnknownObjectError
from credal.objects import ObjectEvidence

#: The objects of a place: counts per label (sure detections) or one record per detection.
Objects = Mapping[str, int] | Sequence[ObjectEvidence]


@dataclass(frozen=True)
class EvidenceClass:
    """``size`` objects with the same evidence. ``label`` None: an anonymous object with no
    evidence; ``likelihood`` None: a sure detection of ``label``."""

    label: str | None
    likelihood: tuple[float, float] | None
    size: int

    @property
    def shape(self) -> tuple[str | None, bool, bool]:
        """What the network structure depends on: the likelihood values and the exact size
        do not change it, only whether evidence is soft and whether the class has other
        members besides its representative."""
        return (self.label, self.likelihood is not None, self.size > 1)

    @property
    def _order(self) -> tuple[bool, str, bool, tuple[float, float]]:
        """Labels alphabetically, sure before soft, anonymous objects last."""
        soft = self.likelihood is not None
        return (self.label is None, self.label or "", soft, self.likelihood or (0.0, 0.0))


def evidence_classes(
    objects: Objects, labels: Iterable[str], anonymous: int, lift: bool
) -> tuple[EvidenceClass, ...]:
    """The evidence classes of ``objects`` plus ``anonymous`` unseen objects.

    Raises ``UnknownObjectError`` for a label outside ``labels`` and ``GroundingError`` for a
    negative count or a malformed likelihood, before anything is grounded.
    """
    detections = _detections(objects)
    known = frozenset(labels)
    for detection in detections:
        if detection.label not in known:
            raise UnknownObjectError(detection.label, known)
    keys = [(d.label, d.likelihood) for d in detections] + [(None, None)] * anonymous
    classes = [EvidenceClass(k[0], k[1], n) for k, n in Counter(keys).items()]
    ordered = tuple(sorted(classes, key=lambda c: c._order))
    return ordered if lift else unlifted(ordered)


def unlifted(classes: Sequence[EvidenceClass]) -> tuple[EvidenceClass, ...]:
    """The same objects with a class of its own each (the plain grounding's classes)."""
    return tuple(EvidenceClass(c.label, c.likelihood, 1) for c in classes for _ in range(c.size))


def _detections(objects: Objects) -> list[ObjectEvidence]:
    if isinstance(objects, Mapping):
        out: list[ObjectEvidence] = []
        for label, count in objects.items():
            out += [ObjectEvidence(str(label))] * _count(label, count)
        return out
    checked = []
    for detection in objects:
        if not isinstance(detection, ObjectEvidence):
            raise GroundingError(f"expected ObjectEvidence, got {detection!r}")
        if detection.likelihood is not None:
            detection = ObjectEvidence(
                detection.label, _checked_likelihood(detection.label, detection.likelihood))
        checked.append(detection)
    return checked


def _count(label: str, count: object) -> int:
    if isinstance(count, bool) or not isinstance(count, SupportsIndex):
        raise GroundingError(f"count of {label!r} must be an integer, got {count!r}")
    value = operator.index(count)
    if value < 0:
        raise GroundingError(f"count of {label!r} must be an integer >= 0, got {count!r}")
    return value


def _checked_likelihood(label: str, likelihood: tuple[float, float]) -> tuple[float, float]:
    """The pair as floats; callers may pass anything, so its shape is checked too."""
    try:
        low, high = (float(v) for v in likelihood)
    except (TypeError, ValueError):
        raise GroundingError(
            f"likelihood of a {label!r} detection must be a pair (low, high), "
            f"got {likelihood!r}"
        ) from None
    if not (math.isfinite(high) and 0 <= low <= high and high > 0):
        raise GroundingError(
            f"likelihood ratio of a {label!r} detection must satisfy "
            f"0 <= low <= high, high > 0 and finite, got {likelihood!r}"
        )
    return low, high
