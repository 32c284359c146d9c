"""Region boundaries along the path: the most probable assignment of the latest stops to
regions, revised at every step (docs/design.md §6.7).

The path model. Stop by stop the robot stays in the area it is in, with probability
1 - h, or leaves it (h, ``change_probability``): back into an area it came from (a share
ρ, ``return_share``, of the changes, split evenly among the areas it can return to) or
into a new area. The areas it can return to are the one below the current area on the
path's stack (a room is left through the door it was entered by) and any area holding
a stop the new stop is at: near by odometry, or joined by the loop closures the
particles accepted. A return is expected where the area is: a return to an area none
of whose stops is near the new stop (by the place term below) or joined to it keeps
only ``unplaced_return`` of its share, which goes to a new area (a stop along a
corridor, away from the door of the room it would return to, is more likely a new room
than that room again). Entering a new area pushes it on the stack, returning pops back
to the area returned to (or pushes it, when it is not on the stack).

What a stop says (each term a log likelihood ratio against "the stop is in an area of
its own", so a new area's first stop scores 0 but for its label term):

* label: the stop's likelihood L (``mapping.evidence.StopEvidence``) under the area's
  label distribution m, log(K Σ_k m_k L_k). Continuing, m is the current visit's
  (the run of stops since the path entered the area): a corridor region that once
  absorbed an office stop must not carry that into every later corridor stop. Returning,
  m is the area's. A new area's labels exclude the label of the area left,
  m_new ∝ 1 - m_left (two areas next to each other are of different kinds);
* content: the concepts the stop saw or did not see, under a Beta-Bernoulli model of
  the area's stops, per concept of the map, against the map's overall rate of stops
  that saw it, weighted by ``content_weight``: the stops of one room see the same
  furniture. The model's prior mean is the rate at the stops of areas of the area's
  label (``ContentRates``: the map's regions weighed by their label distributions),
  with ``content_strength`` pseudo-stops, so a short visit is already read against
  what stops of its kind see: a corridor stop that sees nothing or a sign is unlike an
  office's stops, a table unlike a corridor's, also in a new area (read with its label
  prior). A stop that saw nothing may have been blind (``blind_rate``): its probability
  is b + (1 - b) Π (1 - p), so one blind stop in a room costs little. It counts the
  same objects the label term does, hence the weight below one;
* place: an earlier stop of the area is near the stop, a 2-D Gaussian kernel of the
  odometry offset with the spread of stops at one place and an error growing with the
  path length walked in between, log(1 + π A Σ N(offset)) (π ``revisit_prior``, A
  ``proximity_area``, the density of "another place" being 1/A); and the particles'
  closure mass to the area's stops, log(1 + κ q) (κ ``closure_strength``).

The decoder keeps the stops before the window (the last ``lag`` stops) as they are and
finds the best assignment of the window's stops by exhaustive search over every option
at every stop (continue, each return, new): exact for the window, with prefixes shared,
a few dozen paths. A stop leaves the window after ``lag`` steps and is then fixed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mapping.errors import MapInputError
from mapping.evidence import Contents, StopEvidence, segmentation_distribution
from mapping.label_prior import LabelPrior
from mapping.sighting import Sighting

RETURN_THRESHOLD = 0.5
"""A place term (nats) above which an area becomes a return option for the stop."""


@dataclass(frozen=True)
class SegmentationSettings:
    """The path model's parameters (module docstring); tuned on the test ground's tuning
    tours (docs/region-test-ground.md)."""

    change_probability: float = 0.4
    return_share: float = 0.7
    lag: int = 3
    label_weight: float = 0.7
    content_weight: float = 0.5
    content_strength: float = 3.0
    stop_spread: float = 0.4
    odometry_error: float = 0.05
    proximity_path: float = 40.0
    proximity_area: float = 20.0
    revisit_prior: float = 0.3
    closure_strength: float = 50.0
    label_rate_strength: float = 5.0
    blind_rate: float = 0.05
    unplaced_return: float = 0.5

    def __post_init__(self) -> None:
        for name in ("change_probability", "return_share", "blind_rate", "unplaced_return"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise MapInputError(f"{name} must be in (0, 1), got {getattr(self, name)}")
        if self.lag < 1:
            raise MapInputError(f"lag must be at least 1, got {self.lag}")
        for name in ("label_weight", "content_weight", "content_strength", "stop_spread",
                     "odometry_error",
                     "proximity_path", "proximity_area", "revisit_prior", "closure_strength",
                     "label_rate_strength"):
            if getattr(self, name) < 0.0:
                raise MapInputError(f"{name} must not be negative, got {getattr(self, name)}")


@dataclass(frozen=True)
class ContentRates:
    """How often the map's stops see each concept: over all stops (``overall``, the
    reference "some other area") and per label (``by_label``, each region's stops counted
    by its label distribution): the expected content of an area of a given label."""

    overall: Mapping[str, float]
    by_label: Mapping[str, np.ndarray]


@dataclass(frozen=True)
class WindowStop:
    """What the decoder knows of one stop of the window: its evidence, the earlier stops
    near it (with the place kernel's weight π A N(offset)) and the earlier stops the
    particles closed a loop to (with the closure mass)."""

    node: int
    evidence: StopEvidence
    near: tuple[tuple[int, float], ...] = ()
    closures: tuple[tuple[int, float], ...] = ()


@dataclass(frozen=True)
class Before:
    """The stops before the window, fixed: each one's group, each group's contents, the
    path's stack after the last of them and the contents of the run it ends."""

    group_of: Callable[[int], int]
    contents: Mapping[int, Contents]
    stack: tuple[int, ...]
    run: Contents | None


@dataclass(frozen=True)
class Step:
    """A window stop's place on the best path: its group (an existing id, or a new one,
    numbered -1, -2, ... in order of appearance) and the stack after it."""

    group: int
    stack: tuple[int, ...]


class _Path:
    """A path prefix during the search: the groups' contents as it left them (only the
    groups it changed), the stack, the current run, the window's choices so far."""

    __slots__ = ("changed", "stack", "run", "steps", "score", "new_groups", "priors")

    def __init__(self, changed: dict[int, Contents], stack: tuple[int, ...],
                 run: Contents | None, steps: tuple[Step, ...], score: float,
                 new_groups: int, priors: dict[int, np.ndarray]) -> None:
        self.changed, self.stack, self.run = changed, stack, run
        self.steps, self.score, self.new_groups = steps, score, new_groups
        self.priors = priors
        """Per new group of the path: its label prior, excluding the area it left."""


class Decoder:
    """The window search of the module docstring, for one window."""

    def __init__(self, prior: LabelPrior, settings: SegmentationSettings,
                 rates: ContentRates) -> None:
        self.prior = prior
        self.settings = settings
        self.rates = rates
        self._labels = len(prior.labels)
        self._distributions: dict[Contents, np.ndarray] = {}
        self._names = list(rates.overall)
        overall = np.array([rates.overall[name] for name in self._names])
        self._log_rate, self._log_miss = np.log(overall), np.log1p(-overall)
        self._by_label = np.array(
            [rates.by_label.get(name, np.full(self._labels, rates.overall[name]))
             for name in self._names]).reshape(len(self._names), self._labels)
        """Per concept (row), its rate at the stops of areas of each label."""
        self._seen_at: dict[Sighting, np.ndarray] = {}
        self._counts: dict[Contents, np.ndarray] = {}
        self.score = math.nan
        """The log score of the best path of the last ``decode`` (module docstring)."""

    def decode(self, window: Sequence[WindowStop], before: Before) -> list[Step]:
        """The best path through the window (module docstring); ties go to the option
        tried first (continue, then returns in stack order, then new)."""
        best: list[_Path] = []
        start = _Path({}, before.stack, before.run, (), 0.0, 0, {})
        self._search(window, 0, start, before, best)
        self._distributions.clear()
        self.score = best[0].score
        return list(best[0].steps)

    # -- the search --------------------------------------------------------------------
    def _search(self, window: Sequence[WindowStop], index: int, path: _Path,
                before: Before, best: list[_Path]) -> None:
        if index == len(window):
            if not best or path.score > best[0].score:
                best[:] = [path]
            return
        stop = window[index]
        last = index == len(window) - 1
        for option in self._options(stop, path, window, before, last):
            self._search(window, index + 1, option, before, best)

    def _options(self, stop: WindowStop, path: _Path, window: Sequence[WindowStop],
                 before: Before, last: bool) -> list[_Path]:
        """Every way the path can go on at ``stop``; ``last``: the window's last stop,
        after which no stop reads the contents, so they are not made."""
        s = self.settings
        if not path.stack:
            return [self._new(stop, path, 0.0, before, last)]
        current = path.stack[-1]
        options = [self._enter(stop, path, current, math.log1p(-s.change_probability),
                               True, window, before, last)]
        returns = self._returns(stop, path, window, before)
        factors = [1.0 if self._placed(stop, path, group, window, before) else
                   s.unplaced_return for group in returns]
        for group, factor in zip(returns, factors, strict=True):
            options.append(self._enter(
                stop, path, group,
                math.log(s.change_probability * s.return_share * factor / len(returns)),
                False, window, before, last))
        # the share unplaced returns give up goes to a new area
        new_share = 1.0 - s.return_share * sum(factors) / len(returns) if returns else 1.0
        options.append(self._new(stop, path, math.log(s.change_probability * new_share),
                                 before, last))
        return options

    def _placed(self, stop: WindowStop, path: _Path, group: int,
                window: Sequence[WindowStop], before: Before) -> bool:
        """Whether an earlier stop of ``group`` is near ``stop`` or joined to it by a
        closure: where a return to it is expected (module docstring)."""
        place = sum(w for node, w in stop.near
                    if self._group_on_path(node, path, window, before) == group)
        return math.log1p(place) > RETURN_THRESHOLD or any(
            self._group_on_path(node, path, window, before) == group
            for node, _ in stop.closures)

    def _returns(self, stop: WindowStop, path: _Path, window: Sequence[WindowStop],
                 before: Before) -> list[int]:
        current = path.stack[-1]
        found: list[int] = []
        if len(path.stack) >= 2:
            found.append(path.stack[-2])
        place: dict[int, float] = {}
        for node, weight in stop.near:
            group = self._group_on_path(node, path, window, before)
            place[group] = place.get(group, 0.0) + weight
        for group, weight in place.items():
            if math.log1p(weight) > RETURN_THRESHOLD and group not in found:
                found.append(group)
        for node, _ in stop.closures:
            group = self._group_on_path(node, path, window, before)
            if group not in found:
                found.append(group)
        return [g for g in found if g != current]

    def _enter(self, stop: WindowStop, path: _Path, group: int, transition: float,
               continuing: bool, window: Sequence[WindowStop], before: Before,
               last: bool) -> _Path:
        contents = self._contents(group, path, before)
        run = path.run if continuing else None
        score = path.score + transition + self._emission(stop, group, contents, run, path,
                                                         window, before)
        stack = path.stack if continuing else returned(path.stack, group)
        steps = (*path.steps, Step(group, stack))
        if last:
            return _Path(path.changed, stack, None, steps, score, path.new_groups, path.priors)
        changed = dict(path.changed)
        changed[group] = contents.plus(stop.evidence)
        run = run if run is not None else Contents(self._labels)
        return _Path(changed, stack, run.plus(stop.evidence), steps, score, path.new_groups,
                     path.priors)

    def _new(self, stop: WindowStop, path: _Path, transition: float, before: Before,
             last: bool) -> _Path:
        group = -(path.new_groups + 1)
        score = path.score + transition
        priors = path.priors
        if path.stack:
            left = path.stack[-1]
            excluded = 1.0 - self._distribution(self._contents(left, path, before),
                                                path.priors.get(left)) + 1e-3
            excluded /= excluded.sum()
            score += self._fit(stop.evidence, excluded, Contents(self._labels))
            priors = {**priors, group: excluded}
        stack = (*path.stack, group)
        steps = (*path.steps, Step(group, stack))
        if last:
            return _Path(path.changed, stack, None, steps, score, path.new_groups + 1, priors)
        alone = Contents(self._labels).plus(stop.evidence)
        changed = dict(path.changed)
        changed[group] = alone
        return _Path(changed, stack, alone, steps, score, path.new_groups + 1, priors)

    # -- what a stop says ------------------------------------------------------------------
    def fit(self, evidence: StopEvidence, contents: Contents) -> float:
        """The label and content terms of a stop in an area of ``contents`` (the module
        docstring's, read with the area's label distribution)."""
        return self._fit(evidence, self._distribution(contents), contents)

    def _fit(self, evidence: StopEvidence, label: np.ndarray, contents: Contents) -> float:
        s = self.settings
        score = s.label_weight * math.log(max(self._labels * float(label @ evidence.likelihood),
                                              1e-300))
        if s.content_weight:
            score += s.content_weight * self._content(evidence, contents, label)
        return score

    def _emission(self, stop: WindowStop, group: int, contents: Contents,
                  run: Contents | None, path: _Path, window: Sequence[WindowStop],
                  before: Before) -> float:
        s = self.settings
        reading = run if run is not None and run.stops else contents
        score = self._fit(stop.evidence, self._distribution(reading, path.priors.get(group)),
                          contents)
        place = sum(w for node, w in stop.near
                    if self._group_on_path(node, path, window, before) == group)
        mass = sum(m for node, m in stop.closures
                   if self._group_on_path(node, path, window, before) == group)
        return score + math.log1p(place) + math.log1p(s.closure_strength * mass)

    def _content(self, evidence: StopEvidence, contents: Contents, label: np.ndarray
                 ) -> float:
        a = self.settings.content_strength
        seen = self._seen_at.get(evidence.sighting)
        if seen is None:
            counts = evidence.sighting.counts
            seen = self._seen_at[evidence.sighting] = np.array(
                [name in counts for name in self._names], dtype=bool)
        counts_in_area = self._counts.get(contents)
        if counts_in_area is None:
            counts_in_area = self._counts[contents] = np.array(
                [contents.seen.get(name, 0) for name in self._names], dtype=float)
        p = (counts_in_area + a * (self._by_label @ label)) / (contents.stops + a)
        total = float(np.where(seen, np.log(p) - self._log_rate,
                               np.log1p(-p) - self._log_miss).sum())
        if evidence.sighting:
            return total
        # a stop that saw nothing may have been blind: P(nothing | area) is
        # b + (1 - b) * prod(1 - p), against the same for the map's rates
        b = self.settings.blind_rate
        reference = float(self._log_miss.sum())
        return (math.log(b + (1.0 - b) * math.exp(total + reference))
                - math.log(b + (1.0 - b) * math.exp(reference)))

    def _distribution(self, contents: Contents, prior: np.ndarray | None = None
                      ) -> np.ndarray:
        """``segmentation_distribution`` (once per contents object and search), times
        the label prior of a new area of the path."""
        cached = self._distributions.get(contents)
        if cached is None:
            cached = self._distributions[contents] = segmentation_distribution(contents)
        if prior is None:
            return cached
        product = cached * prior
        return product / product.sum()

    # -- the path's groups -----------------------------------------------------------------
    def _contents(self, group: int, path: _Path, before: Before) -> Contents:
        contents = path.changed.get(group)
        if contents is None:
            contents = before.contents.get(group)
        return contents if contents is not None else Contents(self._labels)

    @staticmethod
    def _group_on_path(node: int, path: _Path, window: Sequence[WindowStop],
                       before: Before) -> int:
        """The group of an earlier stop: fixed before the window, else the path's."""
        first = window[0].node
        return before.group_of(node) if node < first else path.steps[node - first].group


def returned(stack: tuple[int, ...], group: int) -> tuple[int, ...]:
    """The stack after returning to ``group``: popped down to it, or pushed."""
    if group in stack:
        return stack[:stack.index(group) + 1]
    return (*stack, group)


def place_weight(offset: np.ndarray, path_length: float,
                 settings: SegmentationSettings) -> float:
    """π A N(offset; 0, σ² I), σ² = 2 σ_spot² + (c ℓ)²: how much more likely the offset
    is if the two stops are at one place than anywhere in an area A (module docstring)."""
    variance = 2.0 * settings.stop_spread ** 2 + (settings.odometry_error * path_length) ** 2
    density = math.exp(-float(offset @ offset) / (2.0 * variance)) / (2.0 * math.pi * variance)
    return settings.revisit_prior * settings.proximity_area * density
