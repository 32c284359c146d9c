"""Posterior queries, marginalised over the weighted particles.

Region ids are particle-local, so a region is asked about through its nodes
(``node_label_distributions``: one (n, K) table per particle); ``regions`` are read from
the most probable particle, and functions that need the particles' topologies accept them
precomputed. Why: docs/design.md §6.12.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mapping.particle import Particle

Topology = tuple[int, ...]


def node_label_distributions(particles: Sequence[Particle], weights: np.ndarray) -> np.ndarray:
    """(n, K): row i is P(label | node i) = Σ_p w_p E[θ | region_p(i)]."""
    total: np.ndarray | None = None
    for particle, weight in zip(particles, weights, strict=True):
        ids = sorted(particle.regions)
        table = np.array([particle.regions[rid].label_distribution for rid in ids])
        rows = table[np.searchsorted(ids, particle.node_region)]
        total = weight * rows if total is None else total + weight * rows
    assert total is not None, "a filter always has particles"
    return total


def pose_label_distribution(
    particles: Sequence[Particle], weights: np.ndarray, node: int
) -> np.ndarray:
    """P(label | node) = Σ_i w_i E[θ | region_i(node)]."""
    total: np.ndarray | None = None
    for particle, weight in zip(particles, weights, strict=True):
        row = weight * particle.region_of(node).label_distribution
        total = row if total is None else total + row
    assert total is not None, "a filter always has particles"
    return total


def topologies(particles: Sequence[Particle]) -> list[Topology]:
    return [particle.topology() for particle in particles]


def topology_mass(
    particles: Sequence[Particle], weights: np.ndarray,
    known: Sequence[Topology] | None = None,
) -> dict[Topology, float]:
    """Probability of each distinct topology (partition of nodes into places);
    ``known``: the particles' topologies, when already computed."""
    mass: dict[Topology, float] = {}
    for key, weight in zip(known or topologies(particles), weights, strict=True):
        mass[key] = mass.get(key, 0.0) + float(weight)
    return dict(sorted(mass.items(), key=lambda item: -item[1]))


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
    """The heaviest particle whose topology is the MAP topology."""
    known = known or topologies(particles)
    target = map_topology(particles, weights, known)
    matching = [(w, i) for i, (key, w) in enumerate(zip(known, weights, strict=True))
                if key == target]
    return particles[max(matching)[1]]
