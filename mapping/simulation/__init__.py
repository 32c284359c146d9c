"""Seeded tours of buildings unlike the ring of ``mapping.simulator``, with ground truth.

Each family (``families``) draws a floor plan per seed (``floorplan``), furnishes it from
a table given as data (``furnishing``) and walks it with a sensing model (``sensing``).
``simulate`` gives a ``mapping.simulator.Tour``; ``python -m mapping.simulation FAMILY
SEED FOLDER`` writes one as a dataset folder (docs/region-test-ground.md).
"""

from __future__ import annotations

import numpy as np

from mapping.errors import MapInputError
from mapping.simulation.families import FAMILIES, HELD_OUT_FAMILIES, Family
from mapping.simulation.floorplan import FloorPlan
from mapping.simulation.furnishing import (
    DEFAULT_FURNISHING,
    Furnishing,
    FurnishingTable,
    concepts_of,
)
from mapping.simulation.sensing import SensingModel, sense
from mapping.simulator import LABELS, Tour

__all__ = ["DEFAULT_FURNISHING", "FAMILIES", "HELD_OUT_FAMILIES", "Family", "Furnishing",
           "FurnishingTable", "SensingModel", "simulate"]


def simulate(family: str, seed: int, sensing: SensingModel | None = None,
             table: FurnishingTable = DEFAULT_FURNISHING) -> Tour:
    """The tour of ``family``'s building number ``seed``: the same arguments give the
    same tour. ``sensing`` replaces the family's own sensing model."""
    if family not in FAMILIES:
        raise MapInputError(f"unknown family {family!r}; families are {', '.join(FAMILIES)}")
    chosen = FAMILIES[family]
    rng = np.random.default_rng(seed)
    plan = FloorPlan(table, rng)
    route = chosen.build(plan)
    places = plan.places()
    frames = sense(places, route, sensing or chosen.sensing, concepts_of(table), rng)
    return Tour(LABELS, places, frames)
