"""The query language: what parses to what, and where a malformed query fails."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from api.service.query import (
    ObjectsCondition,
    PoseCondition,
    QuerySyntaxError,
    RegionCondition,
    parse_query,
)
from ontology import parse_concept
from ontology.printer import is_name
from ontology.syntax import ConceptName


def test_region_query_with_and_without_spaces() -> None:
    for text in ("P(Office | region 3)", "P(Office|region 3)", "  P ( Office |region  3 ) "):
        query = parse_query(text)
        assert query.concept == ConceptName("Office")
        assert query.condition == RegionCondition(3)
        assert query.map_id is None


def test_map_clause_names_the_map() -> None:
    assert parse_query("P(Office | region 3) map sample").map_id == "sample"
    assert parse_query("P(Hallway | pose 12) map tour-2_b").condition == PoseCondition(12)


def test_objects_condition_keeps_counts_in_order() -> None:
    query = parse_query("P(Office | objects Chair=2, Table=1,Monitor = 3)")
    assert query.condition == ObjectsCondition((("Chair", 2), ("Table", 1), ("Monitor", 3)))


def test_concept_expressions_parse_as_the_ontology_parser_does() -> None:
    text = "Room and not some contains.Board"
    query = parse_query(f"P({text} | objects Chair=1)")
    assert query.concept == parse_concept(text, "<oracle>")
    assert query.concept_text == text


def test_parenthesised_concept_keeps_its_parentheses() -> None:
    text = "some contains.(Chair or Table)"
    assert parse_query(f"P({text} | region 0)").concept == parse_concept(text, "<oracle>")


@pytest.mark.parametrize(
    ("text", "column", "words"),
    [
        ("Q(Office | region 1)", 1, "expected 'P'"),
        ("P Office | region 1)", 3, "expected '('"),
        ("P(Office region 3)", 19, "expected '|'"),
        ("P(Office | regio 3)", 12, "after '|'"),
        ("P( | region 3)", 4, "expected a concept"),
        ("P(Off ice | region 3)", 7, "bad concept"),
        ("P(Office | region x)", 19, "region number"),
        ("P(Office | region 3", 20, "expected ')'"),
        ("P(Office | region 3) map Sample", 26, "map id"),
        ("P(Office | region 3) extra", 22, "unexpected 'extra'"),
        ("P(Office | objects Chair=1, Chair=2)", 29, "given twice"),
        ("P(Office | objects Chair)", 25, "expected '='"),
        ("P(Office | pose 12345678901)", 17, "pose index 12345678901 is over the limit of "
                                             "999999999"),
        ("P(Office | objects Chair=999999999)", 26, "count of Chair 999999999 is over the "
                                                    "limit of 1000"),
        ("P(Office | objects Chair=1001)", 26, "over the limit of 1000"),
        ("P(Office | objects " + ",".join(f"L{k}=1" for k in range(65)) + ")",
         20 + len(",".join(f"L{k}=1" for k in range(64))) + 1, "more than 64 object labels"),
        ("P(" + "not " * 33 + "Office | region 1)", 3 + 32 * 4, "nested more than 32 deep"),
    ],
)
def test_malformed_queries_name_the_failing_column(text: str, column: int, words: str) -> None:
    with pytest.raises(QuerySyntaxError) as caught:
        parse_query(text)
    assert caught.value.column == column
    assert words in caught.value.message
    assert str(caught.value).startswith(f"column {column}: ")


NAMES = st.from_regex(r"[A-Z][a-z]{0,6}", fullmatch=True).filter(is_name)


@settings(max_examples=60, deadline=None)
@given(
    concept=NAMES,
    condition=st.one_of(
        st.integers(0, 10**6).map(RegionCondition),
        st.integers(0, 10**6).map(PoseCondition),
        st.dictionaries(NAMES, st.integers(0, 999), min_size=1, max_size=4).map(
            lambda d: ObjectsCondition(tuple(d.items()))
        ),
    ),
    map_id=st.one_of(st.none(), st.from_regex(r"[a-z0-9][a-z0-9_-]{0,10}", fullmatch=True)),
    space=st.sampled_from(["", " ", "  "]),
)
def test_printed_queries_parse_back(concept, condition, map_id, space) -> None:
    match condition:
        case RegionCondition(region=n):
            cond = f"region {n}"
        case PoseCondition(pose=k):
            cond = f"pose {k}"
        case ObjectsCondition(counts=counts):
            cond = "objects " + f",{space}".join(f"{k}{space}={space}{v}" for k, v in counts)
    text = f"P({space}{concept}{space}|{space}{cond}{space})" + (f" map {map_id}" if map_id else "")
    query = parse_query(text)
    assert (query.concept, query.condition, query.map_id) == (
        ConceptName(concept), condition, map_id
    )
