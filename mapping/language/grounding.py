"""Grounding: which region a phrase refers to, as a posterior over the view's regions.

A ``Referent`` is one place talked about (a name, or a place given only by its label);
each sentence or answer about it is a ``Constraint``, and its posterior is the normalised
product of their likelihoods under a uniform prior over regions. Robot poses of past
sentences are ``Anchor``s, kept in the frame of the region the robot was in. The
likelihoods and why: docs/design.md §7.3.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from mapping.language.lexicon import Reading
from mapping.language.relations import (
    RelationParameters,
    between,
    landmark_relative,
    robot_relative,
)
from mapping.language.sentences import Relation
from mapping.language.understanding import Predicate
from mapping.language.view import MapView, Pose


@dataclass(frozen=True)
class Anchor:
    """Where the robot was when something was said, in the frame of its region.

    The frame is the region's position and heading (0 when the view gives none);
    ``offset`` and ``heading`` are the robot's pose in it, ``position`` and
    ``frame_heading`` the region's frame at the time, kept for when the region is gone.
    """

    region_id: int
    offset: tuple[float, float]
    heading: float
    position: tuple[float, float]
    frame_heading: float

    @classmethod
    def of(cls, view: MapView) -> Anchor:
        x, y, theta = view.pose
        region = view.regions[view.index_of(view.current_region)]
        frame = region.heading if region.heading is not None else 0.0
        dx, dy = x - region.position[0], y - region.position[1]
        c, s = math.cos(frame), math.sin(frame)
        return cls(view.current_region, (c * dx + s * dy, -s * dx + c * dy), theta - frame,
                   (x, y), frame)

    def resolve(self, view: MapView) -> tuple[int, Pose]:
        """The robot's region and pose then, in the coordinates of ``view``."""
        if not view.has(self.region_id):
            distances = np.hypot(*(view.positions() - np.asarray(self.position)).T)
            nearest = view.ids[int(np.argmin(distances))]
            return nearest, (*self.position, self.heading + self.frame_heading)
        region = view.regions[view.index_of(self.region_id)]
        frame = region.heading if region.heading is not None else self.frame_heading
        c, s = math.cos(frame), math.sin(frame)
        dx, dy = self.offset
        return self.region_id, (region.position[0] + c * dx - s * dy,
                                region.position[1] + s * dx + c * dy, frame + self.heading)


@dataclass(frozen=True)
class Constraint:
    """One sentence or answer about a referent, and where the robot was then.

    ``answer`` is None for a description, True/False for the answer to a question.
    """

    predicate: Predicate
    anchor: Anchor
    answer: bool | None = None


DEFAULT_SPEAKER = "guide"
"""Who said a description when no one is named."""


@dataclass
class Referent:
    """A place talked about: how it was first named, by whom, and everything said about
    it."""

    key: str
    reading: Reading
    constraints: list[Constraint] = field(default_factory=list)
    speaker: str = DEFAULT_SPEAKER

    @property
    def label(self) -> str | None:
        return self.reading.label

    @property
    def phrase(self) -> str:
        return self.reading.phrase.text

    @property
    def is_egocentric(self) -> bool:
        """True when only "this is ..." sentences (and answers to "is this ...?") locate it."""
        return all(c.predicate.relation is Relation.HERE for c in self.constraints)


@dataclass(frozen=True)
class NoiseModel:
    """How often people are wrong: about where they stand (``egocentric_slip``, relative
    likelihood of another region) and in any yes/no answer (``answer_noise`` = ε)."""

    egocentric_slip: float = 1e-3
    answer_noise: float = 0.05


class Grounder:
    """Posteriors of referents over one view's regions (see the module docstring)."""

    def __init__(
        self,
        view: MapView,
        referents: Mapping[str, Referent],
        names: Mapping[str, str],
        label_prior: Mapping[str, np.ndarray],
        relations: RelationParameters,
        noise: NoiseModel,
    ) -> None:
        self.view = view
        self._referents = referents
        self._names = names
        self._label_prior = label_prior
        self._relations = relations
        self._noise = noise
        self._positions = view.positions()
        self._memo: dict[str, np.ndarray | None] = {}

    def posterior(self, key: str, visiting: frozenset[str] = frozenset()) -> np.ndarray | None:
        if not visiting and key in self._memo:
            return self._memo[key]
        inner = visiting | {key}
        product, used = np.ones(len(self.view.regions)), False
        for constraint in self._referents[key].constraints:
            likelihood = self.likelihood(constraint, inner)
            if likelihood is not None:
                product, used = product * likelihood, True
                total = product.sum()
                if total <= 0.0:
                    used = False
                    break
                product = product / total
        result = product if used else None
        if not visiting:
            self._memo[key] = result
        return result

    def likelihood(
        self, constraint: Constraint, visiting: frozenset[str] = frozenset()
    ) -> np.ndarray | None:
        fit = self.applicability(constraint.predicate, constraint.anchor, visiting)
        if fit is None:
            return None
        if constraint.answer is None:
            if constraint.predicate.relation is Relation.HERE:
                return np.maximum(fit, self._noise.egocentric_slip)
            return fit
        return self.answer_likelihood(fit, constraint.answer)

    def answer_likelihood(self, fit: np.ndarray, yes: bool) -> np.ndarray:
        eps = self._noise.answer_noise
        agree = eps + (1.0 - 2.0 * eps) * fit
        return agree if yes else 1.0 - agree

    def applicability(
        self, predicate: Predicate, anchor: Anchor, visiting: frozenset[str] = frozenset()
    ) -> np.ndarray | None:
        """A(r) for every region r, or None when the landmark cannot be located."""
        region, pose = anchor.resolve(self.view)
        relation, landmarks = predicate.relation, predicate.landmarks
        if relation is Relation.THERE:
            if predicate.target is None or not self.view.has(predicate.target):
                return None
            return self._indicator(predicate.target)
        if relation is Relation.HERE:
            return self._indicator(region)
        if not landmarks:
            fit = robot_relative(relation, pose, self._positions, self._relations,
                                 predicate.count)
            fit[self.view.index_of(region)] = 0.0
            return fit
        priors = []
        for landmark in landmarks:
            prior = self.landmark_prior(landmark, visiting)
            if prior is None:
                return None
            priors.append(prior)
        if relation is Relation.BETWEEN:
            return np.einsum("fab,a,b->f", between(self._positions, self._relations),
                             priors[0], priors[1])
        return landmark_relative(relation, pose, self._positions, self._relations,
                                 predicate.count) @ priors[0]

    def _indicator(self, region_id: int) -> np.ndarray:
        fit = np.zeros(len(self.view.regions))
        fit[self.view.index_of(region_id)] = 1.0
        return fit

    def landmark_prior(
        self, landmark: Reading, visiting: frozenset[str] = frozenset()
    ) -> np.ndarray | None:
        key = self._names.get(landmark.name) if landmark.name is not None else None
        if key is not None and key not in visiting:
            located = self.posterior(key, visiting)
            if located is not None:
                return located
        if landmark.label is not None:
            column = self._label_prior[landmark.label]
            if column.sum() > 0.0:
                return column / column.sum()
        return None


def entropy_bits(distribution: np.ndarray) -> float:
    p = distribution[distribution > 0.0]
    return float(-(p * np.log2(p)).sum())
