"""Whether two concepts exclude each other by what the ontology tells of them.

Region labels must exclude each other (``credal.labels``): a region is one of them. A
full ALC reasoner would decide it; this is the small structural part of one that the
usual definitions need, sound but not complete. A concept is unfolded into the facts
every instance of it has, through the definitions and inclusions of the names it uses:
names it is, names it is not, and ``some r.F`` / ``only r.G`` successors. Two concepts
exclude each other when the facts of both together clash: a name and its negation, or a
``some r.F`` whose F clashes with an ``only r.G`` (``not some r.G`` is ``only r.not G``).
The bundled ontology's Office and Classroom clash so: an Office contains a Cabinet,
which is an OfficeObject, and a Classroom contains no OfficeObject.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ontology.syntax import And, Bottom, Concept, ConceptName, Exists, Forall, Not, Or, Top

__all__ = ["overlapping_pairs"]


@dataclass(frozen=True)
class _Facts:
    """What every instance of a concept has (see the module docstring)."""

    names: frozenset[str] = frozenset()
    not_names: frozenset[str] = frozenset()
    some: tuple[tuple[str, _Facts], ...] = ()
    only: tuple[tuple[str, _Facts], ...] = ()
    empty: bool = False  # the concept is bottom

    def __or__(self, other: _Facts) -> _Facts:
        return _Facts(self.names | other.names, self.not_names | other.not_names,
                      self.some + other.some, self.only + other.only, self.empty or other.empty)

    def clashes(self) -> bool:
        if self.empty or self.names & self.not_names:
            return True
        for role, successor in self.some:
            together = successor
            for other_role, constraint in self.only:
                if other_role == role:
                    together = together | constraint
            if together.clashes():
                return True
        return False


@dataclass
class _Unfolder:
    """Unfolds concepts of one ontology, each named concept once."""

    bodies: dict[str, list[Concept]]
    named: dict[str, _Facts] = field(default_factory=dict)

    def facts(self, concept: Concept) -> _Facts:
        match concept:
            case ConceptName(name=name):
                if name not in self.named:
                    unfolded = _Facts(names=frozenset({name}))
                    for body in self.bodies.get(name, ()):
                        unfolded = unfolded | self.facts(body)
                    self.named[name] = unfolded
                return self.named[name]
            case And(operands=operands):
                result = _Facts()
                for operand in operands:
                    result = result | self.facts(operand)
                return result
            case Exists(role=role, filler=filler):
                return _Facts(some=((role, self.facts(filler)),))
            case Forall(role=role, filler=filler):
                return _Facts(only=((role, self.facts(filler)),))
            case Bottom():
                return _Facts(empty=True)
            case Not(operand=operand):
                return self.negated(operand)
        return _Facts()  # top, and a disjunction: nothing every instance shares for sure

    def negated(self, concept: Concept) -> _Facts:
        match concept:
            case ConceptName(name=name):
                return _Facts(not_names=frozenset({name}))
            case Not(operand=operand):
                return self.facts(operand)
            case Exists(role=role, filler=filler):
                return _Facts(only=((role, self.negated(filler)),))
            case Forall(role=role, filler=filler):
                return _Facts(some=((role, self.negated(filler)),))
            case Or(operands=operands):
                result = _Facts()
                for operand in operands:
                    result = result | self.negated(operand)
                return result
            case Top():
                return _Facts(empty=True)
        return _Facts()


def overlapping_pairs(bodies: dict[str, list[Concept]],
                      names: tuple[str, ...]) -> list[tuple[str, str]]:
    """The pairs of ``names`` that cannot be shown to exclude each other, given each
    concept name's told bodies (its definition and its superconcept: what every instance
    of the name is)."""
    unfolder = _Unfolder(bodies)
    return [
        (first, second)
        for index, first in enumerate(names)
        for second in names[index + 1:]
        if not (unfolder.facts(ConceptName(first)) | unfolder.facts(ConceptName(second))).clashes()
    ]
