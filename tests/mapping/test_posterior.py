"""The most probable particle, against its definition: the heaviest particle whose
topology is the first of the heaviest topologies (``map_topology``), on weights with
ties and topologies shared as one object, equal as distinct objects, or different."""

from __future__ import annotations

import random
from typing import Any

import numpy as np

from mapping.posterior import best_particle, map_topology


def by_definition(particles: list[Any], weights: np.ndarray,
                  known: list[tuple[int, ...]]) -> Any:
    target = map_topology(particles, weights, known)
    matching = [(w, i) for i, (key, w) in enumerate(zip(known, weights, strict=True))
                if key == target]
    return particles[max(matching)[1]]


def test_the_best_particle_is_the_one_its_definition_names() -> None:
    rng = random.Random(3)
    shapes = [(0, 1, 2, 3), (0, 1, 0, 3), (0, 0, 2, 0)]
    for _ in range(300):
        count = rng.randint(1, 12)
        shared = [tuple(shape) for shape in shapes]  # one object per shape
        known = [shared[k] if rng.random() < 0.5 else tuple(list(shapes[k]))  # an equal copy
                 for k in (rng.randrange(len(shapes)) for _ in range(count))]
        weights = np.array([rng.choice([0.1, 0.2, 0.25, 0.3]) for _ in range(count)])
        particles = [object() for _ in range(count)]
        assert best_particle(particles, weights, known) is by_definition(
            particles, weights, known)


def test_a_tie_between_topologies_goes_to_the_first_seen() -> None:
    particles = [object() for _ in range(4)]
    known = [(0, 1), (0, 0), (0, 1), (0, 0)]
    weights = np.array([0.25, 0.25, 0.25, 0.25])
    assert best_particle(particles, weights, known) is particles[2]
