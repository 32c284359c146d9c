"""How good a map is against ground truth, and a scored run of a tour.

Mass on the true topology, topological accuracy (stops whose place in the most probable
topology is exactly their true place), region Jaccard (per true region the best match,
weighted by its size), label accuracy and ATE (RMS position error after the best rigid
alignment). ``score_tour`` runs a map over the frames and measures all of these; with
``semantic=False`` it is the baseline without semantic proposals.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from mapping.filter import FilterSettings
from mapping.frame import Frame, truths_of
from mapping.label_prior import PriorSource
from mapping.posterior import most_probable_label
from mapping.topological_map import TopologicalMap


def true_topology(frames: Sequence[Frame]) -> tuple[int, ...]:
    """The true partition, in ``Particle.topology``'s canonical form."""
    first: dict[int, int] = {}
    return tuple(first.setdefault(t.place, f.index)
                 for f, t in zip(frames, truths_of(frames), strict=True))


def topological_accuracy(topology: Sequence[int], truth: Sequence[int]) -> float:
    predicted, actual = _classes(topology), _classes(truth)
    return float(np.mean([predicted[p] == actual[t] for p, t in zip(topology, truth,
                                                                   strict=True)]))


def region_jaccard(regions: Sequence[Sequence[int]], true_regions: Sequence[int]) -> float:
    """``regions``: the map's regions as node lists; ``true_regions``: region per node."""
    truth: dict[int, set[int]] = {}
    for node, region in enumerate(true_regions):
        truth.setdefault(region, set()).add(node)
    found = [set(r) for r in regions]
    total = 0.0
    for members in truth.values():
        best = max(len(members & r) / len(members | r) for r in found)
        total += best * len(members)
    return total / len(true_regions)


def label_accuracy(predicted: Sequence[str], actual: Sequence[str]) -> float:
    return float(np.mean([p == a for p, a in zip(predicted, actual, strict=True)]))


def absolute_trajectory_error(estimated: np.ndarray, actual: np.ndarray) -> float:
    """RMS position error after the best rigid 2-D alignment (Kabsch, no scale)."""
    a, b = estimated[:, :2], actual[:, :2]
    mean_a, mean_b = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((a - mean_a).T @ (b - mean_b))
    d = np.sign(np.linalg.det(u @ vt))
    rotation = (u @ np.diag([1.0, d]) @ vt).T
    aligned = (a - mean_a) @ rotation.T + mean_b
    return float(np.sqrt(np.mean(np.sum((aligned - b) ** 2, axis=1))))


@dataclass(frozen=True)
class TourScore:
    mass_on_true_topology: float
    topological_accuracy: float
    region_jaccard: float
    label_accuracy: float
    ate: float
    odometry_ate: float
    seconds_per_step: float


def score_tour(
    frames: Sequence[Frame], labels: Sequence[str], prior_of: PriorSource,
    settings: FilterSettings | None = None, seed: int = 0, semantic: bool = True,
) -> TourScore:
    settings = settings or FilterSettings()
    if not semantic:
        settings = replace(settings, semantic_proposals=0)
    topological_map = TopologicalMap(labels, prior_of, seed=seed, settings=settings)
    start = time.perf_counter()
    for frame in frames:
        topological_map.observe_frame(frame)
    elapsed = (time.perf_counter() - start) / len(frames)
    return score_map(topological_map, frames, elapsed)


def score_map(
    topological_map: TopologicalMap, frames: Sequence[Frame], seconds_per_step: float = 0.0
) -> TourScore:
    truth = true_topology(frames)
    truths = truths_of(frames)
    true_poses = np.array([t.pose for t in truths])
    predicted_labels = [most_probable_label(topological_map.pose_label_distribution(i))
                        for i in range(len(frames))]
    return TourScore(
        mass_on_true_topology=topological_map.topology_mass().get(truth, 0.0),
        topological_accuracy=topological_accuracy(topological_map.map_topology(), truth),
        region_jaccard=region_jaccard([r.nodes for r in topological_map.regions()],
                                      [t.region for t in truths]),
        label_accuracy=label_accuracy(predicted_labels, [t.label for t in truths]),
        ate=absolute_trajectory_error(topological_map.poses(), true_poses),
        odometry_ate=absolute_trajectory_error(np.array([f.odometry for f in frames]),
                                               true_poses),
        seconds_per_step=seconds_per_step,
    )


def _classes(topology: Sequence[int]) -> dict[int, frozenset[int]]:
    members: dict[int, set[int]] = {}
    for node, root in enumerate(topology):
        members.setdefault(root, set()).add(node)
    return {root: frozenset(m) for root, m in members.items()}

