"""What one stop saw: its ``Sighting``, the single name the map gives it.

A sighting is a multiset of instances, each an object concept with the likelihood bounds
of its detection (None for a sure one, as ``credal.objects.ObjectEvidence`` has it). It
comes from counts per concept (every instance sure) or from detection records, is
hashable (the prior cache and the evidence model key on it), and knows what to ask the
prior source: counts when every instance is sure, so a counts-only map asks the
classifier exactly what sure detections ask, else one ``ObjectEvidence`` per instance.
A region's contents are a sighting too (``mapping.evidence``): the robust union of its
stops' sightings, doubtful concepts soft.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

from credal.objects import ObjectEvidence

Likelihood = tuple[float, float]
Instance = tuple[str, Likelihood | None]
"""One detected object: its concept and its likelihood bounds (None: sure)."""
Objects = Mapping[str, int] | Sequence[ObjectEvidence]
"""A sighting as callers give it: counts per concept, or one detection record each."""


@dataclass(frozen=True)
class Sighting:
    """The instances one stop (or one region) saw, in canonical order: by concept, sure
    instances first, then by likelihood."""

    instances: tuple[Instance, ...] = ()

    def __post_init__(self) -> None:
        ordered = tuple(sorted(self.instances, key=_order))
        if ordered != self.instances:
            object.__setattr__(self, "instances", ordered)

    @classmethod
    def of(cls, objects: Objects) -> Sighting:
        """From counts (zero counts left out) or from detection records."""
        if isinstance(objects, Mapping):
            return cls.of_counts(objects)
        return cls(tuple((d.label, None if d.likelihood is None else
                          (float(d.likelihood[0]), float(d.likelihood[1])))
                         for d in objects))

    @classmethod
    def of_counts(cls, counts: Mapping[str, int]) -> Sighting:
        return cls(tuple((name, None) for name, count in counts.items()
                         for _ in range(int(count))))

    @cached_property
    def counts(self) -> dict[str, int]:
        """Instances per concept."""
        counts: dict[str, int] = {}
        for name, _ in self.instances:
            counts[name] = counts.get(name, 0) + 1
        return counts

    @property
    def concepts(self) -> Iterable[str]:
        return self.counts.keys()

    @property
    def is_sure(self) -> bool:
        return all(likelihood is None for _, likelihood in self.instances)

    def __bool__(self) -> bool:
        return bool(self.instances)

    def query(self) -> Objects:
        """What to ask the prior source (module docstring)."""
        if self.is_sure:
            return dict(self.counts)
        return [ObjectEvidence(name, likelihood) for name, likelihood in self.instances]


def _order(instance: Instance) -> tuple[str, bool, Likelihood]:
    name, likelihood = instance
    return (name, likelihood is not None, likelihood or (0.0, 0.0))
