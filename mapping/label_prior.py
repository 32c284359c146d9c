"""The credal prior source, cached: a sighting -> label intervals, their point, and the
sighting's label likelihood.

The map never builds intervals itself: a ``prior_of(objects)`` callable is injected (the
service passes the credal classifier) and asked with ``Sighting.query()``. Grounding and
inference are costly and a tour repeats the same few sightings, so answers are cached by
sighting. The cache is part of a map's state: the first answer for a sighting is the one
the map keeps using even if the source would answer differently later (a new ontology
version), so snapshots store it (``answers``/``remember``). Only the filter's steps add to
that cache: an answer first asked while the map is read (``reading``) is not kept, so
reading a map never changes what it keeps, and a map read between its steps stays equal
to one replayed from its log without the reads.

The likelihood of a sighting is its credal point relative to the point of the empty
sighting, normalised (docs/design.md §5.5): the classifier's answer for a place with
nothing seen is the ontology's prior over the labels, which favours the labels whose
definitions ask for fewer objects (the bundled ontology's empty place reads Classroom
0.55, Office 0.01), so a reading of a stop that kept it would bias every weak stop. By
Bayes, P(k | s) / P(k | nothing) is proportional to P(s | k): the empty stop's
likelihood is uniform, and it says nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager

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
        self._read_answers: dict[Sighting, np.ndarray] = {}
        self._reading = 0
        self._points: dict[Sighting, np.ndarray] = {}
        self._likelihoods: dict[Sighting, np.ndarray] = {}

    @contextmanager
    def reading(self) -> Iterator[None]:
        """Answers first asked inside are the source's but not the map's (module
        docstring); they are forgotten when the outermost read ends."""
        self._reading += 1
        try:
            yield
        finally:
            self._reading -= 1
            if not self._reading:
                self._read_answers.clear()

    def knows(self, sighting: Sighting) -> bool:
        """Whether ``sighting`` has an answer of the map's own (asked by a step)."""
        return sighting in self._answers

    def intervals(self, sighting: Sighting) -> np.ndarray:
        """(K, 2) array of [lower, upper] per label (a label the source does not answer
        is [0, 1])."""
        if sighting in self._answers:
            return self._answers[sighting]
        answers = self._read_answers if self._reading else self._answers
        if sighting not in answers:
            answers[sighting] = label_bounds(self._prior_of(sighting.query()), self.labels)
        return answers[sighting]

    def point(self, sighting: Sighting) -> np.ndarray:
        """The distribution over labels inside the intervals, conditioned on "one of the
        labels" (``mapping.dirichlet``)."""
        if sighting in self._points:
            return self._points[sighting]
        lower, upper = conditioned(self.intervals(sighting))
        point = interval_point(lower, upper)
        if self.knows(sighting):
            self._points[sighting] = point
        return point

    def likelihood(self, sighting: Sighting) -> np.ndarray:
        """The sighting's label likelihood relative to the empty sighting, normalised to
        sum to one (module docstring); uniform for the empty sighting."""
        if sighting in self._likelihoods:
            return self._likelihoods[sighting]
        ratio = (np.maximum(self.point(sighting), 1e-12)
                 / np.maximum(self.point(EMPTY), 1e-12))
        likelihood = ratio / ratio.sum()
        if self.knows(sighting) and self.knows(EMPTY):
            self._likelihoods[sighting] = likelihood
        return likelihood

    def answers(self) -> dict[Sighting, np.ndarray]:
        """Every cached answer: sighting -> (K, 2) bounds."""
        return dict(self._answers)

    def remember(self, sighting: Sighting, bounds: np.ndarray) -> None:
        """Put an answer in the cache, as restoring a snapshot does."""
        self._answers[sighting] = bounds
