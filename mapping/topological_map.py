"""``TopologicalMap``: the facade the REST service and the CLI use.

Feed it one observation per stop (``observe``), ask it about regions and poses. All
randomness comes from the constructor's ``seed``, so replaying the same observations in
the same order rebuilds the same state (the service stores observations, not particles).
``snapshot``/``restore`` save and load that state (``mapping.snapshot``, JSON), so a
replay can start from a snapshot instead; ``set_language_evidence`` adds what the
language model says about regions (``mapping.language_anchoring``).

A region id is kept while the region has stops; one that lost them all (merged, or
dissolved when the segmentation revised the latest stops) is ``gone``: ``region`` and
``label_distribution`` raise ``RegionGone`` naming the regions its stops went to, and
``region_changes`` lists, per observation, the regions that lost stops and where to.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from credal.objects import ObjectEvidence
from mapping import posterior, snapshot
from mapping.closure_validation import LoopClosureValidator, measurement_in_data
from mapping.errors import MapInputError
from mapping.evidence import Contents
from mapping.filter import FilterSettings, ParticleFilter, StepInfo
from mapping.frame import Frame, Pose, RelativeMeasurement
from mapping.label_prior import LabelPrior, PriorSource
from mapping.language_anchoring import AnchoredEvidence, LabelEvidence, anchor, language_counts
from mapping.particle import Particle
from mapping.posterior import most_probable_label
from mapping.regions import RegionChange, Regions
from mapping.sighting import Objects


@dataclass(frozen=True)
class RegionSummary:
    """A region of the map with its label distribution and the evidence its credal
    interval classifies."""

    id: int
    nodes: tuple[int, ...]
    objects: dict[str, int]
    """Per concept, the largest count one of its stops saw."""
    label_distribution: dict[str, float]
    evidence: Objects
    """The region's contents as its credal prior classifies them (``Sighting.query``):
    counts when every concept is sure, else one ``ObjectEvidence`` per instance, a
    doubtful concept's with its presence likelihood (``mapping.evidence``)."""
    credal: dict[str, float]
    """The credal part of the region's Dirichlet: what its stops saw, without language
    (what language weighs its descriptions against)."""
    views: int = 0
    """How many of its stops saw something: the views its label distribution pools."""

    @property
    def label(self) -> str:
        """The most probable label, or ``unknown`` when no label is more probable than
        every other (``mapping.posterior.most_probable_label``)."""
        return most_probable_label(self.label_distribution)


class RegionGone(MapInputError):
    """A region id that no longer has stops; ``into``: the regions that hold them now."""

    def __init__(self, region: int, into: tuple[int, ...]) -> None:
        self.region, self.into = region, into
        super().__init__(gone_message(region, into))


def gone_message(region: int, into: tuple[int, ...]) -> str:
    """``region 4 is gone: its stops are in regions 2, 7``."""
    where = ", ".join(str(r) for r in into)
    return f"region {region} is gone: its stops are in region{'s' if len(into) > 1 else ''} {where}"


@dataclass(frozen=True)
class MapSummary:
    """What the whole-map queries read, copied out of the map (later observations do not
    change it): the regions (a node's label distribution is its region's), the most
    probable particle's poses and loop closures, and where moved regions went."""

    regions: tuple[RegionSummary, ...]
    poses: np.ndarray
    """(n, 3), read-only: ``poses()``."""
    loop_closures: tuple[tuple[int, int], ...]
    moved: dict[int, tuple[int, ...]]
    """A region id without stops -> where its stops went (``mapping.regions.holders``
    follows it to the regions that hold them now)."""


class TopologicalMap:
    """A topological map with credal region priors, built one observation at a time."""

    def __init__(
        self,
        labels: Sequence[str],
        prior_of: PriorSource,
        *,
        seed: int = 0,
        settings: FilterSettings | None = None,
        validator: LoopClosureValidator = measurement_in_data,
    ) -> None:
        self.labels = tuple(labels)
        self._filter = ParticleFilter(LabelPrior(self.labels, prior_of), settings, validator,
                                      seed)
        self._language: tuple[AnchoredEvidence, ...] = ()
        self._summaries: dict[int, _KeptSummary] = {}
        """Per region, its summary and what it was read from (``_summary``)."""

    # -- snapshots ---------------------------------------------------------------------
    def snapshot(self) -> bytes:
        """The whole state as JSON bytes (format in ``mapping.snapshot``), not pickle."""
        f = self._filter
        return snapshot.dumps(snapshot.FilterState(
            self.labels, f.settings, f.rng.bit_generator.state, f.standard_normals,
            list(f.frames), self._language, f.label_prior.answers(), f.particles,
            f.regions.state()))

    @classmethod
    def restore(
        cls,
        data: bytes,
        labels: Sequence[str],
        prior_of: PriorSource,
        settings: FilterSettings | None = None,
        validator: LoopClosureValidator = measurement_in_data,
    ) -> TopologicalMap:
        """The map ``snapshot`` saved. ``labels`` and ``settings`` (None: the snapshot's)
        must be the ones it was made with; ``snapshot.SnapshotError`` otherwise, or when
        the data is corrupt or of another version."""
        state = snapshot.loads(data)
        if state.labels != tuple(labels):
            raise snapshot.SnapshotError(f"snapshot is for labels {list(state.labels)}, "
                                         f"not {list(labels)}")
        if settings is not None and settings != state.settings:
            raise snapshot.SnapshotError(f"snapshot was made with {state.settings}, "
                                         f"not {settings}")
        restored = cls(state.labels, prior_of, settings=state.settings, validator=validator)
        f = restored._filter
        f.rng.bit_generator.state = state.rng_state
        f.standard_normals = state.standard_normals
        f.frames = state.frames
        f.particles = state.particles
        for sighting, bounds in state.prior.items():
            f.label_prior.remember(sighting, bounds)
        try:
            f.regions.restore(state.regions, [frame.odometry for frame in state.frames],
                              [frame.objects for frame in state.frames])
        except (KeyError, TypeError, ValueError, IndexError) as error:
            raise snapshot.SnapshotError(f"snapshot field regions: {type(error).__name__}: "
                                         f"{error}") from error
        restored._language = state.language
        restored._apply_language()
        return restored

    # -- language ----------------------------------------------------------------------
    def set_language_evidence(self, evidence: Sequence[LabelEvidence]) -> None:
        """Replace all language pseudo-counts of the map with ``evidence``.

        Region ids are those ``regions()`` reports now; each item is anchored to that
        region's nodes and counts for the region(s) holding them, then and after every
        later step (``mapping.language_anchoring``). ``MapInputError`` for an unknown
        region or label, and then nothing changes.
        """
        regions = self._filter.regions
        anchored = anchor(evidence, {r: regions.nodes(r) for r in regions.ids}, self.labels)
        self._language = anchored
        self._apply_language()

    def _apply_language(self) -> None:
        regions = self._filter.regions
        regions.set_language(language_counts(regions.region, self._language, len(self.labels)))

    @property
    def language_evidence(self) -> tuple[AnchoredEvidence, ...]:
        """The language evidence in force, anchored to nodes."""
        return self._language

    # -- input -------------------------------------------------------------------------
    def observe(
        self,
        odometry: Pose,
        objects: Objects,
        relative_measurements: Sequence[RelativeMeasurement] | None = None,
        image: str | bytes | None = None,
        timestamp: float | None = None,
    ) -> StepInfo:
        """Add a stop: the odometry reading (x, y, theta), the objects seen there (counts
        per concept, or one ``ObjectEvidence`` per detection: a doubtful one moves the
        region's label less than a sure one), measured poses relative to older stops,
        optionally the image."""
        index = self.node_count
        detections: tuple[ObjectEvidence, ...] | None = None
        if isinstance(objects, Mapping):
            counts = _checked_objects(objects)
        else:
            detections = _checked_detections(objects)
            counts = {}  # in the order detected: the frame record keeps the caller's order
            for detection in detections:
                counts[detection.label] = counts.get(detection.label, 0) + 1
        frame = Frame(
            index=index,
            timestamp=float(index if timestamp is None else timestamp),
            odometry=_checked_pose(odometry),
            objects=counts,
            relative=_checked_measurements(relative_measurements or (), index),
            image=image,
        )
        return self.observe_frame(frame, detections)

    def observe_frame(self, frame: Frame, detections: Sequence[ObjectEvidence] | None = None
                      ) -> StepInfo:
        """Add a stop given as a ``Frame``; ``detections`` as for ``ParticleFilter.step``."""
        info = self._filter.step(frame, detections)
        if self._language:
            self._apply_language()
        return info

    # -- queries -----------------------------------------------------------------------
    @property
    def node_count(self) -> int:
        return len(self._filter.frames)

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The observations so far, in order."""
        return tuple(self._filter.frames)

    @property
    def region_map(self) -> Regions:
        """The map's regions (``mapping.regions``): read them, never change them."""
        return self._filter.regions

    @property
    def particles(self) -> list[Particle]:
        return self._filter.particles

    @property
    def weights(self) -> np.ndarray:
        return self._filter.weights

    def regions(self) -> list[RegionSummary]:
        """Every region that has stops, by id."""
        ids = self._filter.regions.ids
        summaries = [self._summary(region) for region in ids]
        if len(self._summaries) > len(ids):
            self._summaries = {region: self._summaries[region] for region in ids}
        return summaries

    def region(self, region_id: int) -> RegionSummary:
        """The region ``region_id``; ``RegionGone`` when it has no stops any more,
        ``MapInputError`` when it never existed."""
        where = self._filter.regions.where(region_id)
        if where != (region_id,):
            raise RegionGone(region_id, where)
        return self._summary(region_id)

    def region_of_pose(self, pose_index: int) -> RegionSummary:
        """The region of node ``pose_index``."""
        self._check_pose(pose_index)
        return self._summary(self._filter.regions.region[pose_index])

    def region_changes(self, since: int = 0) -> list[RegionChange]:
        """The regions that lost stops at the observations after the first ``since``."""
        return [c for c in self._filter.regions.changes if c.observations > since]

    def _summary(self, region: int) -> RegionSummary:
        """The region's summary, read anew only when its stops, its contents or its
        language changed: a step changes a few regions, and the service reads every
        region's summary after each step (``api.service.published``)."""
        regions = self._filter.regions
        nodes, contents = tuple(regions.nodes(region)), regions.contents(region)
        language = regions.language(region)
        kept = self._summaries.get(region)
        if kept is not None and kept.contents is contents and kept.summary.nodes == nodes \
                and _same_language(kept.language, language):
            return kept.summary
        with self._filter.label_prior.reading():  # a read adds nothing to the map's state
            sighting = regions.sighting(region)
            summary = RegionSummary(region, nodes, dict(contents.largest),
                                    self._named(regions.label_distribution(region)),
                                    sighting.query(), self._named(regions.credal(region)),
                                    contents.informative)
        if self._filter.label_prior.knows(sighting):
            self._summaries[region] = _KeptSummary(summary, contents, language)
        return summary

    def summary(self) -> MapSummary:
        """``regions()``, ``poses()``, ``loop_closures()`` and where moved regions went, at
        once, as they are now."""
        moved = dict(self._filter.regions.moved)
        if self.node_count == 0:
            return MapSummary((), _frozen(np.zeros((0, 3))), (), moved)
        best = posterior.best_particle(self.particles, self.weights)
        return MapSummary(tuple(self.regions()), _frozen(np.array(best.poses())),
                          tuple((int(a), int(b)) for a, b in best.loop_closures), moved)

    def label_distribution(self, region_id: int) -> dict[str, float]:
        return self.region(region_id).label_distribution

    def dirichlet(self, region_id: int) -> dict[str, float]:
        """The region's Dirichlet parameters: its credal part plus its language part
        (``mapping.regions.Regions.dirichlet``); ``label_distribution`` is its mean."""
        region = self.region(region_id).id
        with self._filter.label_prior.reading():
            return self._named(self._filter.regions.dirichlet(region))

    def pose_label_distribution(self, pose_index: int) -> dict[str, float]:
        return self.region_of_pose(pose_index).label_distribution

    def _check_pose(self, pose_index: int) -> None:
        if not 0 <= pose_index < self.node_count:
            raise MapInputError(f"pose {pose_index} out of range: the map has "
                                f"{self.node_count}")

    def topology_mass(self) -> dict[tuple[int, ...], float]:
        return posterior.topology_mass(self.particles, self.weights)

    def map_topology(self) -> tuple[int, ...]:
        return posterior.map_topology(self.particles, self.weights)

    def poses(self) -> np.ndarray:
        """Pose estimates (x, y, theta) of the most probable particle."""
        if self.node_count == 0:
            return np.zeros((0, 3))
        return posterior.best_particle(self.particles, self.weights).poses()

    def loop_closures(self) -> list[tuple[int, int]]:
        if self.node_count == 0:
            return []
        return list(posterior.best_particle(self.particles, self.weights).loop_closures)

    def to_json(self) -> dict:
        """The map state as plain JSON types."""
        weights = self.weights
        result: dict = {"labels": list(self.labels), "nodes": [], "loop_closures": [],
                        "regions": [], "topologies": [], "moved_regions": {}}
        if self.node_count:
            particles = self.particles
            known = posterior.topologies(particles)
            best = posterior.best_particle(particles, weights, known)
            mass = posterior.topology_mass(particles, weights, known)
            regions = self._filter.regions
            summaries = self.regions()
            by_id = {r.id: r for r in summaries}
            result |= {
                "nodes": [
                    {"index": i, "pose": [float(v) for v in pose],
                     "label_distribution": by_id[regions.region[i]].label_distribution}
                    for i, pose in enumerate(best.poses())
                ],
                "loop_closures": [list(edge) for edge in best.loop_closures],
                "regions": [_region_json(r) for r in summaries],
                "topologies": [{"places": list(key), "probability": p}
                               for key, p in mass.items()],
                "moved_regions": {str(r): list(regions.where(r)) for r in sorted(regions.moved)},
            }
        result["effective_sample_size"] = float(1.0 / np.sum(weights**2))
        return result

    def render_png(self) -> bytes:
        from mapping.render import render_png

        return render_png(self.labels, self.poses(), self.loop_closures(), self.regions())

    def _named(self, distribution: np.ndarray) -> dict[str, float]:
        return {label: float(p) for label, p in zip(self.labels, distribution, strict=True)}


def _region_json(region: RegionSummary) -> dict[str, Any]:
    """``asdict(region)`` with lists for tuples, built directly: ``asdict`` deep-copies
    field by field, a tenth of a second for a 1,000-node map's regions."""
    evidence = region.evidence
    return {"id": region.id, "nodes": list(region.nodes), "objects": dict(region.objects),
            "label_distribution": dict(region.label_distribution),
            "evidence": dict(evidence) if isinstance(evidence, Mapping)
            else [asdict(item) for item in evidence],
            "credal": dict(region.credal), "views": region.views}


@dataclass(frozen=True)
class _KeptSummary:
    """A region's summary and the contents and language pseudo-counts it was read from
    (``Contents`` are immutable, so one that is the same object reads the same)."""

    summary: RegionSummary
    contents: Contents
    language: np.ndarray | None


def _same_language(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None
                                         and np.array_equal(a, b))


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array


def _checked_pose(pose: Sequence[float]) -> Pose:
    values = tuple(float(v) for v in pose)
    if len(values) != 3 or not all(np.isfinite(values)):
        raise MapInputError(f"odometry must be three finite numbers (x, y, theta), got {pose!r}")
    return values


def _checked_objects(objects: Mapping[str, int]) -> dict[str, int]:
    checked = {}
    for name, count in objects.items():
        if not isinstance(name, str) or int(count) != count or count < 0:
            raise MapInputError(f"object {name!r}: count must be a non-negative integer, "
                                f"got {count!r}")
        checked[name] = int(count)
    return checked


def _checked_detections(detections: Sequence[ObjectEvidence]) -> tuple[ObjectEvidence, ...]:
    for i, detection in enumerate(detections):
        if not isinstance(detection, ObjectEvidence) or not isinstance(detection.label, str):
            raise MapInputError(f"detection {i}: expected an ObjectEvidence, got {detection!r}")
        bounds = detection.likelihood
        if bounds is not None and not (
                len(bounds) == 2 and all(np.isfinite(bounds)) and 0 <= bounds[0] <= bounds[1]):
            raise MapInputError(f"detection {i} ({detection.label!r}): likelihood must be two "
                                f"finite numbers 0 <= lower <= upper, got {bounds!r}")
    return tuple(detections)


def _checked_measurements(
    measurements: Sequence[RelativeMeasurement], index: int
) -> tuple[RelativeMeasurement, ...]:
    for m in measurements:
        if not 0 <= m.target < index:
            raise MapInputError(f"relative measurement to frame {m.target}: only frames "
                                f"0..{index - 1} exist before frame {index}")
        if any(s <= 0 for s in m.sigmas):
            raise MapInputError(f"relative measurement to frame {m.target}: sigmas must be "
                                f"positive, got {m.sigmas}")
    return tuple(measurements)
