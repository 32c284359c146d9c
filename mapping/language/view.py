"""The region view: all the language model needs to know about a map.

A ``MapView`` gives each region an id, a position (the centroid of its places), a label
distribution, the pseudo-counts it is worth (``strength``, by default the IDM
strength of a vague credal prior) and how many views of the place it pools (``views``:
the stops that saw something), plus where the robot is; ``view_of_map`` makes one
for ``mapping.TopologicalMap`` from its regions' object evidence, ``fuse`` adds language
evidence to it (docs/design.md §7).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mapping.dirichlet import DEFAULT_STRENGTH
from mapping.language.errors import ViewError

if TYPE_CHECKING:
    from mapping.language_anchoring import LabelEvidence
    from mapping.topological_map import TopologicalMap

Position = tuple[float, float]
Pose = tuple[float, float, float]


@dataclass(frozen=True)
class RegionView:
    """One region as language sees it."""

    id: int
    position: Position
    label_distribution: Mapping[str, float]
    strength: float = DEFAULT_STRENGTH
    heading: float | None = None
    """An orientation of the region (``view_of_map``: the circular mean of its nodes'
    headings), so that poses kept relative to the region turn when a loop closure turns
    it; None when unknown (poses then only move with it)."""
    views: int = 0
    """How many views of the place its label distribution pools (``view_of_map``: its
    stops that saw something); a description is one more (docs/design.md §7.5)."""


@dataclass(frozen=True)
class MapView:
    """Regions, the robot's pose (x, y, heading) and the id of the region it is in.

    Construction validates everything, so a model method holding a ``MapView`` can
    compute before it changes any state and fail on nothing but the sentence itself.
    """

    regions: tuple[RegionView, ...]
    pose: Pose
    current_region: int
    _index: dict[int, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "regions", tuple(self.regions))
        ids = [region.id for region in self.regions]
        if len(set(ids)) != len(ids):
            raise ViewError(f"region ids must be distinct, got {ids}")
        if self.current_region not in ids:
            raise ViewError(f"current region {self.current_region} is not one of {ids}")
        if len(self.pose) != 3 or not all(math.isfinite(v) for v in self.pose):
            raise ViewError(f"pose must be three finite numbers (x, y, heading), "
                            f"got {self.pose!r}")
        for region in self.regions:
            _check_region(region)
        object.__setattr__(self, "_index", {rid: i for i, rid in enumerate(ids)})

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(region.id for region in self.regions)

    def index_of(self, region_id: int) -> int:
        return self._index[region_id]

    def has(self, region_id: int) -> bool:
        return region_id in self._index

    def positions(self) -> np.ndarray:
        """(n, 2) region positions in view order."""
        return np.array([region.position for region in self.regions], dtype=float).reshape(-1, 2)

    def distributions(self, labels: Sequence[str]) -> np.ndarray:
        """(n, K) label distributions over ``labels``, each row normalised."""
        rows = np.array([[region.label_distribution.get(label, 0.0) for label in labels]
                         for region in self.regions], dtype=float).reshape(-1, len(labels))
        return rows / rows.sum(axis=1, keepdims=True)

    def strengths(self) -> np.ndarray:
        return np.array([region.strength for region in self.regions], dtype=float)

    def views(self) -> np.ndarray:
        return np.array([region.views for region in self.regions], dtype=float)

    def check_labels(self, labels: Sequence[str]) -> None:
        """Every region's distribution must be over ``labels`` with some mass on them."""
        known = set(labels)
        for region in self.regions:
            unknown = sorted(set(region.label_distribution) - known)
            if unknown:
                raise ViewError(f"region {region.id}: labels {unknown} are not among "
                                f"{list(labels)}")


def _check_region(region: RegionView) -> None:
    if len(region.position) != 2 or not all(math.isfinite(v) for v in region.position):
        raise ViewError(f"region {region.id}: position must be two finite numbers, "
                        f"got {region.position!r}")
    values = list(region.label_distribution.values())
    if not values or any(not math.isfinite(p) or p < 0 for p in values) or sum(values) <= 0:
        raise ViewError(f"region {region.id}: label distribution must be non-negative, "
                        f"finite and not all zero, got {dict(region.label_distribution)}")
    if region.heading is not None and not math.isfinite(region.heading):
        raise ViewError(f"region {region.id}: heading must be finite, got {region.heading}")
    if not (math.isfinite(region.strength) and region.strength > 0):
        raise ViewError(f"region {region.id}: strength must be positive, "
                        f"got {region.strength}")
    if isinstance(region.views, bool) or not isinstance(region.views, int) or region.views < 0:
        raise ViewError(f"region {region.id}: views must be a non-negative whole number, "
                        f"got {region.views!r}")


def fuse(
    view: MapView, labels: Sequence[str], evidence: Iterable[LabelEvidence]
) -> dict[int, dict[str, float]]:
    """Label distributions with language evidence added as Dirichlet pseudo-counts.

    α_{r,k} = strength_r · p_{r,k} + Σ (weights of evidence for region r, label k); the
    result is the Dirichlet mean α / Σα per region.
    """
    view.check_labels(labels)
    alpha = view.strengths()[:, None] * view.distributions(labels)
    column = {label: k for k, label in enumerate(labels)}
    for item in evidence:
        if not view.has(item.region_id) or item.label not in column:
            raise ViewError(f"evidence {item} names a region or label not in the view")
        alpha[view.index_of(item.region_id), column[item.label]] += item.weight
    means = alpha / alpha.sum(axis=1, keepdims=True)
    return {rid: dict(zip(labels, map(float, row), strict=True))
            for rid, row in zip(view.ids, means, strict=True)}


def view_of_map(topological_map: TopologicalMap) -> MapView:
    """The view of a ``TopologicalMap``'s regions.

    A region's position is the mean of its nodes' estimated positions, its heading their
    circular mean heading; its label distribution and strength are those of the credal part
    of its Dirichlet (its objects, without language: the evidence descriptions are weighed
    against), its views the stops that saw something; the robot is at the last node, in that
    node's region.
    """
    poses = topological_map.poses()
    if len(poses) == 0:
        raise ViewError("the map has no nodes yet: there is no region to talk about")
    last = len(poses) - 1
    regions, current = [], None
    for summary in topological_map.regions():
        nodes = poses[list(summary.nodes)]
        centroid = nodes[:, :2].mean(axis=0)
        heading = math.atan2(float(np.sin(nodes[:, 2]).mean()), float(np.cos(nodes[:, 2]).mean()))
        strength = sum(summary.credal.values())
        distribution = {label: count / strength for label, count in summary.credal.items()}
        regions.append(RegionView(summary.id, (float(centroid[0]), float(centroid[1])),
                                  distribution, strength, heading, summary.views))
        if last in summary.nodes:
            current = summary.id
    if current is None:
        raise ViewError(f"no region holds the last node {last}")
    x, y, theta = poses[last]
    return MapView(tuple(regions), (float(x), float(y), float(theta)), current)
