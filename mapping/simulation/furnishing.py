"""What the places of a simulated building contain: a furnishing table, given as data.

A table maps each kind of place (its true label) to a ``Furnishing``: for every object
concept, the probabilities of 0, 1, 2, ... instances, drawn independently; generators
read it only through ``furnish``. Doors are no furniture (``floorplan`` puts them).
``DEFAULT_FURNISHING`` furnishes each kind as the bundled ontology defines it
(docs/region-test-ground.md, "Furnishing").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mapping.errors import MapInputError

CountDistribution = tuple[float, ...]
"""P(0 instances), P(1), P(2), ...: non-negative, summing to one."""


@dataclass(frozen=True)
class Furnishing:
    """How one kind of place is furnished.

    ``at_least``/``at_most`` bound the number of instances a place gets (draws are
    repeated until the lower bound holds; a random subset is kept above the upper one):
    a corridor stop shows one or two things, not none and not five.
    """

    counts: Mapping[str, CountDistribution]
    at_least: int = 0
    at_most: int | None = None

    def __post_init__(self) -> None:
        for concept, distribution in self.counts.items():
            if (not distribution or any(p < 0 for p in distribution)
                    or not np.isclose(sum(distribution), 1.0)):
                raise MapInputError(f"furnishing of {concept}: count probabilities must be "
                                    f"non-negative and sum to 1, got {distribution}")
        if self.at_most is not None and self.at_most < self.at_least:
            raise MapInputError(f"at_most {self.at_most} is below at_least {self.at_least}")
        if self.at_least > sum(len(d) - 1 for d in self.counts.values()):
            raise MapInputError(f"at_least {self.at_least} instances can never be drawn")


FurnishingTable = Mapping[str, Furnishing]

DEFAULT_FURNISHING: FurnishingTable = {
    # offices: chairs, a table, monitors, a cabinet, sometimes a printer or a whiteboard
    "Office": Furnishing({
        "Chair": (0.0, 0.4, 0.4, 0.2),
        "Table": (0.0, 0.75, 0.25),
        "Monitor": (0.0, 0.6, 0.4),
        "Cabinet": (0.0, 0.85, 0.15),
        "Printer": (0.7, 0.3),
        "Board": (0.9, 0.1),
    }),
    # classrooms: rows of chairs and tables and a board
    "Classroom": Furnishing({
        "Chair": (0.0, 0.05, 0.15, 0.3, 0.3, 0.2),
        "Table": (0.0, 0.35, 0.4, 0.25),
        "Board": (0.0, 0.85, 0.15),
    }),
    # a corridor stop: one or two of signs, extinguishers, switchboxes (doors come from
    # the rooms opening there)
    "Hallway": Furnishing({
        "Sign": (0.5, 0.5),
        "Extinguisher": (0.7, 0.3),
        "Switchbox": (0.7, 0.3),
    }, at_least=1, at_most=2),
}


def concepts_of(table: FurnishingTable) -> tuple[str, ...]:
    """Every object concept the table can put somewhere, and the door, sorted."""
    return tuple(sorted({c for f in table.values() for c in f.counts} | {"Door"}))


def furnish(furnishing: Furnishing, rng: np.random.Generator) -> dict[str, int]:
    """One draw of a place's contents (counts per concept, zeros left out)."""
    while True:
        counts = {concept: int(rng.choice(len(distribution), p=distribution))
                  for concept, distribution in furnishing.counts.items()}
        if sum(counts.values()) >= furnishing.at_least:
            break
    if furnishing.at_most is not None:
        counts = keep_at_most(counts, furnishing.at_most, rng)
    return {concept: n for concept, n in counts.items() if n > 0}


def keep_at_most(counts: Mapping[str, int], limit: int, rng: np.random.Generator
                 ) -> dict[str, int]:
    """A random subset of ``limit`` instances when there are more."""
    instances = [concept for concept, n in counts.items() for _ in range(n)]
    if len(instances) <= limit:
        return dict(counts)
    kept: dict[str, int] = {}
    for i in rng.choice(len(instances), size=limit, replace=False):
        kept[instances[i]] = kept.get(instances[i], 0) + 1
    return kept
