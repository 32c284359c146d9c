"""The map's regions: stops grouped into rooms and corridors, their labels, their ids
(docs/design.md §6.7).

Regions are shared by every particle. They follow from the stops' evidence along the
path (``mapping.segmentation``) and from the loop closures the particles accepted, read
as their total weight (the closure mass of ``ParticleFilter.step``): place identity
averaged over the topologies, not one topology's. So the filter runs the evidence model
and the segmentation once per step, after the particles' loop closures, and nothing of
it per particle.

Each step, ``observe`` decodes the window of the latest stops again (the stops before
it are fixed) and then fixes the stop that leaves the window. A fixed stop's closures
with a mass of at least ``merge_mass`` merge its region with the region of the stop it
closed to, when the two can be one area (neither label distribution argues against the
other, ``can_be_one_area``): a closure at a doorway links a room and a corridor without
making them one. A merged region keeps the older (smaller) id. The fixed stops a
closure of that mass joins are one place, and a place is in one area: when a fixed stop
joins a place, the place's stops may move together into a region of another kind the
path passes them between, where their evidence and the closures among them score better
(``_settle``): the window decides a doorway alone, and a doorway fixed on the wrong side
of a boundary would pull every later visit of it along.

Region ids are kept: a region keeps its id for as long as it has stops, a revision
gives a region created in the window the id it had, and a region that loses every stop
(merged, or dissolved by a revision) records where its stops went (``moved``), so a
client's "region N" either still answers or learns where N went. ``changes`` logs, per
observation, the regions that lost stops (``RegionChange``).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapping.dirichlet import DEFAULT_STRENGTH
from mapping.errors import MapInputError
from mapping.evidence import (
    Contents,
    EvidenceSettings,
    StopEvidence,
    credal_strength,
    label_distribution,
    robust_sighting,
)
from mapping.label_prior import LabelPrior
from mapping.segmentation import (
    Before,
    ContentRates,
    Decoder,
    SegmentationSettings,
    Step,
    WindowStop,
    place_weight,
    returned,
)
from mapping.sighting import Sighting

CHANGE_ODDS = 2.0
"""The odds at which one label distribution argues against another (``argues_against``)."""


@dataclass(frozen=True)
class RegionSettings:
    """The segmentation's path model, the evidence model, and the closure mass that
    merges regions."""

    segmentation: SegmentationSettings = field(default_factory=SegmentationSettings)
    evidence: EvidenceSettings = field(default_factory=EvidenceSettings)
    merge_mass: float = 0.5
    merge_adjacent: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.merge_mass <= 1.0:
            raise MapInputError(f"merge_mass must be in (0, 1], got {self.merge_mass}")


@dataclass(frozen=True)
class RegionChange:
    """Region ``region`` lost stops at observation ``observations``: to the regions
    ``into``; ``gone``: it has no stop left (merged, or dissolved by a revision)."""

    observations: int
    region: int
    into: tuple[int, ...]
    gone: bool


@dataclass(frozen=True, eq=False)
class _ReadContents:
    """What ``Regions._reading`` read of a region's ``contents``."""

    contents: Contents
    sighting: Sighting
    credal: np.ndarray


class Regions:
    """The regions of one map (module docstring)."""

    def __init__(self, prior: LabelPrior, settings: RegionSettings | None = None) -> None:
        self.prior = prior
        self.settings = settings or RegionSettings()
        self.labels = len(prior.labels)
        self.evidence: list[StopEvidence] = []
        self.closures: list[tuple[tuple[int, float], ...]] = []
        """Per stop: (earlier stop, closure mass) of the particles' accepted closures."""
        self.region: list[int] = []
        """Per stop: its region id."""
        self.stacks: list[tuple[int, ...]] = []
        """Per stop: the path's stack after it (``mapping.segmentation``)."""
        self.moved: dict[int, tuple[int, ...]] = {}
        """Per region id that has no stop any more: the regions its stops went to."""
        self.changes: list[RegionChange] = []
        self.next_id = 0
        self._fixed = 0
        """Stops before this one are fixed (left the window)."""
        self._xy: list[np.ndarray] = []
        self._path: list[float] = []
        self._near: list[tuple[tuple[int, float], ...]] = []
        self._members: dict[int, list[int]] = {}
        self._fixed_contents: dict[int, Contents] = {}
        self._contents: dict[int, Contents] = {}
        self._run: Contents | None = None
        """The contents of the run of stops ending at the last fixed one (all in one
        region), which starts at ``_run_start``."""
        self._run_start = 0
        self._stack: tuple[int, ...] = ()
        self._place: list[int] = []
        """Per fixed stop: the first stop of its place, the fixed stops joined to it by
        closures of at least ``merge_mass`` (``_settle``)."""
        self._place_stops: dict[int, list[int]] = {}
        self._seen: dict[str, int] = {}
        self._language: dict[int, np.ndarray] = {}
        self._distributions: dict[int, np.ndarray] = {}
        self._read: dict[int, _ReadContents] = {}
        """Per region: its sighting and credal part, for the contents they were read from
        (``_reading``)."""

    # -- input -------------------------------------------------------------------------
    def observe(self, evidence: StopEvidence, odometry: Sequence[float],
                closure_mass: Mapping[int, float]) -> None:
        """Add the next stop: its evidence, its odometry reading and the particles'
        closure mass to earlier stops; decode the window, fix the stop that leaves it."""
        node = len(self.evidence)
        self.evidence.append(evidence)
        self.closures.append(tuple(sorted((int(old), float(mass))
                                          for old, mass in closure_mass.items() if mass > 0)))
        self._add_position(node, odometry)
        for name in evidence.sighting.concepts:
            self._seen[name] = self._seen.get(name, 0) + 1
        self.region.append(-1)
        self.stacks.append(())
        lag = self.settings.segmentation.lag
        while self._fixed < node - lag + 1:
            self._fix(self._fixed, node)
        self._decode(node)

    def _add_position(self, node: int, odometry: Sequence[float]) -> None:
        xy = np.array([float(odometry[0]), float(odometry[1])])
        step = float(np.hypot(*(xy - self._xy[-1]))) if self._xy else 0.0
        self._path.append(self._path[-1] + step if self._path else 0.0)
        self._xy.append(xy)
        settings = self.settings.segmentation
        first = bisect.bisect_left(self._path, self._path[-1] - settings.proximity_path)
        near = []
        for old in range(first, node):
            weight = place_weight(xy - self._xy[old], self._path[-1] - self._path[old],
                                  settings)
            if weight > 1e-3:
                near.append((old, weight))
        self._near.append(tuple(near))

    def _content_rates(self) -> ContentRates:
        """The map's share of stops that saw each concept (half a stop added, so it is
        never 0 or 1), and per label the share among the regions' stops weighed by their
        label distributions, drawn towards the map's share by ``label_rate_strength``
        stops."""
        total = len(self.evidence) + 1.0
        overall = {name: (n + 0.5) / total for name, n in self._seen.items()}
        names = list(overall)
        base = np.array([overall[name] for name in names])
        weights = np.zeros(self.labels)
        seen = np.zeros((self.labels, len(names)))
        for region in sorted(self._contents):  # in id order: a restored map sums alike
            contents = self._contents[region]
            distribution = self.label_distribution(region)
            weights += contents.stops * distribution
            seen += np.outer(distribution, [contents.seen.get(name, 0) for name in names])
        strength = self.settings.segmentation.label_rate_strength
        by_label = (seen + strength * base) / (weights[:, None] + strength)
        return ContentRates(overall, {name: by_label[:, i] for i, name in enumerate(names)})

    # -- the window ----------------------------------------------------------------------
    def _decode(self, node: int) -> None:
        first = self._fixed
        window = [WindowStop(n, self.evidence[n], self._near[n], self.closures[n])
                  for n in range(first, node + 1)]
        before = Before(self.region.__getitem__, self._fixed_contents, self._stack, self._run)
        decoder = Decoder(self.prior, self.settings.segmentation, self._content_rates())
        self._apply(first, decoder.decode(window, before), len(self.evidence))

    def _apply(self, first: int, steps: Sequence[Step], observations: int) -> None:
        """Put the window's stops where the best path has them (module docstring: ids)."""
        previous = self.region[first:]
        ids = self._ids(first, steps, previous)
        touched = {r for r in previous if r >= 0}
        for offset, step in enumerate(steps):
            node = first + offset
            self.region[node] = ids.get(step.group, step.group)
            self.stacks[node] = tuple(ids.get(g, g) for g in step.stack)
            touched.add(self.region[node])
        for region in touched:
            self._rebuild(region, first)
        self._record_moves(first, previous, observations)

    def _ids(self, first: int, steps: Sequence[Step], previous: Sequence[int]
             ) -> dict[int, int]:
        """Ids for the path's new groups: the id of a region created in the window that
        the group's first stop was in, else a new id."""
        ids: dict[int, int] = {}
        kept = {step.group for step in steps if step.group >= 0}
        for offset, step in enumerate(steps):
            if step.group >= 0 or step.group in ids:
                continue
            before = previous[offset]
            if (before >= 0 and before not in kept and before not in ids.values()
                    and before not in self._fixed_contents):
                ids[step.group] = before
            else:
                ids[step.group] = self.next_id
                self.next_id += 1
        return ids

    def _rebuild(self, region: int, first: int) -> None:
        members = [n for n in self._members.get(region, []) if n < first]
        members += [n for n in range(first, len(self.region)) if self.region[n] == region]
        self._distributions.pop(region, None)
        if not members:
            self._members.pop(region, None)
            self._contents.pop(region, None)
            self._read.pop(region, None)
            return
        self._members[region] = members
        contents = self._fixed_contents.get(region, Contents(self.labels))
        for node in members:
            if node >= first:
                contents = contents.plus(self.evidence[node])
        self._contents[region] = contents

    def _record_moves(self, first: int, previous: Sequence[int], observations: int) -> None:
        went: dict[int, set[int]] = {}
        for offset, before in enumerate(previous):
            after = self.region[first + offset]
            if before >= 0 and before != after:
                went.setdefault(before, set()).add(after)
        for region, into in sorted(went.items()):
            gone = region not in self._members
            self._log(RegionChange(observations, region, tuple(sorted(into)), gone))

    def _log(self, change: RegionChange) -> None:
        self.changes.append(change)
        if change.gone:
            self.moved[change.region] = change.into

    # -- fixing a stop -------------------------------------------------------------------
    def _fix(self, node: int, now: int) -> None:
        region = self.region[node]
        self._fixed_contents[region] = self._fixed_contents.get(
            region, Contents(self.labels)).plus(self.evidence[node])
        if not (node > 0 and self.region[node - 1] == region and self._run is not None):
            self._run, self._run_start = Contents(self.labels), node
        self._run = self._run.plus(self.evidence[node])
        self._stack = self.stacks[node]
        self._fixed = node + 1
        for old, mass in self.closures[node]:
            if mass >= self.settings.merge_mass:
                self._merge(self.region[old], self.region[node], now)
        if self.settings.merge_adjacent and node > 0 and self.region[node - 1] != region:
            self._merge_adjacent(self.region[node - 1], self.region[node], now)
        place = self._join_place(node)
        if len(place) > 1:
            self._settle(place, now)

    def _join_place(self, node: int) -> list[int]:
        """Add the fixed stop ``node`` to the places of the stops it closed to with mass
        at least ``merge_mass`` (joining them); its place's stops."""
        self._place.append(node)
        self._place_stops[node] = [node]
        for old, mass in self.closures[node]:
            a, b = self._place[old], self._place[node]
            if mass < self.settings.merge_mass or a == b:
                continue
            keep, gone = min(a, b), max(a, b)
            for stop in self._place_stops[gone]:
                self._place[stop] = keep
            self._place_stops[keep] = sorted(self._place_stops[keep]
                                             + self._place_stops.pop(gone))
        return self._place_stops[self._place[node]]

    def _settle(self, place: Sequence[int], now: int) -> None:
        """Put the stops of one place into one region, of those the path passes them
        between, the one their evidence fits best (docs/design.md §6.7, "Places"): each
        visit of a doorway is a boundary stop the window decided alone, and a place
        fixed on the wrong side of a boundary pulls every later visit with it. The
        place moves when that scores better than where its stops are (``CHANGE_ODDS``
        times better for a place in one region)."""
        current = {self.region[n] for n in place}
        beside = [{self.region[m] for m in (n - 1, n + 1) if 0 <= m < self._fixed}
                  for n in place]
        options = [x for x in sorted(set().union(*beside) | current)
                   if all(self.region[n] == x or x in near
                          for n, near in zip(place, beside, strict=True))
                   and not any(can_be_one_area(self.label_distribution(x),
                                               self.label_distribution(r))
                               for r in current - {x})]
        if len(current) == 1:
            options = [x for x in options if x not in current]
        if not options:
            return
        decoder = Decoder(self.prior, self.settings.segmentation, self._content_rates())
        without = {}
        for region in current | set(options):
            contents = self._contents[region]
            for n in place:
                if self.region[n] == region:
                    contents = contents.minus(self.evidence[n])
            without[region] = contents
        stops = set(place)
        strength = self.settings.segmentation.closure_strength
        joins = [(n, old, math.log1p(strength * mass)) for n in place
                 for old, mass in self.closures[n] if old in stops]

        def score(region_of: Mapping[int, int]) -> float:
            """The stops' fits and, as the path model's place term has it, the closures
            that join stops of one region."""
            return (sum(decoder.fit(self.evidence[n], without[region_of[n]]) for n in place)
                    + sum(term for n, old, term in joins if region_of[n] == region_of[old]))

        now_score = score({n: self.region[n] for n in place})
        scores = [score(dict.fromkeys(place, x)) for x in options]
        best = int(np.argmax(scores))
        margin = math.log(CHANGE_ODDS) if len(current) == 1 else 0.0
        if scores[best] > now_score + margin:
            self._move(place, options[best], now)

    def _move(self, stops: Sequence[int], region: int, now: int) -> None:
        """Put fixed ``stops`` into ``region``: the regions' members and contents, the
        path's stack and run after the last fixed stop, the moves logged."""
        losing: dict[int, list[int]] = {}
        for n in stops:
            if self.region[n] != region:
                losing.setdefault(self.region[n], []).append(n)
                self.region[n] = region
        self._members[region] = sorted(self._members[region]
                                       + [n for moved in losing.values() for n in moved])
        for r in (region, *losing):
            members = [n for n in self._members[r] if self.region[n] == r]
            self._distributions.pop(r, None)
            if not members:
                for table in (self._members, self._fixed_contents, self._contents,
                              self._read):
                    table.pop(r, None)
                continue
            self._members[r] = members
            contents = Contents(self.labels)
            for n in members:
                if n < self._fixed:
                    contents = contents.plus(self.evidence[n])
            self._fixed_contents[r] = contents
            self._rebuild(r, self._fixed)
        last = self._fixed - 1
        stack = tuple(g for g in self._stack if g in self._members)
        self._stack = returned(stack, self.region[last]) if stack else (self.region[last],)
        self._run_start = last
        while self._run_start > 0 and self.region[self._run_start - 1] == self.region[last]:
            self._run_start -= 1
        self._run = Contents(self.labels)
        for n in range(self._run_start, self._fixed):
            self._run = self._run.plus(self.evidence[n])
        for r in sorted(losing):
            self._log(RegionChange(now + 1, r, (region,), r not in self._members))

    def _merge_adjacent(self, a: int, b: int, now: int) -> None:
        """Two regions the path passes straight between are one area when both are
        decided on the same label: the path model gives a new area another label than the
        one left, so the change point was a mistake."""
        first, second = self.label_distribution(a), self.label_distribution(b)
        if decided(first) is not None and decided(first) == decided(second):
            self._merge(a, b, now)

    def _merge(self, a: int, b: int, now: int) -> None:
        """Merge regions ``a`` and ``b`` into the older one when they can be one area."""
        if a == b or not can_be_one_area(self.label_distribution(a),
                                         self.label_distribution(b)):
            return
        keep, gone = min(a, b), max(a, b)
        moved = self._members.pop(gone)
        for node in moved:
            self.region[node] = keep
        self._members[keep] = sorted(self._members[keep] + moved)
        for table in (self._fixed_contents, self._contents):
            if gone in table:
                table[keep] = table[keep].union(table.pop(gone)) if keep in table \
                    else table.pop(gone)
        for node in range(self._fixed, len(self.stacks)):
            self.stacks[node] = _relabelled(self.stacks[node], gone, keep)
        self._stack = _relabelled(self._stack, gone, keep)
        self._distributions.pop(keep, None)
        self._distributions.pop(gone, None)
        self._log(RegionChange(now + 1, gone, (keep,), True))

    # -- reading -------------------------------------------------------------------------
    @property
    def ids(self) -> list[int]:
        """The ids of the regions that have stops, ascending."""
        return sorted(self._members)

    def nodes(self, region: int) -> list[int]:
        return list(self._members[region])

    def contents(self, region: int) -> Contents:
        return self._contents[region]

    def sighting(self, region: int) -> Sighting:
        """The region's contents as its credal prior classifies them: the robust union,
        doubtful concepts soft (``mapping.evidence.robust_sighting``)."""
        return self._reading(region).sighting

    def label_distribution(self, region: int) -> np.ndarray:
        """P(label | region): the evidence model's reading of its stops, with the
        language's pseudo-counts folded in (``dirichlet``)."""
        if region in self._distributions:
            return self._distributions[region]
        dirichlet = self.dirichlet(region)
        distribution = dirichlet / dirichlet.sum()
        if self.prior.knows(self.sighting(region)):  # not an answer asked by a read
            self._distributions[region] = distribution
        return distribution

    def dirichlet(self, region: int) -> np.ndarray:
        """The region's Dirichlet: its credal part plus the language's pseudo-counts."""
        credal = self.credal(region)
        language = self._language.get(region)
        return credal if language is None else credal + language

    def credal(self, region: int) -> np.ndarray:
        """The credal part of the region's Dirichlet: the evidence model's label
        distribution times the strength of its credal prior (the imprecise Dirichlet
        model's, ``mapping.dirichlet``) plus one per stop that saw something. Read-only
        (shared by later calls)."""
        return self._reading(region).credal

    def _reading(self, region: int) -> _ReadContents:
        """The region's sighting and credal part, read anew only when its contents
        changed: both are functions of the contents alone (the prior keeps its first
        answer per sighting, ``mapping.label_prior``), a step changes the contents of a
        few regions, and every region's are read after each step (its summary, the
        language's view of the map)."""
        contents = self._contents[region]
        kept = self._read.get(region)
        if kept is not None and kept.contents is contents:
            return kept
        sighting = robust_sighting(contents, self.settings.evidence)
        distribution = label_distribution(contents, self.prior, self.settings.evidence)
        strength = (contents.informative + credal_strength(sighting, self.prior)
                    if contents.informative else DEFAULT_STRENGTH)
        credal = strength * distribution
        credal.flags.writeable = False
        kept = _ReadContents(contents, sighting, credal)
        if self.prior.knows(sighting):  # not from an answer only a read asked for
            self._read[region] = kept
        return kept

    def where(self, region: int) -> tuple[int, ...]:
        """The regions that now hold the stops of ``region``: itself while it has stops,
        else where they went, followed to regions that have stops."""
        if region not in self._members and region not in self.moved:
            raise MapInputError(f"no region {region} was ever part of this map")
        return holders(region, self._members.keys(), self.moved)

    # -- snapshots -----------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        """What ``restore`` needs besides the frames and the prior cache, as JSON types:
        each stop's region, closures and (where some instance is doubtful) sighting, the
        window's stacks, the fixed part's stack and run, the ids' history, and the
        regions' contents as they are: merges add a region's evidence up in another
        order than its stops', and a sum re-added in stop order differs in its last bits
        from the one every later step builds on."""
        return {
            "region": list(self.region),
            "closures": [[node, [[old, mass] for old, mass in closures]]
                         for node, closures in enumerate(self.closures) if closures],
            "sightings": [[node, [[name, None if bounds is None else list(bounds)]
                                  for name, bounds in e.sighting.instances]]
                          for node, e in enumerate(self.evidence) if not e.sighting.is_sure],
            "fixed": self._fixed,
            "run_start": self._run_start,
            "stack": list(self._stack),
            "stacks": [list(stack) for stack in self.stacks[self._fixed:]],
            "next_id": self.next_id,
            "changes": [[c.observations, c.region, list(c.into), c.gone] for c in self.changes],
            "contents": [[region, c.state()] for region, c in self._contents.items()],
            "fixed_contents": [[region, c.state()] for region, c in self._fixed_contents.items()],
            "run": None if self._run is None else self._run.state(),
        }

    def restore(self, document: Mapping[str, Any], odometry: Sequence[Sequence[float]],
                counts: Sequence[Mapping[str, int]]) -> None:
        """Rebuild the regions ``state`` saved, for a map whose frames have these odometry
        readings and object counts (a fresh ``Regions`` only; the prior cache must hold
        every sighting's answer). ``MapInputError`` naming what does not fit."""
        if self.evidence:
            raise MapInputError("regions restore into an empty map only")
        soft = {int(node): Sighting(tuple((str(name), None if b is None else
                                           (float(b[0]), float(b[1])))
                                          for name, b in instances))
                for node, instances in document["sightings"]}
        regions = [int(r) for r in document["region"]]
        if len(regions) != len(counts) or len(odometry) != len(counts):
            raise MapInputError(f"{len(regions)} stops' regions for {len(counts)} frames")
        closures = {int(node): tuple((int(old), float(mass)) for old, mass in items)
                    for node, items in document["closures"]}
        for node, items in closures.items():
            if not 0 <= node < len(counts) or any(
                    not 0 <= old < node or not 0.0 <= mass <= 1.0 + 1e-9 for old, mass in items):
                raise MapInputError(f"stop {node}: closures must be to earlier stops, with "
                                    "a mass in [0, 1]")
        for node in range(len(counts)):
            sighting = soft.get(node, Sighting.of_counts(counts[node]))
            if sighting.counts != {k: v for k, v in counts[node].items() if v > 0}:
                raise MapInputError(f"stop {node}: its sighting does not count as its frame")
            evidence = StopEvidence.read(sighting, self.prior)
            self.evidence.append(evidence)
            self.closures.append(closures.get(node, ()))
            self._add_position(node, odometry[node])
            for name in sighting.concepts:
                self._seen[name] = self._seen.get(name, 0) + 1
        self.region = regions
        self._fixed = int(document["fixed"])
        self._run_start = int(document["run_start"])
        window = [tuple(int(g) for g in stack) for stack in document["stacks"]]
        if not 0 <= self._run_start <= self._fixed <= len(regions) or \
                len(window) != len(regions) - self._fixed:
            raise MapInputError("the fixed part, its run and the window do not fit the stops")
        self.stacks = [()] * self._fixed + window
        self._stack = tuple(int(g) for g in document["stack"])
        self.next_id = int(document["next_id"])
        if any(not 0 <= r < self.next_id for r in regions):
            raise MapInputError(f"stop regions must be ids below {self.next_id}")
        if any(g not in regions for stack in (self._stack, *window) for g in stack):
            raise MapInputError("the path's stacks name regions that hold no stop")
        for node, region in enumerate(regions):
            self._members.setdefault(region, []).append(node)
            if node < self._fixed:
                self._fixed_contents[region] = self._fixed_contents.get(
                    region, Contents(self.labels)).plus(self.evidence[node])
            self._contents[region] = self._contents.get(
                region, Contents(self.labels)).plus(self.evidence[node])
        for node in range(self._fixed):
            self._join_place(node)
        self._run = None
        for node in range(self._run_start, self._fixed):
            self._run = (self._run or Contents(self.labels)).plus(self.evidence[node])
        self._contents = _saved(document["contents"], self._contents, self.labels, "region")
        self._fixed_contents = _saved(document["fixed_contents"], self._fixed_contents,
                                      self.labels, "fixed part of region")
        if (document["run"] is None) != (self._run is None):
            raise MapInputError("the run of fixed stops does not fit the stops")
        if self._run is not None:
            self._run = _saved([[self._run_start, document["run"]]],
                               {self._run_start: self._run}, self.labels,
                               "run from stop")[self._run_start]
        for observations, region, into, gone in document["changes"]:
            self._log(RegionChange(int(observations), int(region),
                                   tuple(int(r) for r in into), bool(gone)))

    # -- language ------------------------------------------------------------------------
    def set_language(self, counts: Mapping[int, np.ndarray]) -> None:
        """Replace every region's language pseudo-counts (regions absent: none)."""
        self._language = {region: np.asarray(value, dtype=float)
                          for region, value in counts.items()}
        self._distributions.clear()

    def language(self, region: int) -> np.ndarray | None:
        return self._language.get(region)


def _saved(items: Sequence[Sequence[Any]], derived: Mapping[int, Contents], labels: int,
           what: str) -> dict[int, Contents]:
    """The contents a snapshot saved, in its order, once each fits the one ``derived``
    from the stops: the same counts, and sums equal but for the order of addition."""
    saved = {int(region): Contents.of_state(item, labels) for region, item in items}
    if saved.keys() != derived.keys():
        raise MapInputError(f"contents saved for {sorted(saved)}, the stops make "
                            f"{sorted(derived)}")
    for region, contents in saved.items():
        expected = derived[region]
        if not contents.same_counts(expected) or not all(
                (a is None and b is None) or (a is not None and b is not None
                                              and np.allclose(a, b, rtol=1e-9, atol=1e-9))
                for a, b in ((contents.log_likelihood, expected.log_likelihood),
                             (contents.log_point, expected.log_point))):
            raise MapInputError(f"the saved contents of {what} {region} do not add up to "
                                "its stops'")
    return saved


def decided(distribution: np.ndarray) -> int | None:
    """The label the distribution is decided on (at least ``CHANGE_ODDS`` times as
    probable as any other), else None."""
    best = int(np.argmax(distribution))
    others = np.delete(distribution, best)
    return best if not len(others) or distribution[best] >= CHANGE_ODDS * others.max() \
        else None


def argues_against(likelihood: np.ndarray, region: np.ndarray) -> bool:
    """The generalised likelihood ratio of "an area of the best label of ``likelihood``"
    against "an area whose labels are distributed as ``region``" reaches ``CHANGE_ODDS``."""
    return float(np.max(likelihood)) >= CHANGE_ODDS * float(np.dot(likelihood, region))


def can_be_one_area(a: np.ndarray, b: np.ndarray) -> bool:
    """Neither label distribution argues against the other (each in turn as the
    likelihood); a uniform one (no evidence) fits any."""
    if np.ptp(a) <= 1e-9 or np.ptp(b) <= 1e-9:
        return True
    return not (argues_against(a, b) or argues_against(b, a))


def _relabelled(stack: tuple[int, ...], gone: int, keep: int) -> tuple[int, ...]:
    """The stack with ``gone`` read as ``keep``, each region at its top-most place."""
    relabelled = [keep if g == gone else g for g in stack]
    return tuple(reversed(dict.fromkeys(reversed(relabelled))))


def holders(region: int, current: Collection[int],
            moved: Mapping[int, tuple[int, ...]]) -> tuple[int, ...]:
    """The regions among ``current`` (those with stops) that hold the stops of ``region``,
    following ``moved`` (a region without stops -> where its stops went). Iterative: a long
    map moves a region many times over."""
    found: set[int] = set()
    seen: set[int] = set()
    pending = [region]
    while pending:
        here = pending.pop()
        if here in seen:
            continue
        seen.add(here)
        if here in current:
            found.add(here)
        else:
            pending.extend(moved.get(here, ()))
    return tuple(sorted(found))
