"""What compiling a grounding will cost, bounded before any of it is done.

``compile_template`` builds nodes on demand, memoised by (concept expression,
individual); its cost grows with the concept expressions reachable from the place
concepts and the evidence, times the individuals they are evaluated at, and every
restriction pairs an individual with each of its successors. ``GroundingBound`` walks
the same expressions once per kind of individual (the place, an object) without
building anything, and gives an upper bound of the nodes the compiler can create (the
pruned template has at most as many) and of the depth of its recursion, so that a
caller can refuse an absurd grounding before paying for it (docs/design.md §2.11); a
query concept's bound goes on from the place's walk, at the price of its own pairs.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

from credal.grounding.errors import GroundingError
from credal.grounding.options import Vocabulary
from credal.grounding.rules import cpt_rule
from ontology.model import Ontology
from ontology.syntax import And, Bottom, Concept, ConceptName, Exists, Forall, Not, Or, Top

Shape = tuple[tuple[str | None, bool, bool], ...]
PLACE, OBJECT = "place", "object"

#: Deepest evaluation the compiler follows. It recurses about three frames per level, and
#: the interpreter stops at 1000 frames: a grounding of 300 levels fails, 128 leaves room
#: for the caller's own stack (a web server's is about a hundred frames).
MAX_GROUNDING_DEPTH = 128
RECENT_QUERIES = 64
"""Query bounds kept per place shape (``GroundingBound.with_queries``)."""


@dataclass(frozen=True)
class GroundingCost:
    """``nodes`` bounds the nodes compilation creates; ``depth`` bounds how deeply the
    compiler's evaluation of one expression nests (each level is a few Python frames)."""

    nodes: int
    depth: int

    def too_deep(self) -> str | None:
        """Why the compiler cannot follow this grounding, or None when it can."""
        if self.depth <= MAX_GROUNDING_DEPTH:
            return None
        return (f"grounding nests {self.depth} concept expressions inside one another "
                f"(through definitions and conditions); at most {MAX_GROUNDING_DEPTH} "
                "can be grounded")


class GroundingBound:
    """The bounds of a place's grounding over evidence classes of one shape, and of that
    grounding extended by query concepts at the place (``credal.grounding.extension``).

    The individuals of one kind get the same expressions in the worst case (every object
    may be asked every concept some restriction reaches), so each reachable pair
    (expression, kind) counts once per individual of that kind. A query concept adds the
    pairs it reaches that the place's grounding does not: the walk goes on from where the
    place's ended, at the cost of the query's own pairs only."""

    def __init__(self, vocabulary: Vocabulary, shape: Shape) -> None:
        walk = _Walk(vocabulary, shape)
        for concept in vocabulary.place_concepts:
            walk.reach(ConceptName(concept), PLACE)
        if vocabulary.options.observe_place_root:
            walk.reach(ConceptName(vocabulary.place_root), PLACE)
        for label, _, _ in shape:
            if label is None:
                continue
            for observed in (label, *vocabulary.sets_false(label)):
                walk.reach(ConceptName(observed), OBJECT)
        self._walk = walk
        self.cost = GroundingCost(walk.nodes, walk.deepest)
        # The budget's check and the compiler's depth check ask about the same queries.
        self._with_queries = lru_cache(maxsize=RECENT_QUERIES)(self._walked)

    def with_queries(self, concepts: Iterable[Concept]) -> GroundingCost:
        """Bounds of the grounding with each of ``concepts`` compiled at the place too."""
        return self._with_queries(tuple(concepts))

    def _walked(self, concepts: tuple[Concept, ...]) -> GroundingCost:
        walk = self._walk.copy()
        for concept in concepts:
            walk.reach(concept, PLACE)
        return GroundingCost(walk.nodes, walk.deepest)


class _Walk:
    def __init__(self, vocabulary: Vocabulary, shape: Shape) -> None:
        options = vocabulary.options
        self.ontology = vocabulary.ontology
        self.allowed = {PLACE: vocabulary.place_allowed, OBJECT: vocabulary.object_allowed}
        objects = len(shape)
        self.count = {PLACE: 1, OBJECT: objects}
        # Every other individual, itself with self pairs, and for an object the other
        # members of its class (one more successor at most).
        self_pairs = int(options.self_pairs)
        self.successors = {PLACE: objects + self_pairs,
                           OBJECT: objects + self_pairs + int(any(big for *_, big in shape))}
        self.seen: dict[tuple[Concept, str], int] = {}  # reached pair -> its depth below
        self.roles: set[tuple[str, str]] = set()
        self.nodes = 0
        self.deepest = 0

    def copy(self) -> _Walk:
        """A walk that goes on from this one's state without changing it."""
        other = copy.copy(self)
        other.seen = dict(self.seen)
        other.roles = set(self.roles)
        return other

    def reach(self, concept: Concept, kind: str) -> None:
        """Count every pair reachable from (concept, kind), iteratively (a chain of
        definitions can be far longer than the interpreter's recursion allows)."""
        stack: list[tuple[tuple[Concept, str], bool]] = [((concept, kind), False)]
        open_pairs: set[tuple[Concept, str]] = set()
        while stack:
            pair, done = stack.pop()
            if done:
                open_pairs.discard(pair)
                below = [self.seen.get(child, 0) for child in self._children(*pair)]
                self.seen[pair] = 1 + max(below, default=0)
                self.deepest = max(self.deepest, self.seen[pair])
                continue
            if pair in self.seen or pair in open_pairs:
                continue  # memoised, or a cycle the compiler reports itself
            open_pairs.add(pair)
            self.nodes += self._local_nodes(*pair)
            stack.append((pair, True))
            stack.extend((child, False) for child in self._children(*pair))

    def _children(self, concept: Concept, kind: str) -> list[tuple[Concept, str]]:
        match concept:
            case ConceptName(name=name):
                allowed = self.allowed[kind]
                if allowed is not None and name not in allowed:
                    return []
                definition = self.ontology.definitions.get(name)
                if definition is not None:
                    return [(definition.body, kind)]
                given = _given(self.ontology, name)
                return [] if given is None else [(given, kind)]
            case And(operands=operands) | Or(operands=operands):
                return [(operand, kind) for operand in operands]
            case Not(operand=operand):
                return [(operand, kind)]
            case Exists(filler=filler) | Forall(filler=filler):
                return [(filler, PLACE), (filler, OBJECT)]
        return []

    def _local_nodes(self, concept: Concept, kind: str) -> int:
        """Nodes of one pair, for all individuals of its kind: one per individual, and for
        a restriction per successor a role node and up to two gates."""
        individuals = self.count[kind]
        match concept:
            case Top() | Bottom() | ConceptName() | And() | Or() | Not():
                return individuals
            case Exists(role=role) | Forall(role=role):
                pairs = individuals * self.successors[kind]
                new_role = (role, kind) not in self.roles
                self.roles.add((role, kind))
                return individuals + 2 * pairs + (pairs if new_role else 0)
        raise TypeError(f"not a concept expression: {concept!r}")


def _given(ontology: Ontology, name: str) -> Concept | None:
    """The parent of an undefined concept's CPT; None for a root or an ungroundable name
    (the compiler reports that one)."""
    try:
        return cpt_rule(ontology, name).given
    except GroundingError:
        return None
