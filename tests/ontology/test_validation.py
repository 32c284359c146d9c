"""Validation: every rule, each error at its exact file:line:col, in small hand-written files.

The expected positions were counted by hand from the texts below (1-based lines/columns),
so these tests check the parser's spans and the validator's choice of span together.
"""

from __future__ import annotations

import pytest

from ontology import Ontology, OntologyError, parse
from ontology.syntax import (
    ConceptDeclaration,
    ConceptName,
    Definition,
    Interval,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    Top,
)
from ontology.validation import validate

SOURCE = "test.cralc"


def problems(text: str) -> list[str]:
    """The diagnostics of an invalid text, as printed; fails if the text is accepted."""
    with pytest.raises(OntologyError) as caught:
        parse(text, SOURCE)
    return str(caught.value).splitlines()


CASES = {
    "unknown concept, with a suggestion": (
        "concept Office, Room\n"
        "P(Room) in [0.2, 0.8]\n"
        "Office sub Rom\n",
        ["test.cralc:3:12: unknown concept 'Rom' (did you mean 'Room'?)"],
    ),
    "unknown concept without a close name": (
        "concept Office\n"
        "P(Office | Zebra) in [0.2, 0.8]\n",
        ["test.cralc:2:12: unknown concept 'Zebra'"],
    ),
    "unknown role points at the role name": (
        "concept Room, Door\n"
        "role contains\n"
        "P(contains) in [0.2, 0.8]\n"
        "P(Door) in [0.2, 0.8]\n"
        "Room equiv Door and some contians.Door\n",
        ["test.cralc:5:26: unknown role 'contians' (did you mean 'contains'?)"],
    ),
    "unknown names in the left side and in a type": (
        "concept Door\n"
        "P(Door) in [0.2, 0.8]\n"
        "Dor sub Door\n"
        "type place: Door,  Room\n",
        [
            "test.cralc:3:1: unknown concept 'Dor' (did you mean 'Door'?)",
            "test.cralc:4:20: unknown concept 'Room'",
        ],
    ),
    "a role used as a concept and a concept as a role": (
        "concept Room\n"
        "role contains\n"
        "P(contains) in [0.2, 0.8]\n"
        "Room equiv some Room.contains\n"
        "type place: contains\n",
        [
            "test.cralc:4:17: 'Room' is a concept, not a role",
            "test.cralc:4:22: 'contains' is a role, not a concept",
            "test.cralc:5:13: 'contains' is a role, not a concept",
        ],
    ),
    "names declared twice or as both kinds": (
        "concept A, B, A\n"
        "role r, B\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n"
        "P(r) in [0.2, 0.8]\n",
        [
            "test.cralc:1:15: 'A' is declared twice (first as a concept at test.cralc:1:9)",
            "test.cralc:2:9: 'B' is declared as a concept and a role "
            "(first as a concept at test.cralc:1:12)",
        ],
    ),
    "intervals outside 0 <= a <= b <= 1": (
        "concept A, B, C\n"
        "role r\n"
        "P(A) in [0.8, 0.2]\n"
        "P(B) in  [-0.5, 0.5]\n"
        "P(C) in [0.5, 1.5]\n"
        "P(r) ∈ [0.30000000000000004, 0.3]\n",
        [
            "test.cralc:3:9: interval [0.8, 0.2] is not a probability interval: "
            "need 0 <= lower <= upper <= 1",
            "test.cralc:4:10: interval [-0.5, 0.5] is not a probability interval: "
            "need 0 <= lower <= upper <= 1",
            "test.cralc:5:9: interval [0.5, 1.5] is not a probability interval: "
            "need 0 <= lower <= upper <= 1",
            "test.cralc:6:8: interval [0.30000000000000004, 0.3] is not a probability "
            "interval: need 0 <= lower <= upper <= 1",
        ],
    ),
    "two definitions": (
        "concept A, B\n"
        "P(A) in [0.2, 0.8]\n"
        "B equiv A\n"
        "B equiv not A\n",
        ["test.cralc:4:1: concept 'B' is defined twice (first at test.cralc:3:1)"],
    ),
    "a definition with an inclusion and a probability": (
        "concept A, B\n"
        "P(A) in [0.2, 0.8]\n"
        "B equiv A\n"
        "B sub A\n"
        "P(B | A) in [0.2, 0.8]\n",
        [
            "test.cralc:4:1: 'B' is defined, so it cannot also have an inclusion: "
            "a defined concept is deterministic",
            "test.cralc:5:1: 'B' is defined, so it cannot have P(B | A): "
            "a defined concept is deterministic",
        ],
    ),
    "two inclusions": (
        "concept A, B, C\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n"
        "C sub A\n"
        "C sub B\n",
        [
            "test.cralc:5:1: concept 'C' has a second inclusion (first at test.cralc:4:1): "
            "combine them with `and` into one `C sub ...`"
        ],
    ),
    "the same probabilistic inclusion twice": (
        "concept A, B\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B | A) in [0.2, 0.8]\n"
        "P(B | A) in [0.3, 0.4]\n",
        ["test.cralc:4:1: P(B | A) is given twice (first at test.cralc:3:1)"],
    ),
    "the same prior twice": (
        "concept A\n"
        "P(A) in [0.2, 0.8]\n"
        "P(A | top) in [0.2, 0.8]\n",
        ["test.cralc:3:1: P(A) is given twice (first at test.cralc:2:1)"],
    ),
    "a prior and a conditional": (
        "concept A, B\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B | A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n",
        [
            "test.cralc:4:1: 'B' has both a prior P(B) and a conditional P(B | A): "
            "give either the prior or the conditionals"
        ],
    ),
    "two assessments of a role": (
        "role r\n"
        "P(r) in [0.2, 0.8]\n"
        "P(r) in [0.2, 0.8]\n",
        ["test.cralc:3:1: P(r) is given twice (first at test.cralc:2:1)"],
    ),
    "an inclusion conditioned on something else": (
        "concept A, B, C\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n"
        "C sub A and B\n"
        "P(C | B and A) in [0.2, 0.8]\n"
        "P(C) in [0.2, 0.8]\n",
        [
            "test.cralc:5:1: P(C | B and A) must condition on C's superconcept A and B: "
            "write P(C | A and B)",
            "test.cralc:6:1: P(C) must condition on C's superconcept A and B: "
            "write P(C | A and B)",
        ],
    ),
    "conditionals on neither D nor not D": (
        "concept A, B, C\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n"
        "P(C | A) in [0.2, 0.8]\n"
        "P(C | not A) in [0.2, 0.8]\n"
        "P(C | B) in [0.2, 0.8]\n",
        [
            "test.cralc:6:1: P(C | B) must condition on A or on not A, "
            "like P(C | A) at test.cralc:4:1"
        ],
    ),
    "a second conditional that is not the complement of the first": (
        "concept A, B, C\n"
        "P(A) in [0.2, 0.8]\n"
        "P(B) in [0.2, 0.8]\n"
        "P(C | A and B) in [0.2, 0.8]\n"
        "P(C | not A and B) in [0.2, 0.8]\n",
        [
            "test.cralc:5:1: P(C | not A and B) must condition on A and B or on "
            "not (A and B), like P(C | A and B) at test.cralc:4:1"
        ],
    ),
    "a concept without a prior and a role without a probability": (
        "concept A,\n"
        "        B\n"
        "role r, s\n"
        "P(A) in [0.2, 0.8]\n"
        "P(r) in [0.2, 0.8]\n",
        [
            "test.cralc:2:9: concept B has no prior: add P(B) in [a, b]",
            "test.cralc:3:9: role s has no probability: add P(s) in [a, b]",
        ],
    ),
    "a type declared twice": (
        "concept A\n"
        "P(A) in [0.2, 0.8]\n"
        "type t: A\n"
        "type t: A\n",
        ["test.cralc:4:1: type 't' is declared twice (first at test.cralc:3:1)"],
    ),
    "a two-concept cycle": (
        "concept Room, Office\n"
        "Office equiv Room and top\n"
        "Room equiv not Office\n",
        ["test.cralc:3:1: cycle: Room -> Office -> Room"],
    ),
    "a concept defined by itself": (
        "concept A\n"
        "role r\n"
        "P(r) in [0.2, 0.8]\n"
        "A equiv some r.A\n",
        ["test.cralc:4:1: cycle: A -> A"],
    ),
    "a cycle through an inclusion and a conditional": (
        "concept A, B, C\n"
        "B sub A\n"
        "P(C | B) in [0.2, 0.8]\n"
        "A equiv not C\n",
        ["test.cralc:4:1: cycle: A -> C -> B -> A"],
    ),
}


@pytest.mark.parametrize("text, expected", CASES.values(), ids=CASES.keys())
def test_each_rule_reports_its_position_and_message(text: str, expected: list[str]) -> None:
    assert problems(text) == expected


def test_all_problems_are_reported_in_file_order() -> None:
    text = (
        "concept A, B\n"
        "B equiv A and Ax\n"        # unknown concept (2:15)
        "P(A) in [0.9, 0.1]\n"      # bad interval (3:9)
        "P(B) in [0.2, 0.8]\n"      # B is defined (4:1)
        "concept A\n"               # declared twice (5:9)
    )
    assert problems(text) == [
        "test.cralc:2:15: unknown concept 'Ax' (did you mean 'A'?)",
        "test.cralc:3:9: interval [0.9, 0.1] is not a probability interval: "
        "need 0 <= lower <= upper <= 1",
        "test.cralc:4:1: 'B' is defined, so it cannot have P(B): "
        "a defined concept is deterministic",
        "test.cralc:5:9: 'A' is declared twice (first as a concept at test.cralc:1:9)",
    ]


def test_a_cycle_is_reported_once_even_when_several_axioms_lie_on_it() -> None:
    text = (
        "concept A, B, C\n"
        "A equiv B\n"
        "B equiv C\n"
        "C equiv A and not A\n"      # closes A -> B -> C -> A (A appears twice: one arc)
    )
    assert problems(text) == ["test.cralc:4:1: cycle: C -> A -> B -> C"]


def test_two_independent_cycles_are_both_named() -> None:
    text = (
        "concept A, B, C, D\n"
        "A equiv B\n"
        "C equiv D\n"
        "B equiv A\n"
        "D equiv C\n"
    )
    assert problems(text) == [
        "test.cralc:4:1: cycle: B -> A -> B",
        "test.cralc:5:1: cycle: D -> C -> D",
    ]


def test_every_allowed_shape_is_accepted() -> None:
    ontology = parse(
        "concept Prior, Included, Conditioned, Defined, Free\n"
        "role r\n"
        "P(r) in [0, 1]\n"
        "P(Prior) in [0.2, 0.8]\n"                        # (a) a primitive
        "Included sub Prior and some r.Prior\n"            # (b) inclusion + its conditional
        "P(Included | Prior and some r.Prior) in [0.1, 0.9]\n"
        "Free sub not Prior\n"                            # (b) inclusion alone
        "P(Conditioned | Included) in [0.3, 0.3]\n"        # (c) conditional on D ...
        "P(Conditioned | not Included) in [0, 0.5]\n"      # ... and on not D
        "Defined equiv Conditioned or only r.Free\n",       # (d) a definition
        SOURCE,
    )
    assert set(ontology.concepts) == {"Prior", "Included", "Conditioned", "Defined", "Free"}
    assert ontology.is_primitive("Prior") and not ontology.is_primitive("Conditioned")


def test_a_conditional_alone_on_a_negation_is_accepted() -> None:
    ontology = parse(
        "concept A, B\nP(A) in [0.2, 0.8]\nP(B | not A) in [0.2, 0.8]\n", SOURCE
    )
    assert ontology.probabilistic_inclusions["B"][0].interval == Interval(0.2, 0.8)


def test_programmatic_axioms_without_spans_get_plain_messages() -> None:
    axioms = (
        ConceptDeclaration(("A", "not a name", "and")),
        RoleDeclaration(("r",)),
        ProbabilisticInclusion("A", Top(), Interval(0.5, float("nan"))),
        ProbabilisticInclusion("not a name", Top(), Interval(0.0, 1.0)),
        ProbabilisticInclusion("and", Top(), Interval(0.0, 1.0)),
        RoleAssessment("r", Interval(0.0, 1.0)),
        Definition("B", ConceptName("A")),
    )
    with pytest.raises(OntologyError) as caught:
        validate(axioms)
    assert [str(d) for d in caught.value.diagnostics] == [
        "'not a name' is not a valid concept name: use letters, digits and _, "
        "not starting with a digit, and no keyword",
        "'and' is not a valid concept name: use letters, digits and _, "
        "not starting with a digit, and no keyword",
        "unknown concept 'B'",
        "interval [0.5, nan] is not a probability interval: need 0 <= lower <= upper <= 1",
    ]
    assert all(d.span is None for d in caught.value.diagnostics)


def test_an_invalid_ontology_cannot_be_constructed() -> None:
    with pytest.raises(OntologyError, match="concept A has no prior"):
        Ontology((ConceptDeclaration(("A",)),))
    with pytest.raises(OntologyError, match="unknown concept 'r'"):
        parse("P(r) in [0.2, 0.8]\n")  # not declared as a role: read as a prior of a concept
