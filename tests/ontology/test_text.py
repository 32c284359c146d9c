"""The CRALC text format: grammar, precedence, spans, errors, printer and round trips."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import given, settings

from ontology import (
    DEFAULT_ONTOLOGY_PATH,
    MAX_CONCEPT_DEPTH,
    MAX_CONCEPT_SIZE,
    Ontology,
    OntologyError,
    OntologyFormatError,
    default_ontology,
    dumps,
    parse,
    parse_concept,
    read,
    write,
)
from ontology.printer import KEYWORDS, format_concept
from ontology.syntax import (
    GROUNDING_DECLARATIONS,
    And,
    Bottom,
    ConceptName,
    Definition,
    Exists,
    Forall,
    Inclusion,
    Interval,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    Span,
    Top,
)
from tests.support.ontology_strategies import ontologies

A, B, C, D = (ConceptName(n) for n in "ABCD")


def logical_axioms(ontology: Ontology) -> list:
    """The axioms other than declarations, in order (order is not part of Ontology equality,
    but the printer promises to keep it; it prints the grounding declarations in a block of
    their own)."""
    return [a for a in ontology.axioms
            if not type(a).__name__.endswith("Declaration")
            and not isinstance(a, GROUNDING_DECLARATIONS)]


# ---------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------


def test_default_ontology_round_trips() -> None:
    ontology = default_ontology()
    text = dumps(ontology)
    again = parse(text)
    assert again == ontology
    assert logical_axioms(again) == logical_axioms(ontology)
    assert dumps(again) == text
    assert again.iri == ontology.iri == "https://credalmap.example.org/ontology/indoor#"


@settings(max_examples=100, deadline=None)
@given(ontologies())
@pytest.mark.slow
def test_random_ontologies_round_trip(ontology: Ontology) -> None:
    text = dumps(ontology)
    again = parse(text)
    assert again == ontology
    assert logical_axioms(again) == logical_axioms(ontology)
    assert again.iri == ontology.iri
    assert dumps(again) == text


def test_awkward_floats_come_back_bit_for_bit() -> None:
    lower, upper = 0.1 + 0.2, 1 - 2**-53
    ontology = parse(f"concept A\nP(A) in [{lower!r}, {upper!r}]")
    interval = parse(dumps(ontology)).prior("A")
    assert (interval.lower, interval.upper) == (lower, upper)
    assert interval.lower != 0.3


# ---------------------------------------------------------------------------
# The default ontology says what docs/design.md section 1 says
# ---------------------------------------------------------------------------


def some(role: str, name: str) -> Exists:
    return Exists(role, ConceptName(name))


def test_default_ontology_content() -> None:
    ontology = default_ontology()
    assert ontology.roles == ("contains", "near", "accesses")
    assert len(ontology.concepts) == 23
    primitives = [c for c in ontology.concepts if ontology.prior(c) is not None]
    assert primitives == ["Object", "Environment", "Connector"]
    assert all(ontology.role_intervals[r] == Interval(0.2, 0.8) for r in ontology.roles)
    for name, superconcept in {
        "InteriorObject": "Object", "Table": "InteriorObject", "Sign": "ExteriorObject",
        "Junction": "Connector", "Board": "Object",
    }.items():
        assert ontology.inclusions[name] == Inclusion(name, ConceptName(superconcept))
    office_object = And((ConceptName("InteriorObject"), ConceptName("OfficeObject")))
    for name in ("Cabinet", "Monitor", "Printer"):
        assert ontology.inclusions[name].superconcept == office_object
        assert ontology.probabilistic_inclusions[name] == (
            ProbabilisticInclusion(name, office_object, Interval(0.2, 0.8)),
        )
    assert ontology.definitions["Room"] == Definition("Room", And((
        ConceptName("Environment"), some("contains", "Door"), some("contains", "Table"),
        some("contains", "Chair"), Not(some("contains", "ExteriorObject")),
    )))
    assert ontology.definitions["Office"].body == And((
        ConceptName("Room"), some("contains", "Desk"), some("contains", "Cabinet"),
        some("contains", "Monitor"),
    ))
    assert ontology.definitions["Desk"].body == And((ConceptName("Table"), some("near", "Chair")))
    assert set(ontology.definitions) == {"Desk", "Entrance", "Room", "Office", "Classroom",
                                         "Hallway"}
    # every interval of the file is [0.2, 0.8]
    intervals = [a.interval for a in ontology.axioms if hasattr(a, "interval")]
    assert len(intervals) == 3 + 3 + 14 and set(intervals) == {Interval(0.2, 0.8)}


def test_default_ontology_is_cached_and_read_from_the_package() -> None:
    assert default_ontology() is default_ontology()
    assert DEFAULT_ONTOLOGY_PATH.name == "indoor.cralc" and DEFAULT_ONTOLOGY_PATH.is_file()


# ---------------------------------------------------------------------------
# Grammar
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("text, tree", [
    ("not A and B", And((Not(A), B))),
    ("some r.A and B", And((Exists("r", A), B))),
    ("A or B and C", Or((A, And((B, C))))),
    ("A and B or C and D", Or((And((A, B)), And((C, D))))),
    ("not some r.only s.A", Not(Exists("r", Forall("s", A)))),
    ("some r.(A or B)", Exists("r", Or((A, B)))),
    ("not (A and B)", Not(And((A, B)))),
    ("A and (B and C)", And((A, And((B, C))))),
    ("(A or B) or C", Or((Or((A, B)), C))),
    ("((A))", A),
    ("top and not bottom", And((Top(), Not(Bottom())))),
])
def test_precedence_and_grouping(text: str, tree) -> None:
    assert parse_concept(text) == tree


@pytest.mark.parametrize("concept, text", [
    (Not(And((A, B))), "not (A and B)"),
    (And((Or((A, B)), C)), "(A or B) and C"),
    (Or((And((A, B)), C)), "A and B or C"),
    (And((A, And((B, C)))), "A and (B and C)"),
    (Or((Or((A, B)), C)), "(A or B) or C"),
    (Exists("r", Not(A)), "some r.not A"),
    (Forall("r", And((A, B))), "only r.(A and B)"),
    (And((Exists("r", A), Not(B))), "some r.A and not B"),
])
def test_printer_uses_parentheses_only_where_needed(concept, text: str) -> None:
    assert format_concept(concept) == text
    assert parse_concept(text) == concept


def test_unicode_symbols_mean_the_same_as_keywords() -> None:
    ascii_text = (
        "concept A, B, C\nrole r\nP(r) in [0.1, 0.2]\nP(A) in [0.2, 0.8]\n"
        "B sub A and not some r.A\nP(B | A and not some r.A) in [0.2, 0.8]\n"
        "C equiv (A or top) and only r.bottom\n"
    )
    unicode_text = (
        "concept A, B, C\nrole r\nP(r) ∈ [0.1, 0.2]\nP(A) ∈ [0.2, 0.8]\n"
        "B ⊑ A ⊓ ¬∃r.A\nP(B | A ⊓ ¬∃r.A) ∈ [0.2, 0.8]\n"
        "C ≡ (A ⊔ ⊤) ⊓ ∀r.⊥\n"
    )
    assert logical_axioms(parse(unicode_text)) == logical_axioms(parse(ascii_text))
    assert dumps(parse(unicode_text)) == dumps(parse(ascii_text))


def test_comments_whitespace_and_any_order() -> None:
    scrambled = parse(
        "# the definition comes first, declarations last\n"
        "Desk   equiv Table and\n"
        "   some near.Chair   # a desk is a table near a chair\n"
        "P(near) in [0.2,0.8] P(Table) in [ 0.2 , 0.8 ]\n"
        "\tP(Chair) in [0.2, 0.8]#no space before the comment\n"
        "role near concept Table, Chair,\n    Desk\n"
    )
    ordered = parse(
        "concept Table, Chair, Desk\nrole near\nP(near) in [0.2, 0.8]\n"
        "P(Table) in [0.2, 0.8]\nP(Chair) in [0.2, 0.8]\nDesk equiv Table and some near.Chair\n"
    )
    assert scrambled == ordered
    assert isinstance(scrambled.axioms[1], RoleAssessment)  # `near` is declared only later


def test_header_is_the_ontology_iri() -> None:
    assert parse("ontology <urn:x:y#>\n").iri == "urn:x:y#"
    assert parse("").iri is None


def test_nodes_carry_their_positions() -> None:
    ontology = parse("concept A, B\nrole r\nP(r) in [0, 1]\nP(A) in [0, 1]\n"
                     "B equiv  A and\n  some r.A\n", "f.cralc")
    definition = ontology.definitions["B"]
    body = definition.body
    assert definition.span == Span("f.cralc", 5, 1)
    assert body.operands[0].span == Span("f.cralc", 5, 10)
    exists = body.operands[1]
    assert (exists.span, exists.role_span, exists.filler.span) == (
        Span("f.cralc", 6, 3), Span("f.cralc", 6, 8), Span("f.cralc", 6, 10),
    )
    declaration = ontology.axioms[0]
    assert declaration.name_spans == (Span("f.cralc", 1, 9), Span("f.cralc", 1, 12))


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------


def format_error(text: str, parser=parse) -> str:
    with pytest.raises(OntologyFormatError) as caught:
        parser(text, "f.cralc")
    return str(caught.value)


def test_syntax_error_says_in_words_what_was_expected() -> None:
    assert format_error("concept A\nP(A) in [0.2 0.8]\n") == (
        "f.cralc:2:14: unexpected `0.8`; expected `,`"
    )
    assert format_error("concept A\nA sub  \n\n") == (
        "f.cralc:2:6: unexpected end of input; expected a concept"
    )
    assert format_error("role r\nP(r) in [0.2, 0.8]\nA sub some r A") == (
        "f.cralc:3:14: unexpected `A`; expected `.`"
    )
    assert format_error("concept A\nA sub A )\n") == (
        "f.cralc:2:9: unexpected `)`; expected `and`, `or`, a new statement or end of input"
    )
    assert format_error("concept A\nP(A | A in [0.2, 0.8]\n") == (
        "f.cralc:2:9: unexpected `in`; expected `)`, `and` or `or`"
    )


def test_end_of_input_is_placed_after_the_last_token_not_after_a_comment() -> None:
    assert format_error("concept A\nA sub   # nothing follows\n  # still nothing\n") == (
        "f.cralc:2:6: unexpected end of input; expected a concept"
    )


def test_unexpected_character() -> None:
    assert format_error("concept A\nA sub A $ B\n") == (
        "f.cralc:2:9: unexpected character `$`; expected `and`, `or`, a new statement or "
        "end of input"
    )


def test_every_keyword_is_refused_as_a_name() -> None:
    for keyword in KEYWORDS:
        message = format_error(f"concept {keyword}\n")
        assert message == (
            f"f.cralc:1:9: `{keyword}` is a keyword and cannot be a name; expected a name"
        ), keyword


@pytest.mark.parametrize(("text", "expected"), [
    # `AND` reads as a name, so the parser only fails at the token after it: the report
    # points at AND itself.
    ("concept Room, Door\nrole contains\nRoom equiv Room AND some contains.Door\n",
     "f.cralc:3:17: `AND` is not a keyword: keywords are lowercase: write `and`"),
    ("concept A, B\nA SUB B\n", "f.cralc:2:3: `SUB` is not a keyword: keywords are lowercase: "
                                  "write `sub`"),
    ("concept A\nP(A) IN [0.2, 0.8]\n",
     "f.cralc:2:6: `IN` is not a keyword: keywords are lowercase: write `in`"),
    ("Concept A\n", "f.cralc:1:1: `Concept` is not a keyword: keywords are lowercase: "
                     "write `concept`"),
    ("concept A\nPlace root A\n", "f.cralc:2:1: `Place` is not a keyword: keywords are "
                                    "lowercase: write `place`"),
])
def test_an_uppercase_keyword_is_reported_where_it_is_with_the_lowercase_spelling(
    text: str, expected: str
) -> None:
    assert format_error(text) == expected


@pytest.mark.parametrize(("text", "expected"), [
    ("concept A, B C, D\n", "f.cralc:1:14: missing `,` between `B` and `C`"),
    ("concept A B\n", "f.cralc:1:11: missing `,` between `A` and `B`"),
    ("concept A, B\n  C, D\n", "f.cralc:2:3: missing `,` between `B` and `C`"),
    ("concept A\ndetector labels A B\n", "f.cralc:2:19: missing `,` between `A` and `B`"),
])
def test_a_missing_comma_in_a_list_of_names_is_named(text: str, expected: str) -> None:
    assert format_error(text) == expected


def test_several_syntax_errors_are_reported_resynchronising_at_the_next_statement() -> None:
    text = (
        "concept Room, Door, Table\n"          # 1
        "role contains\n"                      # 2
        "P(contains) in [0.2 0.8]\n"           # 3: missing comma
        "P(Door) in [0.2, 0.8]\n"              # 4: fine
        "Room equiv Door AND\n"                # 5: uppercase keyword
        "    some contains.Table\n"            # 6: (continuation, skipped with line 5)
        "Table sub Door\n"                     # 7: fine
        "P(Table | Door) in [0.2, 0.8\n"       # 8: missing ]
        "Table sub\n"                          # 9: incomplete at the end of the file
    )
    assert format_error(text).splitlines() == [
        "f.cralc:3:21: unexpected `0.8`; expected `,`",
        "f.cralc:5:17: `AND` is not a keyword: keywords are lowercase: write `and`",
        "f.cralc:9:1: unexpected `Table`; expected `]`",
        "f.cralc:9:10: unexpected end of input; expected a concept",
    ]


def test_statements_between_syntax_errors_are_still_checked_for_left_sides() -> None:
    text = "concept A, B\nP(A) in [0.2 0.8]\nA and B sub A\nP(B) in [0.2, 0.8\n"
    assert format_error(text).splitlines() == [
        "f.cralc:2:14: unexpected `0.8`; expected `,`",
        "f.cralc:3:1: left side of an inclusion must be a concept name",
        "f.cralc:4:18: unexpected end of input; expected `]`",
    ]


def test_a_file_of_many_errors_reports_each_once() -> None:
    lines = [f"concept C{i}\nP(C{i}) in [0.2 0.8]" for i in range(50)]
    errors = format_error("\n".join(lines) + "\n").splitlines()
    assert len(errors) == 50
    assert errors[0] == "f.cralc:2:15: unexpected `0.8`; expected `,`"
    assert errors[-1] == "f.cralc:100:16: unexpected `0.8`; expected `,`"


def test_left_sides_must_be_names() -> None:
    text = "concept A, B, C\nA and B equiv C\n  (A or B) sub C\nP(not A) in [0, 1]\n"
    assert format_error(text).splitlines() == [
        "f.cralc:2:1: left side of a definition must be a concept name",
        "f.cralc:3:4: left side of an inclusion must be a concept name",  # the `or`, inside ( )
        "f.cralc:4:3: left side of a probability P(C | D) must be a concept or role name",
    ]


def test_a_second_header_is_an_error() -> None:
    assert format_error("ontology <a:b>\nontology <c:d>\n") == (
        "f.cralc:2:1: a second ontology header (first at f.cralc:1:1)"
    )


def test_parse_concept_reports_errors_in_the_query() -> None:
    with pytest.raises(OntologyFormatError, match=r"^<query>:1:7: unexpected `or`; expected a "
                                                  r"concept$"):
        parse_concept("A and or")
    with pytest.raises(OntologyFormatError, match=r"^<query>:1:6: unexpected end of input"):
        parse_concept("A and")
    assert parse_concept("Office and not some contains.Desk") == And(
        (ConceptName("Office"), Not(some("contains", "Desk")))
    )


def test_absurd_nesting_is_an_error_not_a_crash() -> None:
    with pytest.raises(OntologyFormatError, match="^<query>:1:129: concept expression nested "
                                                  "more than 32 deep"):
        parse_concept("not " * 5000 + "A")
    assert parse_concept("(" * 2000 + "A" + ")" * 2000) == A


def test_nesting_and_size_limits_are_one_rule_for_files_and_queries() -> None:
    deepest = "not " * MAX_CONCEPT_DEPTH + "A"
    assert parse_concept(deepest) == parse_concept(f"({deepest})")
    with pytest.raises(OntologyFormatError, match=r"^<query>:1:129: concept expression nested"):
        parse_concept("not " + deepest)
    text = "concept A, B\nP(A) in [0, 1]\nB equiv not " + deepest + "\n"
    with pytest.raises(OntologyFormatError, match=r"^f:3:137: concept expression nested more"):
        parse(text, "f")
    largest = " or ".join(["A"] * (MAX_CONCEPT_SIZE - 1))  # the names and one 'or'
    assert len(parse_concept(largest).operands) == MAX_CONCEPT_SIZE - 1
    with pytest.raises(OntologyFormatError,
                       match=rf"^<query>:1:1: concept expression of {MAX_CONCEPT_SIZE + 1} "):
        parse_concept(f"not ({largest})")


# ---------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.cralc"
    with pytest.raises(OntologyFormatError, match=f"^{missing}: cannot read: No such file"):
        read(missing)


def test_undecodable_bytes_are_located(tmp_path: Path) -> None:
    path = tmp_path / "latin1.cralc"
    path.write_bytes("concept A\n# café\n".encode("latin-1"))
    with pytest.raises(OntologyFormatError) as caught:
        read(path)
    assert str(caught.value) == (
        f"{path}:2:6: not UTF-8 text: byte 0xe9 cannot be decoded (invalid continuation byte)"
    )


def test_read_positions_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.cralc"
    path.write_text("concept A\n")
    with pytest.raises(OntologyError) as caught:
        read(path)
    assert str(caught.value) == f"{path}:1:9: concept A has no prior: add P(A) in [a, b]"


def test_write_replaces_the_file_atomically(tmp_path: Path) -> None:
    path = tmp_path / "out.cralc"
    path.write_text("old content\n")
    write(default_ontology(), path)
    assert read(path) == default_ontology()
    assert path.read_text() == dumps(default_ontology())
    assert os.listdir(tmp_path) == ["out.cralc"]  # no temporary file left behind


def test_failed_write_leaves_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "out.cralc"
    path.write_text("old content\n")
    unprintable = Ontology(default_ontology().axioms, iri="has a space")
    with pytest.raises(ValueError, match="cannot be written in an ontology header"):
        write(unprintable, path)
    assert path.read_text() == "old content\n"
    assert os.listdir(tmp_path) == ["out.cralc"]
