"""The evidence model: what the stops' sightings say about the areas they are in
(docs/design.md §5.5-§5.7).

A stop's evidence (``StopEvidence``) is its sighting and the sighting's label likelihood
relative to the empty sighting (``LabelPrior.likelihood``), one classification per
distinct sighting. A group of stops accumulates ``Contents``: how many stops it has and
how many saw anything, per concept the number of stops that saw it and the largest count
one stop saw, and the sum of the informative stops' log likelihoods. Two readings of
contents give a label distribution, both "credal prior times pooled likelihood":

* the prior is the credal point of the contents as one place: the union of the stops'
  sightings, per concept the largest count one stop saw;
* the likelihood pools the informative stops' likelihoods logarithmically with equal
  weights (their geometric mean): the stops are views of one place, so together they are
  worth one view, not one each (a product would let ten partial views of a classroom,
  each leaning Office because tables and chairs make a desk, outvote its board).

The prior carries the ontology's preference for labels with fewer conjuncts, the
likelihood cancels it; their product reads partial views of offices as offices and whole
classrooms as classrooms (docs/design.md §5.5 gives the figures).

``segmentation_distribution`` is the cheap reading the segmentation scores stops with:
the union with every concept sure. ``label_distribution`` is the region's label
distribution the map reports: its prior classifies the robust union, where a concept seen
at few of the region's stops is soft evidence whose likelihood ratio is the presence
posterior's (``presence_likelihood``), quantised to a few levels so that cache keys
repeat; one spurious table among twenty corridor stops moves the label little, while a
room's monitor seen at one of its two stops stays all but sure. A group whose stops saw
nothing is unknown: uniform.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from mapping.dirichlet import conditioned, total_strength
from mapping.errors import MapInputError
from mapping.label_prior import LabelPrior
from mapping.sighting import Instance, Likelihood, Sighting


@dataclass(frozen=True)
class EvidenceSettings:
    """The detection model of a region's contents.

    ``spurious_rate``: the probability that a stop reports an instance of a given concept
    that is not there (the test ground's 5% of stops with one spurious object of eleven
    concepts is about 0.005); ``sure_likelihood``: presence likelihood ratios at or above
    it count as sure; ``levels``: the likelihood ratios a doubtful concept is rounded to
    (in log space).
    """

    spurious_rate: float = 0.005
    sure_likelihood: float = 100.0
    levels: tuple[float, ...] = (1.0, 3.0, 10.0, 30.0)

    def __post_init__(self) -> None:
        if not 0.0 < self.spurious_rate < 1.0:
            raise MapInputError(f"spurious_rate must be in (0, 1), got {self.spurious_rate}")
        if not self.levels or min(self.levels) <= 0.0 or self.sure_likelihood <= 0.0:
            raise MapInputError("likelihood levels and sure_likelihood must be positive")


@dataclass(frozen=True)
class StopEvidence:
    """One stop's sighting, its credal point and its label likelihood
    (``LabelPrior.point``, ``LabelPrior.likelihood``), with their logarithms."""

    sighting: Sighting
    likelihood: np.ndarray
    log_likelihood: np.ndarray
    log_point: np.ndarray

    @classmethod
    def read(cls, sighting: Sighting, prior: LabelPrior) -> StopEvidence:
        likelihood = prior.likelihood(sighting)
        return cls(sighting, likelihood, np.log(np.maximum(likelihood, 1e-300)),
                   np.log(np.maximum(prior.point(sighting), 1e-300)))


@dataclass(frozen=True, eq=False)
class Contents:
    """What a group of stops saw, accumulated (module docstring). Immutable: ``plus`` and
    ``union`` make new contents, so shared contents are never changed under a reader;
    compared (and hashed) by identity, so readings of it can be memoised on it."""

    labels: int
    stops: int = 0
    informative: int = 0
    seen: dict[str, int] = field(default_factory=dict)
    largest: dict[str, int] = field(default_factory=dict)
    log_likelihood: np.ndarray | None = None
    log_point: np.ndarray | None = None
    doubt: dict[str, Likelihood] = field(default_factory=dict)
    """Per concept no stop detected surely: the likelihood bounds of its most confident
    detection (the largest lower bound)."""

    def plus(self, evidence: StopEvidence) -> Contents:
        if not evidence.sighting:
            return Contents(self.labels, self.stops + 1, self.informative, self.seen,
                            self.largest, self.log_likelihood, self.log_point, self.doubt)
        seen, largest = dict(self.seen), dict(self.largest)
        for name, count in evidence.sighting.counts.items():
            seen[name] = seen.get(name, 0) + 1
            largest[name] = max(largest.get(name, 0), count)
        return Contents(self.labels, self.stops + 1, self.informative + 1, seen, largest,
                        _sum(self.log_likelihood, evidence.log_likelihood),
                        _sum(self.log_point, evidence.log_point),
                        _doubt(self, evidence.sighting.instances))

    def union(self, other: Contents) -> Contents:
        """The contents of both groups' stops together."""
        seen = dict(self.seen)
        for name, n in other.seen.items():
            seen[name] = seen.get(name, 0) + n
        largest = dict(self.largest)
        for name, n in other.largest.items():
            largest[name] = max(largest.get(name, 0), n)
        return Contents(self.labels, self.stops + other.stops,
                        self.informative + other.informative, seen, largest,
                        _sum(self.log_likelihood, other.log_likelihood),
                        _sum(self.log_point, other.log_point),
                        _doubt(self, [(n, b) for n, b in other.doubt.items()]
                               + [(n, None) for n in other.seen if n not in other.doubt]))

    def minus(self, evidence: StopEvidence) -> Contents:
        """The counts and sums without one of the group's stops, for the segmentation's
        reading only (``Decoder.fit``): ``largest`` and ``doubt`` cannot be taken back
        and stay as they are but for the concepts no stop saw any more."""
        if not evidence.sighting:
            return Contents(self.labels, self.stops - 1, self.informative, self.seen,
                            self.largest, self.log_likelihood, self.log_point, self.doubt)
        seen = dict(self.seen)
        for name in evidence.sighting.counts:
            seen[name] -= 1
            if not seen[name]:
                del seen[name]
        informative = self.informative - 1
        return Contents(
            self.labels, self.stops - 1, informative, seen,
            {name: n for name, n in self.largest.items() if name in seen},
            _less(self.log_likelihood, evidence.log_likelihood, informative),
            _less(self.log_point, evidence.log_point, informative),
            {name: b for name, b in self.doubt.items() if name in seen})

    def state(self) -> list[Any]:
        """The contents as JSON types, its sums as they are (``of_state`` reads it): a sum
        re-added in another order differs in its last bits."""
        return [self.stops, self.informative, list(self.seen.items()),
                list(self.largest.items()), _listed(self.log_likelihood),
                _listed(self.log_point), [[name, list(b)] for name, b in self.doubt.items()]]

    @classmethod
    def of_state(cls, item: Sequence[Any], labels: int) -> Contents:
        """The contents ``state`` saved (``MapInputError`` for anything malformed)."""
        stops, informative, seen, largest, log_likelihood, log_point, doubt = item
        return cls(labels, int(stops), int(informative), _counts(seen), _counts(largest),
                   _sums(log_likelihood, labels), _sums(log_point, labels),
                   {str(name): (float(b[0]), float(b[1])) for name, b in doubt})

    def same_counts(self, other: Contents) -> bool:
        """Whether both count the same stops and concepts (the sums aside)."""
        return (self.stops, self.informative, self.seen, self.largest, self.doubt) == (
            other.stops, other.informative, other.seen, other.largest, other.doubt)

    @cached_property
    def union_sighting(self) -> Sighting:
        """The stops' sightings as one place, every concept sure."""
        return Sighting.of_counts(self.largest)

    def pooled_likelihood(self) -> np.ndarray:
        """The geometric mean of the informative stops' likelihoods, normalised (uniform
        when no stop saw anything)."""
        return _pooled(self.log_likelihood, self.informative, self.labels)

    def pooled_point(self) -> np.ndarray:
        """The geometric mean of the informative stops' credal points, normalised."""
        return _pooled(self.log_point, self.informative, self.labels)


def _doubt(contents: Contents, instances: Iterable[Instance]) -> dict[str, Likelihood]:
    """``contents.doubt`` after more instances: a sure one ends a concept's doubt, a
    doubtful one of a concept never seen before starts it, and the most confident
    detection's bounds are kept."""
    doubt = dict(contents.doubt)
    for name, bounds in instances:
        if bounds is None:
            doubt.pop(name, None)
        elif name in doubt or name not in contents.seen:
            doubt[name] = max(doubt.get(name, bounds), bounds)
    return doubt


def _listed(total: np.ndarray | None) -> list[float] | None:
    return None if total is None else [float(v) for v in total]


def _counts(pairs: Iterable[Sequence[Any]]) -> dict[str, int]:
    return {str(name): int(count) for name, count in pairs}


def _sums(values: Sequence[float] | None, labels: int) -> np.ndarray | None:
    if values is None:
        return None
    array = np.array(values, dtype=float)
    if array.shape != (labels,) or not np.all(np.isfinite(array)):
        raise MapInputError(f"a sum of {labels} finite numbers expected, got {values!r}")
    return array


def _sum(total: np.ndarray | None, term: np.ndarray | None) -> np.ndarray | None:
    if total is None:
        return term
    return total if term is None else total + term


def _less(total: np.ndarray | None, term: np.ndarray, count: int) -> np.ndarray | None:
    return None if total is None or not count else total - term


def _pooled(total: np.ndarray | None, count: int, labels: int) -> np.ndarray:
    if total is None or not count:
        return np.full(labels, 1.0 / labels)
    mean = total / count
    pooled = np.exp(mean - mean.max())
    return pooled / pooled.sum()


def presence_likelihood(seen: int, stops: int, spurious_rate: float) -> float:
    """P(a concept seen at ``seen`` of ``stops`` stops | present) / P(... | absent).

    Present: each stop sees it with a visibility v unknown and uniform on [0, 1] (a room's
    furniture is in view from most of its stops, a corridor's sign from one), so every
    count is equally likely, 1 / (stops + 1). Absent: each stop reports it falsely with
    probability ``spurious_rate``, a binomial.
    """
    if not 0 <= seen <= stops:
        raise MapInputError(f"a concept seen at {seen} of {stops} stops")
    log_absent = (math.lgamma(stops + 1) - math.lgamma(seen + 1)
                  - math.lgamma(stops - seen + 1) + seen * math.log(spurious_rate)
                  + (stops - seen) * math.log1p(-spurious_rate))
    return math.exp(min(-math.log(stops + 1) - log_absent, 700.0))


def quantised(ratio: float, settings: EvidenceSettings) -> float | None:
    """The level nearest to ``ratio`` in log space, or None (sure) from ``sure_likelihood``
    up (within rounding: one stop's sighting is worth exactly 1 / (2 spurious_rate))."""
    if ratio >= settings.sure_likelihood * (1.0 - 1e-9):
        return None
    log_ratio = math.log(max(ratio, 1e-12))
    return min(settings.levels, key=lambda level: abs(math.log(level) - log_ratio))


def robust_sighting(contents: Contents, settings: EvidenceSettings) -> Sighting:
    """The contents as one place with every concept's instances (the largest count one
    stop saw) soft by its quantised presence likelihood (``presence_likelihood`` over the
    informative stops), or by its detections' likelihood when no stop detected it surely
    and that is the weaker (a lower midpoint)."""
    instances: list[Instance] = []
    for name, count in contents.largest.items():
        level = quantised(presence_likelihood(contents.seen[name], contents.informative,
                                              settings.spurious_rate), settings)
        bounds = None if level is None else (level, level)
        detected = contents.doubt.get(name)
        if detected is not None and (bounds is None or sum(detected) < sum(bounds)):
            bounds = detected
        instances += [(name, bounds)] * count
    return Sighting(tuple(instances))


def segmentation_distribution(contents: Contents) -> np.ndarray:
    """The cheap reading of a group's label (module docstring); uniform without evidence."""
    return _product(contents.pooled_point(), contents)


def label_distribution(contents: Contents, prior: LabelPrior, settings: EvidenceSettings
                       ) -> np.ndarray:
    """A region's label distribution (module docstring); uniform without evidence."""
    return _product(prior.point(robust_sighting(contents, settings)), contents)


def credal_strength(sighting: Sighting, prior: LabelPrior) -> float:
    """How many observations the sighting's label intervals are worth (the imprecise
    Dirichlet model's n + s, ``mapping.dirichlet``)."""
    lower, upper = conditioned(prior.intervals(sighting))
    return total_strength(lower, upper)


def _product(credal: np.ndarray, contents: Contents) -> np.ndarray:
    if not contents.informative:
        return np.full(contents.labels, 1.0 / contents.labels)
    product = credal * contents.pooled_likelihood()
    total = float(product.sum())
    if total <= 0.0:
        return np.full(contents.labels, 1.0 / contents.labels)
    return product / total
