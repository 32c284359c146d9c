"""Posterior queries over the weighted particles: topologies and the most probable one.

The regions and their label distributions are the map's, shared by every particle
(``mapping.regions``), so label queries read them directly; what differs between
particles is the topology (and the poses given it). Functions that need the particles'
topologies accept them precomputed, so one query over the whole map computes each
particle's topology once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mapping.particle import Particle

Topology = tuple[int, ...]
UNKNOWN = "unknown"
TIE = 1e-9
"""Probabilities closer than this are tied."""


def most_probable_label(distribution: Mapping[str, float]) -> str:
    """The label more probable than every other, else ``unknown``: a flat distribution (a
    region without evidence) or a tie at the top is not broken by the labels' order."""
    ranked = sorted(distribution.items(), key=lambda item: -item[1])
    if not ranked or (len(ranked) > 1 and ranked[0][1] - ranked[1][1] <= TIE):
        return UNKNOWN
    return ranked[0][0]


def topologies(particles: Sequence[Particle]) -> list[Topology]:
    return [particle.topology() for particle in particles]


def topology_mass(
    particles: Sequence[Particle], weights: np.ndarray,
    known: Sequence[Topology] | None = None,
) -> dict[Topology, float]:
    """Probability of each distinct topology (partition of nodes into places), the most
    probable first (ties in the particles' order); ``known``: the particles' topologies,
    when already computed."""
    keys, indices = _distinct(known or topologies(particles))
    mass = _masses(indices, weights, len(keys))
    return {keys[k]: mass[k] for k in sorted(range(len(keys)), key=lambda k: -mass[k])}


def map_topology(
    particles: Sequence[Particle], weights: np.ndarray,
    known: Sequence[Topology] | None = None,
) -> Topology:
    """The most probable topology."""
    return next(iter(topology_mass(particles, weights, known)))


def best_particle(
    particles: Sequence[Particle], weights: np.ndarray,
    known: Sequence[Topology] | None = None,
) -> Particle:
    """The heaviest particle whose topology is the MAP topology (``map_topology``: the
    first of the heaviest, in the particles' order)."""
    keys, indices = _distinct(known or topologies(particles))
    mass = _masses(indices, weights, len(keys))
    target = min(range(len(keys)), key=lambda k: (-mass[k], k))
    matching = [(w, i) for i, (k, w) in enumerate(zip(indices, weights, strict=True))
                if k == target]
    return particles[max(matching)[1]]


def _distinct(known: Sequence[Topology]) -> tuple[list[Topology], list[int]]:
    """The distinct topologies in order of first appearance, and each particle's index
    among them. Particles sharing a state share its topology object, so each distinct
    object is hashed once, not once per particle (at 1,000 nodes a tuple of 1,000, for
    every read of the most probable map)."""
    distinct: dict[Topology, int] = {}
    by_object: dict[int, int] = {}
    indices = []
    for key in known:
        index = by_object.get(id(key))
        if index is None:
            index = by_object[id(key)] = distinct.setdefault(key, len(distinct))
        indices.append(index)
    return list(distinct), indices


def _masses(indices: Sequence[int], weights: np.ndarray, count: int) -> list[float]:
    mass = [0.0] * count
    for index, weight in zip(indices, weights, strict=True):
        mass[index] += float(weight)
    return mass
