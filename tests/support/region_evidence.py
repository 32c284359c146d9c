"""The evidence model's reading of a region's stops, written out from docs/design.md §5.7
as the oracle of the service tests: per concept the largest count one stop saw, sure when
its presence likelihood (``mapping.evidence.presence_likelihood``, itself checked against
its integral) reaches the sure level, else soft at its quantised level."""

from __future__ import annotations

from collections.abc import Sequence

from credal.objects import ObjectEvidence
from mapping.evidence import EvidenceSettings, presence_likelihood, quantised


def robust_evidence(stops: Sequence[dict[str, int]]) -> list[ObjectEvidence]:
    """The region's contents as its credal prior classifies them, from sure counts."""
    settings = EvidenceSettings()
    informative = [stop for stop in stops if any(stop.values())]
    evidence = []
    for name in sorted({name for stop in informative for name, n in stop.items() if n}):
        seen = sum(1 for stop in informative if stop.get(name, 0))
        level = quantised(presence_likelihood(seen, len(informative), settings.spurious_rate),
                          settings)
        count = max(stop.get(name, 0) for stop in informative)
        evidence += [ObjectEvidence(name, None if level is None else (level, level))] * count
    return evidence
