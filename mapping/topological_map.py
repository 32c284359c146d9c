"""``TopologicalMap``: the facade the REST service and the CLI use.

Feed it one observation per stop (``observe``), ask it about regions and poses. All
randomness comes from the constructor's ``seed``, so replaying the same observations in
the same order rebuilds the same state (the service stores observations, not particles).
``snapshot``/``restore`` save and load that state (``mapping.snapshot``, JSON), so a
replay can start from a snapshot instead; ``set_language_evidence`` adds what the
language model says about regions (``mapping.language_anchoring``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from credal.objects import ObjectEvidence
from mapping import posterior, snapshot
from mapping.closure_validation import LoopClosureValidator, measurement_in_data
from mapping.errors import MapInputError
from mapping.filter import FilterSettings, ParticleFilter, StepInfo
from mapping.frame import Frame, Pose, RelativeMeasurement
from mapping.label_prior import (
    LabelPrior,
    Objects,
    PriorSource,
    counts_of,
    query_of,
    sightings_of,
)
from mapping.language_anchoring import AnchoredEvidence, LabelEvidence, anchor, apply_language
from mapping.particle import Particle, distinct_states


@dataclass(frozen=True)
class RegionSummary:
    """A region of the most probable map, with its label distribution over all particles."""

    id: int
    nodes: tuple[int, ...]
    objects: dict[str, int]
    label_distribution: dict[str, float]
    evidence: Objects
    """The region's objects as its credal prior was asked about them: counts when every
    detection was sure, else one ``ObjectEvidence`` per instance with its likelihood."""
    credal: dict[str, float]
    """The credal part of the region's Dirichlet in the most probable map: what its
    objects say, without language (what language weighs its descriptions against)."""

    @property
    def label(self) -> str:
        return max(self.label_distribution, key=self.label_distribution.__getitem__)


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

    # -- snapshots ---------------------------------------------------------------------
    def snapshot(self) -> bytes:
        """The whole state as JSON bytes (format in ``mapping.snapshot``), not pickle."""
        f = self._filter
        return snapshot.dumps(snapshot.FilterState(
            self.labels, f.settings, f.rng.bit_generator.state, f.standard_normals,
            list(f.frames), self._language, f.label_prior.answers(), f.particles))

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
        for key, (bounds, alpha) in state.prior.items():
            f.label_prior.remember(key, bounds, alpha)
        restored._language = state.language
        return restored

    # -- language ----------------------------------------------------------------------
    def set_language_evidence(self, evidence: Sequence[LabelEvidence]) -> None:
        """Replace all language pseudo-counts of the map with ``evidence``.

        Region ids are those ``regions()`` reports now; each item is anchored to that
        region's nodes and, in every particle, counts for the region(s) holding them
        (``mapping.language_anchoring``). ValueError for an unknown region or label, and
        then nothing changes.
        """
        region_nodes = {summary.id: summary.nodes for summary in self.regions()}
        anchored = anchor(evidence, region_nodes, self.labels)
        for state in distinct_states(self.particles):
            apply_language(state, anchored, len(self.labels))
        self._language = anchored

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
            counts = counts_of(sightings_of(detections))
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
        return self._filter.step(frame, detections)

    # -- queries -----------------------------------------------------------------------
    @property
    def node_count(self) -> int:
        return len(self._filter.frames)

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The observations so far, in order."""
        return tuple(self._filter.frames)

    @property
    def particles(self) -> list[Particle]:
        return self._filter.particles

    @property
    def weights(self) -> np.ndarray:
        return self._filter.weights

    def regions(self) -> list[RegionSummary]:
        if self.node_count == 0:
            return []
        return self._regions(self._posterior())

    def _posterior(self) -> _Posterior:
        """What the whole-map queries share, computed once per query."""
        particles, weights = self.particles, self.weights
        known = posterior.topologies(particles)
        return _Posterior(weights, known, posterior.best_particle(particles, weights, known),
                          posterior.node_label_distributions(particles, weights))

    def _regions(self, summary: _Posterior) -> list[RegionSummary]:
        return [
            RegionSummary(region.id, tuple(region.nodes), dict(region.objects),
                          self._named(np.mean(summary.node_labels[region.nodes], axis=0)),
                          query_of({name: instances for name, instances
                                    in region.sightings.items() if instances}),
                          self._named(region.alpha))
            for region in sorted(summary.best.regions.values(), key=lambda r: r.id)
        ]

    def label_distribution(self, region_id: int) -> dict[str, float]:
        for summary in self.regions():
            if summary.id == region_id:
                return summary.label_distribution
        raise KeyError(f"no region {region_id}; regions are "
                       f"{[r.id for r in self.regions()]}")

    def pose_label_distribution(self, pose_index: int) -> dict[str, float]:
        if not 0 <= pose_index < self.node_count:
            raise IndexError(f"pose {pose_index} out of range: the map has {self.node_count}")
        return self._named(posterior.pose_label_distribution(
            self.particles, self.weights, pose_index))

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
                        "regions": [], "topologies": []}
        if self.node_count:
            summary = self._posterior()
            mass = posterior.topology_mass(self.particles, weights, summary.known)
            result |= {
                "nodes": [
                    {"index": i, "pose": [float(v) for v in pose],
                     "label_distribution": self._named(summary.node_labels[i])}
                    for i, pose in enumerate(summary.best.poses())
                ],
                "loop_closures": [list(edge) for edge in summary.best.loop_closures],
                "regions": [asdict(r) | {"nodes": list(r.nodes)}
                            for r in self._regions(summary)],
                "topologies": [{"places": list(key), "probability": p}
                               for key, p in mass.items()],
            }
        result["effective_sample_size"] = float(1.0 / np.sum(weights**2))
        return result

    def render_png(self) -> bytes:
        from mapping.render import render_png

        return render_png(self.labels, self.poses(), self.loop_closures(), self.regions())

    def _named(self, distribution: np.ndarray) -> dict[str, float]:
        return {label: float(p) for label, p in zip(self.labels, distribution, strict=True)}


@dataclass(frozen=True)
class _Posterior:
    weights: np.ndarray
    known: list[tuple[int, ...]]
    best: Particle
    node_labels: np.ndarray
    """(n, K) P(label | node)."""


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
