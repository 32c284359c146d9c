"""The credal prior source, cached: objects seen -> intervals, point and pseudo-counts.

The map never builds intervals itself: a ``prior_of(objects)`` callable is injected (the
service passes the credal classifier). Objects are counts per concept (sure detections)
or a list of ``ObjectEvidence`` (detections with likelihood bounds, soft evidence); the
prior source is asked with counts whenever every detection is sure, so counts-only input
asks exactly what sure detections ask. Grounding and inference are costly and every
particle asks about the same few object sets, so answers are cached by the objects and
their likelihoods. The cache is part of a map's state: the first answer for an object set is the
one the map keeps using even if the source would answer differently later (a new
ontology version), so snapshots store it (``answers``/``remember``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from credal.objects import ObjectEvidence
from mapping.dirichlet import DEFAULT_STRENGTH, Interval, interval_point, pseudo_counts
from mapping.errors import MapInputError

Likelihood = tuple[float, float]
Objects = Mapping[str, int] | Sequence[ObjectEvidence]
"""What a stop saw: counts per concept (sure), or one ``ObjectEvidence`` per detection."""
Sightings = dict[str, tuple[Likelihood | None, ...]]
"""Per concept, one entry per detected instance: its likelihood bounds, None if sure."""
PriorSource = Callable[[Objects], Mapping[str, Interval]]
ObjectKey = tuple[tuple[str, int] | tuple[str, int, tuple[Likelihood | None, ...]], ...]
"""Objects as a cache key, sorted by name, absent concepts left out: ``(name, count)``
when all its detections are sure (the key counts always had), else ``(name, count,
likelihoods)`` with the instances' likelihoods sorted (None, sure, first)."""


class LabelPrior:
    """Labels of the map and their credal prior given the objects seen."""

    def __init__(
        self, labels: Sequence[str], prior_of: PriorSource, strength: float = DEFAULT_STRENGTH
    ) -> None:
        if len(set(labels)) != len(labels) or not labels:
            raise MapInputError(f"labels must be distinct and non-empty, got {list(labels)}")
        self.labels = tuple(labels)
        self.strength = strength
        self._prior_of = prior_of
        self._answers: dict[ObjectKey, tuple[np.ndarray, np.ndarray]] = {}

    def intervals(self, objects: Objects) -> np.ndarray:
        """(K, 2) array of [lower, upper] per label."""
        return self._answer(_key(objects))[0]

    def alpha(self, objects: Objects) -> np.ndarray:
        """Dirichlet pseudo-counts per label (IDM inversion, see ``mapping.dirichlet``)."""
        return self._answer(_key(objects))[1]

    @property
    def base(self) -> np.ndarray:
        """The IDM's prior share s/K per label: the pseudo-counts of no observation."""
        return np.full(len(self.labels), self.strength / len(self.labels))

    def evidence(self, objects: Objects) -> np.ndarray:
        """What seeing ``objects`` adds to a Dirichlet: α(objects) - s/K, at least 0.

        For IDM intervals from counts n_k this is exactly n_k (``mapping.dirichlet``).
        A stop where nothing was seen adds nothing: the classifier's answer for no
        objects is the same for every place, so it would only pull all regions alike.
        """
        if not _key(objects):
            return np.zeros(len(self.labels))
        return np.maximum(self.alpha(objects) - self.base, 0.0)

    def point(self, objects: Objects) -> np.ndarray:
        """A single distribution over labels inside the intervals."""
        bounds = self.intervals(objects)
        return interval_point(bounds[:, 0], bounds[:, 1])

    def answers(self) -> dict[ObjectKey, tuple[np.ndarray, np.ndarray]]:
        """Every cached answer: object key -> ((K, 2) bounds, pseudo-counts)."""
        return dict(self._answers)

    def remember(self, key: ObjectKey, bounds: np.ndarray, alpha: np.ndarray) -> None:
        """Put an answer in the cache, as restoring a snapshot does."""
        self._answers[key] = (bounds, alpha)

    def _answer(self, key: ObjectKey) -> tuple[np.ndarray, np.ndarray]:
        if key not in self._answers:
            intervals = self._prior_of(query_of(sightings_of_key(key)))
            alpha = pseudo_counts(intervals, self.labels, self.strength)
            bounds = np.array([intervals.get(label, (0.0, 1.0)) for label in self.labels],
                              dtype=float)
            self._answers[key] = (bounds, alpha)
        return self._answers[key]


def sightings_of(objects: Objects) -> Sightings:
    """The objects per concept, zero counts left out, instances in canonical order."""
    if isinstance(objects, Mapping):
        return {name: (None,) * int(count) for name, count in objects.items() if count > 0}
    grouped: dict[str, list[Likelihood | None]] = {}
    for detection in objects:
        grouped.setdefault(detection.label, []).append(
            None if detection.likelihood is None else
            (float(detection.likelihood[0]), float(detection.likelihood[1])))
    return {name: tuple(sorted(items, key=_instance_order)) for name, items in grouped.items()}


def counts_of(sightings: Sightings) -> dict[str, int]:
    """Instances per concept."""
    return {name: len(instances) for name, instances in sightings.items()}


def query_of(sightings: Sightings) -> Objects:
    """What to ask the prior source: counts when every detection is sure (so counts-only
    input gets the answers it always got), else one ``ObjectEvidence`` per instance."""
    if all(item is None for instances in sightings.values() for item in instances):
        return counts_of(sightings)
    return [ObjectEvidence(name, item) for name, instances in sorted(sightings.items())
            for item in instances]


def sightings_of_key(key: ObjectKey) -> Sightings:
    """The sightings a cache key stands for (its inverse is ``_key``)."""
    return {entry[0]: entry[2] if len(entry) == 3 else (None,) * entry[1]
            for entry in key}


def _instance_order(item: Likelihood | None) -> tuple[bool, Likelihood]:
    return (item is not None, item or (0.0, 0.0))


def _key(objects: Objects) -> ObjectKey:
    sightings = sightings_of(objects)
    return tuple(
        (name, len(instances)) if all(item is None for item in instances)
        else (name, len(instances), instances)
        for name, instances in sorted(sightings.items()))
