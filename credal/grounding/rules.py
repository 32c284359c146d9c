"""The CPT of an undefined concept name, read from its (probabilistic) inclusions.

An undefined concept becomes an interval CPT node with at most one parent, its
conditioning concept: an inclusion, a conditional with an optional P(B | ¬D), or a prior
alone (a root). Any other mix is refused with the axioms it came from. The rows:
docs/design.md §2.3.
"""

from __future__ import annotations

from dataclasses import dataclass

from credal.grounding.errors import GroundingError
from ontology.model import Ontology
from ontology.syntax import Concept, Not, ProbabilisticInclusion

Row = tuple[float, float]
FREE: Row = (0.0, 1.0)
NEVER: Row = (0.0, 0.0)


@dataclass(frozen=True)
class CptRule:
    """``given`` None: a root with interval ``when_true``. Otherwise P(name | given) is
    ``when_true`` and P(name | ¬given) is ``when_false``."""

    given: Concept | None
    when_true: Row
    when_false: Row = FREE


def cpt_rule(ontology: Ontology, name: str) -> CptRule:
    """The CPT rule of the undefined concept ``name``."""
    assessments = ontology.probabilistic_inclusions.get(name, ())
    priors = [a for a in assessments if a.is_prior]
    conditionals = [a for a in assessments if not a.is_prior]
    inclusion = ontology.inclusions.get(name)
    if inclusion is not None:
        stated = [a for a in assessments if a.given != inclusion.superconcept]
        if stated:
            raise _unsupported(name, stated, "besides the one on its superconcept")
        row = _row(conditionals[0]) if conditionals else FREE
        return CptRule(inclusion.superconcept, row, NEVER)
    if conditionals and priors:
        raise _unsupported(name, priors, "next to a conditional assessment")
    if conditionals:
        main = conditionals[0]
        opposite = main.given.operand if isinstance(main.given, Not) else Not(main.given)
        others = [a for a in conditionals[1:] if a.given != opposite]
        if others:
            raise _unsupported(name, others, f"next to P({name} | ...) on another condition")
        complement = [a for a in conditionals[1:] if a.given == opposite]
        return CptRule(main.given, _row(main), _row(complement[0]) if complement else FREE)
    if priors:
        return CptRule(None, _row(priors[0]))
    raise GroundingError(
        f"concept {name!r} has no definition, inclusion or probability: it cannot be grounded"
    )


def _row(assessment: ProbabilisticInclusion) -> Row:
    return (float(assessment.interval.lower), float(assessment.interval.upper))


def _unsupported(name: str, axioms: list[ProbabilisticInclusion], why: str) -> GroundingError:
    where = ", ".join(str(a.span) for a in axioms if a.span) or "axioms without position"
    return GroundingError(
        f"concept {name!r}: {len(axioms)} probability assessment(s) {why} ({where}); "
        "grounding supports one condition per concept"
    )
