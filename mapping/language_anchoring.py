"""Language evidence anchored to nodes, so that it survives region merges and revisions.

Each ``LabelEvidence`` item is anchored to the nodes of its region when it is given
(``anchor``); its ``weight`` pseudo-counts go to the regions holding those nodes now, in
proportion to how many each holds (``language_counts``), so a merge of two regions adds
their language parts, and a revision that moves a node moves its share. Why:
docs/design.md §7.7.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mapping.errors import MapInputError


@dataclass(frozen=True)
class LabelEvidence:
    """``weight`` pseudo-counts for ``label`` in region ``region_id`` (what the language
    package, ``mapping.language``, makes from what people say)."""

    region_id: int
    label: str
    weight: float


@dataclass(frozen=True)
class AnchoredEvidence:
    """``weight`` pseudo-counts of label number ``label`` for the region of ``nodes``."""

    nodes: tuple[int, ...]
    label: int
    weight: float


def anchor(
    evidence: Sequence[LabelEvidence],
    region_nodes: Mapping[int, Sequence[int]],
    labels: Sequence[str],
) -> tuple[AnchoredEvidence, ...]:
    """Anchor every item to the nodes of its region; ValueError naming the first bad item.

    ``region_nodes`` maps the region ids the caller can name to their nodes.
    """
    column = {label: k for k, label in enumerate(labels)}
    anchored = []
    for position, item in enumerate(evidence):
        where = f"language evidence item {position} ({item})"
        if item.region_id not in region_nodes:
            raise MapInputError(f"{where}: no region {item.region_id}; regions are "
                                f"{sorted(region_nodes)}")
        if item.label not in column:
            raise MapInputError(f"{where}: label {item.label!r} is not one of {list(labels)}")
        if not (math.isfinite(item.weight) and item.weight >= 0.0):
            raise MapInputError(f"{where}: weight must be finite and non-negative, "
                                f"got {item.weight}")
        anchored.append(AnchoredEvidence(tuple(sorted(region_nodes[item.region_id])),
                                         column[item.label], float(item.weight)))
    return tuple(anchored)


def language_counts(
    node_region: Sequence[int], evidence: Sequence[AnchoredEvidence], label_count: int
) -> dict[int, np.ndarray]:
    """Language pseudo-counts per region id, given each node's region (regions without
    any: absent)."""
    counts: dict[int, np.ndarray] = {}
    for item in evidence:
        share = item.weight / len(item.nodes)
        for node in item.nodes:
            region_id = node_region[node]
            counts.setdefault(region_id, np.zeros(label_count))[item.label] += share
    return counts
