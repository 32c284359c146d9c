"""Driving the text format's LALR parser token by token: soft keywords, syntax errors that
read like a compiler's, and recovery so that one file reports all its syntax errors.

``ontology.text`` owns the grammar; this module owns how text reaches it:

- **Tokens** are made here, not by lark's lexer, so that the grounding words
  (``place``, ``object``, ``labels``, ..., ``ontology.printer.GROUNDING_WORDS``) are
  keywords only where the parser can take them and names everywhere else: a role or a
  type may still be called ``place``.
- **Messages** say what was expected in words ("a concept", "a new statement", `` `and` ``)
  rather than as terminal names, point at the offending token, and add a hint for the
  usual slips: an uppercase keyword (``AND``), a missing comma in a list of names, a
  keyword used as a name.
- **Recovery**: statements have no terminator, but a new statement normally starts a line
  and its continuation lines are indented. After an error the tokens up to the next line
  that starts a statement (at column 1, or with a statement keyword) are skipped, and
  parsing resumes there. Every statement the error did not touch is still read, so the
  next error is found too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from lark import Lark, Token, Tree
from lark.lexer import PatternStr
from lark.parsers.lalr_analysis import Shift
from lark.parsers.lalr_interactive_parser import InteractiveParser

from ontology.errors import Diagnostic
from ontology.printer import GROUNDING_WORDS, KEYWORDS
from ontology.syntax import Span

#: The regular expressions of the grammar's pattern terminals (ontology.text's grammar).
NAME_PATTERN = r"[A-Za-z_][A-Za-z0-9_]*"
NUMBER_PATTERN = r"-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
IRI_PATTERN = r"<[^<>\s]*>"

#: Statement keywords; with the start of a concept they make "a new statement".
_STATEMENT_WORDS = ("ontology", "concept", "role", "type", "P", "place", "object", "detector",
                    "region", "detection")
_CONCEPT_WORDS = ("(", "not", "some", "only", "top", "bottom")
#: The tokens after which a name continues a list of names (for the missing-comma hint).
_LIST_WORDS = (",", "concept", "role", ":", "labels", "false", "except", "of")


@dataclass(frozen=True)
class _Raw:
    """A token before its type is settled: ``kind`` is word, number, iri, symbol or bad."""

    kind: str
    text: str
    start: int
    line: int
    column: int
    end_line: int
    end_column: int
    end: int
    first_on_line: bool


class Terminals:
    """The terminals of one grammar: which text each keyword and symbol is, by name."""

    def __init__(self, parser: Lark) -> None:
        self.spelling: dict[str, str] = {
            t.name: t.pattern.value for t in parser.terminals if isinstance(t.pattern, PatternStr)
        }
        self.by_text = {text: name for name, text in self.spelling.items()}
        symbols = sorted((t for t in self.by_text if not re.fullmatch(NAME_PATTERN, t)),
                         key=len, reverse=True)
        self.token_pattern = re.compile("|".join([
            r"(?P<space>\s+)", r"(?P<comment>#[^\n]*)", f"(?P<iri>{IRI_PATTERN})",
            f"(?P<number>{NUMBER_PATTERN})", f"(?P<word>{NAME_PATTERN})",
            "(?P<symbol>" + "|".join(map(re.escape, symbols)) + ")", r"(?P<bad>.)",
        ]), re.DOTALL)
        self.statement_start = self._names(_STATEMENT_WORDS + _CONCEPT_WORDS) | {"NAME"}
        self.concept_start = self._names(_CONCEPT_WORDS) | {"NAME"}
        self.list_words = self._names(_LIST_WORDS)

    def _names(self, texts: tuple[str, ...]) -> set[str]:
        return {self.by_text[t] for t in texts if t in self.by_text}

    def expected(self, terminals: set[str]) -> str:
        """What ``terminals`` stand for, in words: `` `,` or a new statement ``."""
        rest = set(terminals)
        groups = []
        for group, words in ((self.statement_start, "a new statement"),
                             (self.concept_start, "a concept")):
            if group <= rest:
                groups.append(words)
                rest -= group
        if "NAME" in rest:
            groups.append("a name")
        spelled = sorted(f"`{self.spelling[t]}`" for t in rest
                         if t in self.spelling and self.spelling[t].isascii())
        patterns = {"NUMBER": "a number", "IRI": "an IRI in <...>"}
        phrases = spelled + [patterns[t] for t in sorted(rest) if t in patterns] + groups
        if "$END" in rest:
            phrases.append("end of input")
        if len(phrases) <= 1:
            return "".join(phrases)
        return ", ".join(phrases[:-1]) + " or " + phrases[-1]


@cache
def _terminals(parser: Lark) -> Terminals:
    return Terminals(parser)


def tokens(text: str, terminals: Terminals) -> list[_Raw]:
    """Every token of ``text`` (spaces and comments dropped), with positions."""
    found: list[_Raw] = []
    line, line_start, last_line = 1, 0, 0
    for match in terminals.token_pattern.finditer(text):
        kind, value, start = match.lastgroup or "bad", match.group(), match.start()
        if kind not in ("space", "comment"):
            end = match.end()
            end_line = line + value.count("\n")
            end_column = end - (text.rfind("\n", 0, end) + 1) + 1
            found.append(_Raw(kind, value, start, line, start - line_start + 1, end_line,
                              end_column, end, last_line != line))
            last_line = line
        newlines = value.count("\n")
        if newlines:
            line += newlines
            line_start = start + value.rfind("\n") + 1
    return found


def parse_tokens(parser: Lark, text: str, source: str, start: str,
                 recover: bool) -> tuple[list[Tree[Token]], list[Diagnostic]]:
    """The parse trees of ``text`` and its syntax errors. With ``recover``, ``text`` is a
    sequence of statements (``start`` parses one), one tree each, and every statement an
    error does not touch is parsed; without, ``text`` is one ``start`` and the first
    error stops."""
    return _Driver(parser, _terminals(parser), source, start, recover).run(text)


class _Driver:
    """Parses one statement at a time.

    Statements have no terminator: a statement ends where the next token cannot continue
    it, which is also where the LALR parser of ``_statement*`` would reduce it, since the
    grammar has no conflicts. Parsing statement by statement keeps every saved state
    small and makes resuming after an error a fresh start.
    """

    def __init__(self, parser: Lark, terminals: Terminals, source: str, start: str,
                 recover: bool) -> None:
        self.parser = parser
        self.terminals = terminals
        self.source = source
        self.start = start
        self.recover = recover
        self.errors: list[Diagnostic] = []

    def run(self, text: str) -> tuple[list[Tree[Token]], list[Diagnostic]]:
        raw = tokens(text, self.terminals)
        trees: list[Tree[Token]] = []
        state, first, recovering = self._fresh(), 0, False
        for index, token in enumerate(raw):
            if recovering:
                if not self._resumes(token):
                    continue
                state, first, recovering = self._fresh(), index, False
            failure = self._feed(state, token)
            if failure is not None and self.recover and index > first and self._can_end(state):
                ended = _copy(state)  # for a message, should the token fail
                trees.append(state.feed_token(_end_token(None)))
                state, first = self._fresh(), index
                again = self._feed(state, token)
                failure = None if again is None else _Failure(token, (ended, state))
            if failure is None:
                continue
            self.errors.append(self._diagnose(failure, raw, index, first))
            if not self.recover:
                return [], self.errors
            recovering = True
            if index > first and self._resumes(token):
                # The statement before this line was incomplete (`[0.2, 0.8` and no `]`):
                # this line may well be a good statement of its own.
                state, first, recovering = self._fresh(), index, False
                self._feed(state, token)
        if not recovering and (first < len(raw) or not self.recover):
            if self._can_end(state):
                trees.append(state.feed_token(_end_token(raw[-1] if raw else None)))
            else:
                self.errors.append(self._diagnose(_Failure(None, (state,)), raw, len(raw), first))
                if not self.recover:
                    return [], self.errors
        return trees, self.errors

    def _resumes(self, token: _Raw) -> bool:
        """Whether parsing may resume at ``token`` after an error: it starts a line, a
        statement can start with it, and the line is not a continuation (indented lines
        are, unless they start with a statement keyword such as ``concept`` or ``P``)."""
        starts = token.column == 1 or token.text in _STATEMENT_WORDS
        return token.first_on_line and starts and self._accepts(self._fresh(), token)

    def _fresh(self) -> InteractiveParser:
        return self.parser.parse_interactive(start=self.start)

    def _can_end(self, state: InteractiveParser) -> bool:
        """Whether the statement in ``state`` is complete: the end of input is accepted."""
        return "$END" in _choices(state) and self._probe(state, _end_token(None))

    @staticmethod
    def _probe(state: InteractiveParser, token: Token) -> bool:
        """Whether ``state`` takes ``token``: the LALR moves on a copy of the state stack
        alone, building no values (as ``ParserState.feed_token`` moves, without them)."""
        conf = state.parser_state.parse_conf
        stack = list(state.parser_state.state_stack)
        is_end = token.type == "$END"
        while True:
            try:
                action, argument = conf.states[stack[-1]][token.type]
            except KeyError:
                return False
            if action is Shift:
                return not is_end
            if argument.expansion:
                del stack[-len(argument.expansion):]
            stack.append(conf.states[stack[-1]][argument.origin.name][1])
            if is_end and stack[-1] == conf.end_state:
                return True

    def _typed(self, token: _Raw, state: InteractiveParser) -> Token | None:
        """The lark token that ``token`` is where ``state`` stands (None: a bad character)."""
        kind = {"number": "NUMBER", "iri": "IRI"}.get(token.kind)
        if token.kind == "word":
            keyword = self.terminals.by_text.get(token.text)
            if keyword is None or (token.text not in KEYWORDS and token.text in GROUNDING_WORDS
                                   and keyword not in _choices(state)
                                   and "NAME" in _choices(state)):
                kind = "NAME"
            else:
                kind = keyword
        elif token.kind == "symbol":
            kind = self.terminals.by_text[token.text]
        if kind is None:
            return None
        return Token(kind, token.text, token.start, token.line, token.column, token.end_line,
                     token.end_column, token.end)

    def _feed(self, state: InteractiveParser, token: _Raw) -> _Failure | None:
        """Feed ``token`` to ``state`` if it takes it; else leave ``state`` as it was."""
        typed = self._typed(token, state)
        if typed is None or not self._probe(state, typed):
            return _Failure(token, (state,))
        state.feed_token(typed)
        return None

    def _accepts(self, state: InteractiveParser, token: _Raw) -> bool:
        typed = self._typed(token, state)
        return typed is not None and self._probe(state, typed)

    # -- messages ---------------------------------------------------------------------------
    def _diagnose(self, failure: _Failure, raw: list[_Raw], index: int,
                  statement_start: int) -> Diagnostic:
        """The diagnostic of a failure at ``raw[index]`` (``index == len(raw)``: the end)."""
        expected = self.terminals.expected(failure.expected())
        found = failure.token
        previous = raw[index - 1] if index > 0 else None
        for suspect in (found, previous):
            hint = _uppercase_keyword(suspect)
            if suspect is not None and hint:
                return self._at(suspect, hint)
        comma = self._missing_comma(raw, index, statement_start)
        if comma:
            return comma
        if found is None:
            # Just after the last token (comments and spaces after it do not count).
            line, column = (previous.end_line, previous.end_column) if previous else (1, 1)
            return Diagnostic(Span(self.source, line, column),
                              f"unexpected end of input; expected {expected}")
        if found.kind == "bad":
            return self._at(found, f"unexpected character `{found.text}`; expected {expected}")
        only_names = "NAME" in failure.expected() and not (
            self.terminals.concept_start <= failure.expected())
        if found.text in KEYWORDS and only_names:
            return self._at(found, f"`{found.text}` is a keyword and cannot be a name; "
                                   f"expected {expected}")
        return self._at(found, f"unexpected `{found.text}`; expected {expected}")

    def _missing_comma(self, raw: list[_Raw], index: int,
                       statement_start: int) -> Diagnostic | None:
        """``concept A, B C``: C was taken for the start of a statement, which then failed
        at its second token; B ended a list of names."""
        if index != statement_start + 1 or statement_start < 2:
            return None
        first, before, opener = raw[statement_start], raw[statement_start - 1], \
            raw[statement_start - 2]
        found = raw[index] if index < len(raw) else None
        continues_list = found is None or found.text == "," or found.kind == "word"
        if (first.kind == "word" and before.kind == "word" and continues_list
                and self.terminals.by_text.get(opener.text) in self.terminals.list_words):
            return self._at(first, f"missing `,` between `{before.text}` and `{first.text}`")
        return None

    def _at(self, token: _Raw, message: str) -> Diagnostic:
        return Diagnostic(Span(self.source, token.line, token.column), message)


@dataclass(frozen=True)
class _Failure:
    """Where the parser stopped (None: at the end of input) and the states that could not
    take that token: the statement's, and the next statement's when the token could
    neither continue the one nor start the other."""

    token: _Raw | None
    states: tuple[InteractiveParser, ...]

    def expected(self) -> set[str]:
        """The terminals those states take. (lark's own report lists the merged LALR
        state's lookaheads, some of which would fail too; ``accepts`` tries each.)"""
        return set().union(*(_accepts(state) for state in self.states))


# lark's InteractiveParser has no annotations: its three calls used here, typed.


def _choices(state: InteractiveParser) -> dict[str, object]:
    """The terminals and rules the parser state has an action for."""
    choices: dict[str, object] = state.choices()  # type: ignore[no-untyped-call]
    return choices


def _accepts(state: InteractiveParser) -> set[str]:
    """The terminals the parser state takes (each tried on a copy)."""
    accepted: set[str] = state.accepts()  # type: ignore[no-untyped-call]
    return accepted


def _copy(state: InteractiveParser) -> InteractiveParser:
    """A copy that shares the values (parse trees nobody changes afterwards)."""
    copied: InteractiveParser = state.copy(  # type: ignore[no-untyped-call]
        deepcopy_values=False)
    return copied


def _uppercase_keyword(token: _Raw | None) -> str | None:
    """The hint for ``AND`` or ``Sub``: a name that is a keyword in other letters."""
    if token is None or token.kind != "word":
        return None
    lower = token.text.lower()
    if lower != token.text and (lower in KEYWORDS or lower in GROUNDING_WORDS):
        return f"`{token.text}` is not a keyword: keywords are lowercase: write `{lower}`"
    return None


def _end_token(last: _Raw | None) -> Token:
    if last is None:
        return Token("$END", "", 0, 1, 1, 1, 1, 0)
    return Token("$END", "", last.end, last.end_line, last.end_column, last.end_line,
                 last.end_column, last.end)
