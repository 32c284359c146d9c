"""The query language of the service: ``P(C | region N)`` and friends.

    query     := "P" "(" concept "|" condition ")" [ "map" MAP_ID ]
    condition := "region" INT | "pose" INT | "objects" LABEL "=" INT ("," LABEL "=" INT)*

``concept`` is any concept expression of the ontology language (``ontology.parse_concept``,
within the language's depth and size limits); it ends at the last ``|`` followed by a
condition keyword, which no concept expression contains. Counts and labels are bounded as
in the JSON API (``api.service.limits``). Every syntax error carries the 1-based column
where it was found.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

from api.service.errors import ServiceError
from api.service.limits import MAX_INDEX_DIGITS, MAX_LABELS, MAX_OBJECT_COUNT
from ontology import parse_concept
from ontology.errors import InputError, OntologyError
from ontology.syntax import Concept

MAP_ID_PATTERN = r"^[a-z0-9][a-z0-9_-]{0,63}$"
_MAP_ID = re.compile(r"[a-z0-9][a-z0-9_-]{0,63}")
_CONDITION_START = re.compile(r"\|\s*(?=(?:region|pose|objects)\b)")
_LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_INTEGER = re.compile(r"[0-9]+")
_WORD = re.compile(r"\S+")
_KEYWORD = re.compile(r"(?:region|pose|objects)\b")
_MAP_KEYWORD = re.compile(r"map\b")
_MAX_INDEX = 10**MAX_INDEX_DIGITS - 1


class QuerySyntaxError(ServiceError, InputError):
    """A query that does not parse; ``column`` is 1-based in the query text."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(f"column {column}: {message}")
        self.message = message
        self.column = column


@dataclass(frozen=True)
class RegionCondition:
    region: int


@dataclass(frozen=True)
class PoseCondition:
    pose: int


@dataclass(frozen=True)
class ObjectsCondition:
    """Object counts given directly, e.g. ``objects Chair=2,Table=1``."""

    counts: tuple[tuple[str, int], ...]


Condition = RegionCondition | PoseCondition | ObjectsCondition


@dataclass(frozen=True)
class Query:
    text: str
    concept: Concept
    concept_text: str
    condition: Condition
    map_id: str | None


@lru_cache(maxsize=1024)
def parse_query(text: str) -> Query:
    """Parse a query; raises ``QuerySyntaxError`` naming the column that fails.

    A service sees the same few query texts again and again, and a ``Query`` is
    immutable, so the parse of each recent text is kept (errors are not)."""
    return _Parser(text).query()


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0

    # -- scanning helpers ------------------------------------------------------
    def fail(self, message: str, pos: int | None = None) -> QuerySyntaxError:
        return QuerySyntaxError(message, (self.pos if pos is None else pos) + 1)

    def skip_space(self) -> None:
        while self.pos < len(self.text) and self.text[self.pos].isspace():
            self.pos += 1

    def found(self) -> str:
        """What stands at the current position, for error messages."""
        match = _WORD.match(self.text, self.pos)
        return f"{match.group()[:20]!r}" if match else "the end of the query"

    def expect(self, literal: str) -> None:
        self.skip_space()
        if not self.text.startswith(literal, self.pos):
            raise self.fail(f"expected {literal!r}, found {self.found()}")
        self.pos += len(literal)

    def token(self, pattern: re.Pattern[str], what: str) -> str:
        self.skip_space()
        match = pattern.match(self.text, self.pos)
        if not match:
            raise self.fail(f"expected {what}, found {self.found()}")
        self.pos = match.end()
        return match.group()

    def integer(self, what: str, maximum: int) -> int:
        """A non-negative integer up to ``maximum`` (compared digit by digit first, so an
        absurd one is never even converted)."""
        self.skip_space()
        start = self.pos
        digits = self.token(_INTEGER, what).lstrip("0") or "0"
        if len(digits) > len(str(maximum)) or int(digits) > maximum:
            shown = digits if len(digits) <= 12 else digits[:12] + "..."
            raise self.fail(f"{what} {shown} is over the limit of {maximum}", start)
        return int(digits)

    # -- grammar -----------------------------------------------------------------
    def query(self) -> Query:
        self.expect("P")
        self.expect("(")
        concept_text, concept = self.concept()
        condition = self.condition()
        self.expect(")")
        map_id = self.map_clause()
        self.skip_space()
        if self.pos < len(self.text):
            raise self.fail(f"unexpected {self.found()} after the query")
        return Query(self.text, concept, concept_text.strip(), condition, map_id)

    def concept(self) -> tuple[str, Concept]:
        start = self.pos
        splits = list(_CONDITION_START.finditer(self.text, start))
        if not splits:
            bar = self.text.find("|", start)
            if bar >= 0:
                self.pos = bar + 1
                self.skip_space()
                raise self.fail(
                    "expected 'region N', 'pose K' or 'objects Label=count,...' after '|', "
                    f"found {self.found()}"
                )
            raise self.fail("expected '|' and a condition (region N, pose K or objects ...)",
                            len(self.text))
        bar = splits[-1].start()
        concept_text = self.text[start:bar]
        if not concept_text.strip():
            raise self.fail("expected a concept before '|'", bar)
        try:
            concept = parse_concept(concept_text, "<query>")
        except OntologyError as error:
            raise self._concept_error(error, start) from error
        self.pos = bar + 1
        return concept_text, concept

    def _concept_error(self, error: OntologyError, start: int) -> QuerySyntaxError:
        """Re-anchor the concept parser's first diagnostic at a column of the query."""
        first = error.diagnostics[0] if error.diagnostics else None
        if first is None or first.span is None or first.span.line != 1:
            return self.fail(f"bad concept: {error}", start)
        return QuerySyntaxError(f"bad concept: {first.message}", start + first.span.column)

    def condition(self) -> Condition:
        keyword = self.token(_KEYWORD, "region, pose or objects")
        if keyword == "region":
            return RegionCondition(self.integer("region number", _MAX_INDEX))
        if keyword == "pose":
            return PoseCondition(self.integer("pose index", _MAX_INDEX))
        counts = dict([self.count()])
        while self.peek(","):
            self.expect(",")
            self.skip_space()
            start = self.pos
            label, count = self.count()
            if label in counts:
                raise self.fail(f"object label {label} is given twice", start)
            if len(counts) == MAX_LABELS:
                raise self.fail(f"more than {MAX_LABELS} object labels", start)
            counts[label] = count
        return ObjectsCondition(tuple(counts.items()))

    def count(self) -> tuple[str, int]:
        label = self.token(_LABEL, "an object label")
        self.expect("=")
        return label, self.integer(f"count of {label}", MAX_OBJECT_COUNT)

    def peek(self, literal: str) -> bool:
        self.skip_space()
        return self.text.startswith(literal, self.pos)

    def map_clause(self) -> str | None:
        self.skip_space()
        if not _MAP_KEYWORD.match(self.text, self.pos):
            return None
        self.pos += len("map")
        return self.token(_MAP_ID, "a map id (lowercase letters, digits, '-' or '_')")
