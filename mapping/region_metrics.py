"""How well a map's regions and places match the truth: the measures of the regions
benchmark, on top of ``mapping.metrics``.

Label accuracy overall and per true label (a flat distribution is ``unknown``, never
right), the adjusted Rand index and best-match Jaccard of the regions, same-place pair
precision and recall (as counts, so that tours pool), mass on the true and on the
reachable topology, and region counts. Each measure: docs/region-test-ground.md,
"Measures".
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from mapping import metrics
from mapping.errors import MapInputError
from mapping.frame import Frame, truths_of
from mapping.posterior import most_probable_label
from mapping.topological_map import TopologicalMap


def contingency(a: Sequence[Hashable], b: Sequence[Hashable]) -> np.ndarray:
    """Counts n_ij of items in class i of ``a`` and class j of ``b``."""
    if len(a) != len(b):
        raise MapInputError(f"partitions of {len(a)} and {len(b)} items")
    _, rows = np.unique(np.asarray(a), return_inverse=True)
    _, columns = np.unique(np.asarray(b), return_inverse=True)
    table = np.zeros((rows.max(initial=-1) + 1, columns.max(initial=-1) + 1), dtype=np.int64)
    np.add.at(table, (rows, columns), 1)
    return table


def adjusted_rand_index(a: Sequence[Hashable], b: Sequence[Hashable]) -> float:
    """Hubert and Arabie's adjusted Rand index of two partitions given as class per item.

    From the contingency table: index Σ C(n_ij, 2), expected index
    Σ C(a_i, 2) Σ C(b_j, 2) / C(n, 2), maximum (Σ C(a_i, 2) + Σ C(b_j, 2)) / 2. When
    maximum and expectation coincide (both partitions all one class, or both all
    singletons) the partitions are identical and the index is 1.
    """
    table = contingency(a, b)
    pairs = _pairs(table).sum()
    rows, columns = _pairs(table.sum(axis=1)).sum(), _pairs(table.sum(axis=0)).sum()
    total = _pairs(np.array(len(a)))
    expected = rows * columns / total if total else 0.0
    maximum = (rows + columns) / 2
    if maximum == expected:
        return 1.0
    return float((pairs - expected) / (maximum - expected))


def _pairs(counts: np.ndarray) -> np.ndarray:
    counts = np.asarray(counts, dtype=np.int64)
    return counts * (counts - 1) // 2


@dataclass(frozen=True)
class PairCounts:
    """Pairs of stops: joined by the map and at one true place, joined, at one place."""

    correct: int
    joined: int
    same_place: int

    @property
    def precision(self) -> float:
        """NaN when the map joins no pair."""
        return self.correct / self.joined if self.joined else float("nan")

    @property
    def recall(self) -> float:
        """NaN when no two stops share a place."""
        return self.correct / self.same_place if self.same_place else float("nan")

    def __add__(self, other: PairCounts) -> PairCounts:
        return PairCounts(self.correct + other.correct, self.joined + other.joined,
                          self.same_place + other.same_place)


def same_place_pairs(topology: Sequence[Hashable], truth: Sequence[Hashable]) -> PairCounts:
    """Pair counts of a predicted place per stop against the true place per stop."""
    table = contingency(topology, truth)
    return PairCounts(int(_pairs(table).sum()), int(_pairs(table.sum(axis=1)).sum()),
                      int(_pairs(table.sum(axis=0)).sum()))


def accuracy_by_label(predicted: Sequence[str], actual: Sequence[str]
                      ) -> dict[str, tuple[int, int]]:
    """Per true label: (stops labelled right, stops)."""
    counts: dict[str, tuple[int, int]] = {}
    for p, a in zip(predicted, actual, strict=True):
        right, total = counts.get(a, (0, 0))
        counts[a] = (right + (p == a), total + 1)
    return counts


def reachable_topology(frames: Sequence[Frame]) -> tuple[int, ...]:
    """The partition the frames' true measurements (those between stops of one true
    place) induce, canonical as ``mapping.metrics.true_topology``: entry i is the
    smallest stop of stop i's class."""
    place = [t.place for t in truths_of(frames)]
    edges = np.array([(m.target, f.index) for f in frames for m in f.relative
                      if place[m.target] == place[f.index]], dtype=np.int64).reshape(-1, 2)
    n = len(frames)
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, component = connected_components(graph, directed=False)
    smallest = np.full(component.max(initial=-1) + 1, n)
    np.minimum.at(smallest, component, np.arange(n))
    return tuple(int(v) for v in smallest[component])


@dataclass(frozen=True)
class RegionScore:
    label_accuracy: float
    by_label: dict[str, tuple[int, int]]
    adjusted_rand: float
    jaccard: float
    pairs: PairCounts
    mass_on_true_topology: float
    mass_on_reachable_topology: float
    regions_predicted: int
    regions_true: int


def score_regions(topological_map: TopologicalMap, frames: Sequence[Frame]) -> RegionScore:
    """Every measure of the module docstring for a map built from ``frames``."""
    truths = truths_of(frames)
    predicted = [most_probable_label(topological_map.pose_label_distribution(i))
                 for i in range(len(frames))]
    actual = [t.label for t in truths]
    regions = topological_map.regions()
    region_of = np.empty(len(frames), dtype=np.int64)
    for region in regions:
        region_of[list(region.nodes)] = region.id
    true_regions = [t.region for t in truths]
    true_topology = metrics.true_topology(frames)
    mass = topological_map.topology_mass()
    return RegionScore(
        label_accuracy=metrics.label_accuracy(predicted, actual),
        by_label=accuracy_by_label(predicted, actual),
        adjusted_rand=adjusted_rand_index(region_of.tolist(), true_regions),
        jaccard=metrics.region_jaccard([r.nodes for r in regions], true_regions),
        pairs=same_place_pairs(topological_map.map_topology(), true_topology),
        mass_on_true_topology=mass.get(true_topology, 0.0),
        mass_on_reachable_topology=mass.get(reachable_topology(frames), 0.0),
        regions_predicted=len(regions),
        regions_true=len(set(true_regions)),
    )


