"""Label evidence: Dirichlet pseudo-counts that language adds to a region's label.

``LabelEvidence`` itself is the map's (``mapping.language_anchoring``): the map says what
evidence it takes, and this package, which reads the map, makes it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from mapping.language_anchoring import LabelEvidence


def spread(
    label: str, region_ids: Sequence[int], posterior: np.ndarray, weight: float
) -> list[LabelEvidence]:
    """``weight`` counts of ``label`` shared among regions by a grounding posterior."""
    return [LabelEvidence(rid, label, float(weight * p))
            for rid, p in zip(region_ids, posterior, strict=True) if p > 0.0]


def combined(items: Iterable[LabelEvidence]) -> list[LabelEvidence]:
    """One entry per (region, label), weights summed, sorted by region then label."""
    totals: dict[tuple[int, str], float] = {}
    for item in items:
        key = (item.region_id, item.label)
        totals[key] = totals.get(key, 0.0) + item.weight
    return [LabelEvidence(rid, label, weight) for (rid, label), weight in sorted(totals.items())]
