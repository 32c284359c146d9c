"""A simulated building furnished from an ontology's own definitions, for any ontology.

A place of kind L (a region label) gets, for every ``some r.X`` among the conjuncts of
L's definition (and of the defined concepts it is made of, such as Room for Office), one
to three detector labels that make X true: X itself if it is one; for a defined X the
labels its own definition needs (a Desk is a Table with a Chair near it); for an inner
concept such as InteriorObject one of the labels under it. Labels under a concept of a
``not some r.Y`` conjunct, or not of the filler F of an ``only r.F`` conjunct, are never
put there; every other detector label may appear as
clutter, as often as the midpoint of its interval P(label | its superconcept) says, a
quarter of it. Why the simulator needs this: docs/region-test-ground.md, "Furnishing".
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from mapping.errors import MapInputError
from mapping.simulator import SimulationSettings
from ontology.grounding import require_classifiable
from ontology.model import Ontology
from ontology.syntax import And, Concept, ConceptName, Exists, Forall, Not, Or

#: P(1), P(2), P(3) instances of an object a place needs.
NEEDED_COUNTS = (0.6, 0.3, 0.1)
#: The share of a label's interval midpoint that is its chance of appearing as clutter.
CLUTTER_SHARE = 0.25


@dataclass(frozen=True)
class Contents:
    """What a place of one kind holds: ``needs`` lists, per requirement, the labels any
    of which fulfils it; ``clutter`` the optional labels with their chance."""

    needs: tuple[tuple[str, ...], ...]
    clutter: tuple[tuple[str, float], ...]

    def draw(self, rng: np.random.Generator) -> dict[str, int]:
        counts: dict[str, int] = {}
        for choices in self.needs:
            label = choices[int(rng.integers(len(choices)))]
            counts[label] = counts.get(label, 0) + 1 + int(rng.choice(3, p=NEEDED_COUNTS))
        for label, chance in self.clutter:
            if label not in counts and rng.random() < chance:
                counts[label] = 1
        return counts


@dataclass(frozen=True)
class OntologyFurnisher:
    """``SimulationSettings.furnisher`` for one ontology (module docstring)."""

    contents: tuple[tuple[str, Contents], ...]

    def __call__(self, label: str, rng: np.random.Generator) -> dict[str, int]:
        return dict(self.contents)[label].draw(rng)


def furnisher_of(ontology: Ontology) -> OntologyFurnisher:
    """What furnishes each region label of ``ontology``; ``MapInputError`` when a label
    needs an object no detector label can be."""
    roles = require_classifiable(ontology)
    return OntologyFurnisher(tuple((label, _contents(ontology, label))
                                   for label in roles.region_labels))


def settings_of(ontology: Ontology, corridor: str | None = None,
                rooms: tuple[str, ...] | None = None, **fields: Any) -> SimulationSettings:
    """Simulation settings for ``ontology``: its region labels, the ring labelled
    ``corridor`` (default: the last region label), six rooms cycling through the other
    labels unless ``rooms`` are given; other ``SimulationSettings`` fields as given."""
    roles = require_classifiable(ontology)
    labels = roles.region_labels
    corridor = corridor or labels[-1]
    if corridor not in labels:
        raise MapInputError(f"corridor {corridor!r} is not a region label "
                            f"({', '.join(labels)})")
    kinds = [label for label in labels if label != corridor] or [corridor]
    rooms = rooms or tuple(kinds[i % len(kinds)] for i in range(6))
    return SimulationSettings(labels=labels, corridor=corridor, rooms=rooms,
                              furnisher=furnisher_of(ontology), door=None,
                              spurious_objects=roles.detector_labels, **fields)


def _contents(ontology: Ontology, label: str) -> Contents:
    detector = ontology.grounding.detector_labels
    needed, forbidden, only = _conditions(ontology, ConceptName(label))
    banned = {d for d in detector if forbidden & (ontology.told_superconcepts(d) | {d})
              or not all(_is(ontology, d, filler) for filler in only)}
    needs: dict[tuple[str, ...], None] = {}  # in order, each requirement once
    for concept in needed:
        for choices in _labels_for(ontology, concept, set(detector) - banned, set()):
            if not choices:
                raise MapInputError(f"{label} needs a {concept} but every detector label "
                                    f"that is one is excluded there")
            needs[choices] = None
    required = {c for choices in needs for c in choices}
    clutter = tuple((d, CLUTTER_SHARE * _midpoint(ontology, d))
                    for d in detector if d not in banned and d not in required)
    return Contents(tuple(needs), clutter)


def _conjuncts(ontology: Ontology, concept: Concept) -> Iterator[Concept]:
    """The top-level conjuncts of a concept, through the definitions of named ones."""
    if isinstance(concept, And):
        for operand in concept.operands:
            yield from _conjuncts(ontology, operand)
    elif isinstance(concept, ConceptName) and concept.name in ontology.definitions:
        yield from _conjuncts(ontology, ontology.definitions[concept.name].body)
    else:
        yield concept


def _conditions(ontology: Ontology, concept: Concept
                ) -> tuple[list[str], set[str], list[Concept]]:
    """(the concepts some r.X needs, the concepts not some r.Y forbids, the fillers F of
    only r.F everything held must be) of a place."""
    needed: list[str] = []
    forbidden: set[str] = set()
    only: list[Concept] = []
    for part in _conjuncts(ontology, concept):
        if isinstance(part, Exists) and isinstance(part.filler, ConceptName):
            needed.append(part.filler.name)
        elif (isinstance(part, Not) and isinstance(part.operand, Exists)
              and isinstance(part.operand.filler, ConceptName)):
            forbidden.add(part.operand.filler.name)
        elif isinstance(part, Forall):
            only.append(part.filler)
    return needed, forbidden, only


def _is(ontology: Ontology, label: str, concept: Concept) -> bool:
    """Whether an object of ``label`` is told to be ``concept`` (a restriction on its own
    neighbours is not held against it)."""
    if isinstance(concept, ConceptName):
        return concept.name == label or concept.name in ontology.told_superconcepts(label)
    if isinstance(concept, Or):
        return any(_is(ontology, label, c) for c in concept.operands)
    if isinstance(concept, And):
        return all(_is(ontology, label, c) for c in concept.operands)
    if isinstance(concept, Not):
        return not _is(ontology, label, concept.operand)
    return True


def _labels_for(ontology: Ontology, name: str, allowed: set[str], seen: set[str]
                ) -> list[tuple[str, ...]]:
    """Per requirement, the allowed detector labels that fulfil it, to make ``name`` true
    of an object in the place (a defined object needs its neighbours too)."""
    if name in allowed:
        return [(name,)]
    if name in ontology.definitions and name not in seen:
        requirements = []
        for part in _conjuncts(ontology, ConceptName(name)):
            inner = part.filler if isinstance(part, Exists) else part
            if isinstance(inner, ConceptName):
                requirements += _labels_for(ontology, inner.name, allowed, seen | {name})
        return requirements
    under = tuple(d for d in allowed if name in ontology.told_superconcepts(d))
    return [tuple(sorted(under))]


def _midpoint(ontology: Ontology, label: str) -> float:
    intervals = ontology.probabilistic_inclusions.get(label, ())
    if not intervals:
        return 0.5
    interval = intervals[0].interval
    return (interval.lower + interval.upper) / 2
