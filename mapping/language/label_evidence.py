"""Label evidence: Dirichlet pseudo-counts that language adds to a region's label.

Each labelled referent is one report by the speaker who named it. Its weight
(``DESCRIPTION_WEIGHT`` pseudo-counts) goes to the regions the grounding posterior points
at, each region's share scaled by how likely the report is informed there
(``mapping.language.reliability``) and divided by 1 + the views of the place the region's
distribution pools (the report is one more view, pooled with equal weights as the stops
are): a report the region's objects contradict, one by a speaker whose other reports the map
contradicts, or one against several stops' objects, counts for little. ``LabelEvidence``
itself is the map's (``mapping.language_anchoring``): the map says what evidence it takes,
and this package, which reads the map, makes it. Why: docs/design.md §7.5.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from mapping.language.reliability import ReliabilityPrior, informed_share, posterior_means
from mapping.language_anchoring import LabelEvidence


@dataclass(frozen=True)
class Report:
    """A speaker said a referent, grounded with ``posterior`` over the view's regions,
    has ``label``."""

    speaker: str
    label: str
    posterior: np.ndarray


@dataclass(frozen=True)
class SpeakerReliability:
    """E[ρ] of a speaker given all their reports, and how many there are."""

    speaker: str
    reliability: float
    reports: int


def weigh(
    reports: Sequence[Report], region_ids: Sequence[int], labels: Sequence[str],
    distributions: np.ndarray, views: np.ndarray, prior: ReliabilityPrior, weight: float,
) -> tuple[list[LabelEvidence], dict[str, SpeakerReliability]]:
    """The evidence of ``reports`` against the regions' own label ``distributions``
    (n, K), pooling ``views`` (n) views each, and each speaker's reliability."""
    column = {label: k for k, label in enumerate(labels)}
    by_speaker: dict[str, list[Report]] = {}
    for report in reports:
        by_speaker.setdefault(report.speaker, []).append(report)
    items: list[LabelEvidence] = []
    speakers = {}
    for speaker, said in by_speaker.items():
        agreement = [distributions[:, column[r.label]] for r in said]
        overall, others = posterior_means(
            [float(r.posterior @ a) for r, a in zip(said, agreement, strict=True)],
            len(labels), prior)
        speakers[speaker] = SpeakerReliability(speaker, overall, len(said))
        for report, a, reliability in zip(said, agreement, others, strict=True):
            shares = (report.posterior * informed_share(float(reliability), a, len(labels))
                      / (1.0 + views))
            items += spread(report.label, region_ids, shares, weight)
    return combined(items), speakers


def spread(
    label: str, region_ids: Sequence[int], shares: np.ndarray, weight: float
) -> list[LabelEvidence]:
    """``weight`` counts of ``label`` shared among regions in proportion to ``shares``."""
    return [LabelEvidence(rid, label, float(weight * p))
            for rid, p in zip(region_ids, shares, strict=True) if p > 0.0]


def combined(items: Iterable[LabelEvidence]) -> list[LabelEvidence]:
    """One entry per (region, label), weights summed, sorted by region then label."""
    totals: dict[tuple[int, str], float] = {}
    for item in items:
        key = (item.region_id, item.label)
        totals[key] = totals.get(key, 0.0) + item.weight
    return [LabelEvidence(rid, label, weight) for (rid, label), weight in sorted(totals.items())]
