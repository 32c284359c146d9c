"""The credal prior source, cached: a sighting -> label intervals, their point, and the
sighting's label likelihood.

The map never builds intervals itself: a ``prior_of(objects)`` callable is injected (the
service passes the credal classifier) and asked with ``Sighting.query()``. Grounding and
inference are costly and a tour repeats the same few sightings, so answers are cached by
sighting. The cache is part of a map's state: the first answer for a sighting is the one
the map keeps using even if the source would answer differently later (a new ontology
version), so snapshots store it (``answers``/``remember``).

The likelihood of a sighting is its credal point relative to the point of the empty
sighting, normalised (docs/design.md §5.5): the classifier's answer for a place with
nothing seen is the ontology's prior over the labels, which favours the labels whose
definitions ask for fewer objects (the bundled ontology's empty place reads Classroom
0.55, Office 0.01), so a reading of a stop that kept it would bias every weak stop. By
Bayes, P(k | s) / P(k | nothing) is proportional to P(s | k): the empty stop's
likelihood is uniform, and it says nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from mapping.dirichlet import Interval, conditioned, interval_point, label_bounds
from mapping.errors import MapInputError
from mapping.sighting import Objects, Sighting

PriorSource = Callable[[Objects], Mapping[str, Interval]]
EMPTY = Sighting()


class LabelPrior:
    """Labels of the map and their credal prior given a sighting."""

    def __init__(self, labels: Sequence[str], prior_of: PriorSource) -> None:
        if len(set(labels)) != len(labels) or not labels:
            raise MapInputError(f"labels must be distinct and non-empty, got {list(labels)}")
        self.labels = tuple(labels)
        self._prior_of = prior_of
        self._answers: dict[Sighting, np.ndarray] = {}
        self._points: dict[Sighting, np.ndarray] = {}
        self._likelihoods: dict[Sighting, np.ndarray] = {}

    def intervals(self, sighting: Sighting) -> np.ndarray:
        """(K, 2) array of [lower, upper] per label (a label the source does not answer
        is [0, 1])."""
        if sighting not in self._answers:
            self._answers[sighting] = label_bounds(self._prior_of(sighting.query()),
                                                   self.labels)
        return self._answers[sighting]

    def point(self, sighting: Sighting) -> np.ndarray:
        """The distribution over labels inside the intervals, conditioned on "one of the
        labels" (``mapping.dirichlet``)."""
        if sighting not in self._points:
            lower, upper = conditioned(self.intervals(sighting))
            self._points[sighting] = interval_point(lower, upper)
        return self._points[sighting]

    def likelihood(self, sighting: Sighting) -> np.ndarray:
        """The sighting's label likelihood relative to the empty sighting, normalised to
        sum to one (module docstring); uniform for the empty sighting."""
        if sighting not in self._likelihoods:
            ratio = (np.maximum(self.point(sighting), 1e-12)
                     / np.maximum(self.point(EMPTY), 1e-12))
            self._likelihoods[sighting] = ratio / ratio.sum()
        return self._likelihoods[sighting]

    def answers(self) -> dict[Sighting, np.ndarray]:
        """Every cached answer: sighting -> (K, 2) bounds."""
        return dict(self._answers)

    def remember(self, sighting: Sighting, bounds: np.ndarray) -> None:
        """Put an answer in the cache, as restoring a snapshot does."""
        self._answers[sighting] = bounds
