"""The normalisation pass: a sentence as a guide says it -> the few tokens the grammar reads.

Words are split with their spans; contractions are expanded ("here's" -> here is);
discourse markers, fillers, adverbs and tags are dropped ("okay, so this is um the
kitchen, okay?" -> this is the kitchen), their spans kept; multi-word phrases become
one token each (a relation phrase such as "a couple of doors down", an opening such
as "here we have"). What no one-floor map can hold ("upstairs"), what points with a
gesture ("over there"), questions and routes are refused here, each with its column.
Why: docs/design.md §7.1.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from mapping.language import phrases
from mapping.language.errors import DescriptionError
from mapping.language.phrases import RelationPhrase


@dataclass(frozen=True)
class Word:
    """A word of the sentence: lowercased ``word``, the ``surface`` as written, its span."""

    word: str
    surface: str
    start: int
    end: int

    @property
    def column(self) -> int:
        return self.start + 1


@dataclass(frozen=True)
class Token:
    """What the grammar reads: a ``kind`` (a terminal of the grammar), the words it is
    made of and what it means (``value``: a ``RelationPhrase``, a subject's words, ...)."""

    kind: str
    words: tuple[Word, ...]
    value: Any = None

    @property
    def column(self) -> int:
        return self.words[0].column

    @property
    def text(self) -> str:
        return " ".join(word.surface for word in self.words)


@dataclass(frozen=True)
class Normalised:
    """The tokens of a sentence and the words dropped on the way (with their spans)."""

    text: str
    tokens: tuple[Token, ...]
    dropped: tuple[Word, ...]


_WORD = re.compile(
    "|".join(re.escape(a) for a in phrases.ABBREVIATIONS)
    + r"|\w+(?:[.'\-]\w+)*'?|[,;:?!.…—–\-]", re.IGNORECASE)
_PUNCTUATION = frozenset(",;:?!.…—–-")
_END_PUNCTUATION = frozenset(".!…")
_COMMA_LIKE = frozenset(",—–-")


def normalise(text: str) -> Normalised:
    """The tokens of ``text``; ``DescriptionError`` (with the column) for what no
    description can be: an unknown character, a question, a route, another floor."""
    clean = text.replace("\u2019", "'").replace("\u2018", "'")  # same length: columns stay
    words = _expanded(_split(text, clean))
    dropped: list[Word] = []
    words = _without_ending(text, words, dropped)
    words = _without_markers(words, dropped)
    words = _without_fillers(words, dropped)
    if not [w for w in words if w.word not in _PUNCTUATION]:
        raise DescriptionError(text, len(text) + 1, "there is no description here: say what a "
                               "place is ('this is the kitchen') or where it is ('the kitchen "
                               "is on your left')", "chit-chat")
    _refuse_sentence_breaks(text, words)
    _refuse_by_first_word(text, words)
    tokens = _articles(_commas(_categorised(text, words)))
    return Normalised(text, tuple(tokens), tuple(sorted(dropped, key=lambda w: w.start)))


def _split(text: str, clean: str) -> list[Word]:
    words, position = [], 0
    for match in _WORD.finditer(clean):
        gap = clean[position:match.start()]
        if gap.strip():
            offset = position + len(gap) - len(gap.lstrip())
            raise DescriptionError(text, offset + 1, f"unexpected character {text[offset]!r}")
        words.append(Word(match.group().lower(), match.group(),
                          match.start(), match.end()))
        position = match.end()
    rest = clean[position:]
    if rest.strip():
        offset = position + len(rest) - len(rest.lstrip())
        raise DescriptionError(text, offset + 1, f"unexpected character {text[offset]!r}")
    return words


def _expanded(words: Iterable[Word]) -> list[Word]:
    """Contractions as their words, each with the contraction's span."""
    out = []
    for word in words:
        for part in phrases.CONTRACTIONS.get(word.word, (word.word,)):
            out.append(Word(part, word.surface, word.start, word.end))
    return out


def _without_ending(text: str, words: list[Word], dropped: list[Word]) -> list[Word]:
    """Drop final punctuation and tags; a final "?" that is not a tag's is a question."""
    question = None
    while words and words[-1].word in _PUNCTUATION and words[-1].word not in _COMMA_LIKE:
        if words[-1].word == "?":
            question = words[-1]
        elif words[-1].word not in _END_PUNCTUATION:
            break
        dropped.append(words.pop())
    tag_end = _match_back(words, _table("tags"))
    if tag_end is not None and tag_end > 0 and (
            words[tag_end - 1].word in _COMMA_LIKE or len(words) - tag_end > 1
            or words[-1].word == "too"):
        dropped.extend(words[tag_end:])
        words = words[:tag_end]
        while words and words[-1].word in _COMMA_LIKE:
            dropped.append(words.pop())
        question = None
    if question is not None:
        raise DescriptionError(text, question.column, "a question, not a description: "
                               "tell me what a place is or where it is", "question")
    return words


def _without_markers(words: list[Word], dropped: list[Word]) -> list[Word]:
    """Drop the discourse markers a sentence starts with ("okay, so, um, ...")."""
    markers = _table("markers")
    while words:
        if words[0].word in _COMMA_LIKE:
            dropped.append(words.pop(0))
            continue
        end = _match_at(words, 0, markers)
        if end is None:
            break
        needs_comma = end == 1 and words[0].word in phrases.MARKERS_NEEDING_COMMA
        if needs_comma and not (end < len(words) and words[end].word in _COMMA_LIKE):
            break
        dropped.extend(words[:end])
        words = words[end:]
    return words


def _without_fillers(words: list[Word], dropped: list[Word]) -> list[Word]:
    """Drop fillers anywhere (a participle only as a verb: ``_names_a_noun``), and
    "right"/"there"/"over" that only point at what follows."""
    fillers, out, i = _table("fillers"), [], 0
    while i < len(words):
        end = _match_at(words, i, fillers)
        if end == i + 1 and words[i].word in phrases.PARTICIPLES and _names_a_noun(words, i):
            end = None
        following = words[i + 1].word if i + 1 < len(words) else None
        before = words[i - 1].word if i > 0 else None
        pointing_only = ((words[i].word in ("right", "there")
                          and following in phrases.INTENSIFIER_TRIGGERS
                          and not (words[i].word == "right" and before in _SIDE_OPENERS))
                         or (words[i].word == "over" and following in phrases.OVER_BEFORE))
        if end is None and pointing_only:
            end = i + 1
        if end is None:
            out.append(words[i])
            i += 1
        else:
            dropped.extend(words[i:end])
            i = end
    return out


def _names_a_noun(words: list[Word], i: int) -> bool:
    """Whether the participle at ``i`` is part of a name ("the sitting room"): what
    follows it, past other fillers, is a word that starts no location and no punctuation."""
    fillers, j = _table("fillers"), i + 1
    while j < len(words) and (end := _match_at(words, j, fillers)) is not None:
        j = end
    return (j < len(words) and words[j].word not in _PUNCTUATION
            and words[j].word not in phrases.INTENSIFIER_TRIGGERS
            and words[j].word not in ("right", "here", "there"))


_SIDE_OPENERS = frozenset({"the", "your", "my", "our", "on", "to"})
"""Words after which "right" is a side ("on the right"), not an intensifier."""


def _refuse_sentence_breaks(text: str, words: Sequence[Word]) -> None:
    for word in words:
        if word.word in _PUNCTUATION and word.word not in _COMMA_LIKE:
            raise DescriptionError(text, word.column, "one description at a time: the "
                                   f"sentence goes on after {word.surface!r}")


def _refuse_by_first_word(text: str, words: Sequence[Word]) -> None:
    first = words[0]
    if first.word in phrases.QUESTION_WORDS:
        raise DescriptionError(text, first.column, "a question, not a description: tell me "
                               "what a place is or where it is", "question")
    if first.word in phrases.ROUTE_WORDS:
        raise DescriptionError(text, first.column, f"{first.surface!r} starts a route or a "
                               "request; a description says what a place is or where it is",
                               "route")
    if _match_at(words, 0, _table("pointing starts")) is not None:
        raise DescriptionError(text, first.column, _POINTING, "pointing")


_POINTING = ("this points at something with a gesture the robot cannot see: say where it "
             "is ('on your left', 'behind you', 'next to the kitchen')")


# -- the main pass: phrases as tokens ---------------------------------------------------
def _categorised(text: str, words: list[Word]) -> list[Token]:
    tokens: list[Token] = []
    i = 0
    if words:
        opening = _opening(words)
        if opening is not None:
            tokens.append(opening)
            i = len(opening.words)
    while i < len(words):
        token = _phrase_at(text, words, i, tokens[-1] if tokens else None)
        tokens.append(token)
        if token.value == _COPULA_FOLLOWS:
            word = words[i]
            tokens.append(Token("COP", (Word("is", word.surface[-2:], word.end - 2,
                                             word.end),)))
            i += 1
        else:
            i += len(token.words)
    return tokens


def _phrase_at(text: str, words: list[Word], i: int, previous: Token | None) -> Token:
    """The longest phrase starting at word ``i`` (a word of its own when none matches)."""
    word = words[i]
    if word.word in _COMMA_LIKE:
        return Token("COMMA", (word,))
    best: tuple[int, str, Any] | None = None
    for kind, table in _tables():
        end = _match_at(words, i, table)
        if end is not None and (best is None or end > best[0]):
            best = (end, kind, table.value_of(words, i, end))
    if best is not None:
        end, kind, value = best
        if kind == "FLOOR":
            span = " ".join(w.surface for w in words[i:end])
            raise DescriptionError(text, word.column, f"the map is of one floor: {span!r} "
                                   "cannot be placed on it", "floor")
        if kind == "POINTING":
            raise DescriptionError(text, word.column, _POINTING, "pointing")
        if kind == "REL":
            return Token(_relation_kind(value), tuple(words[i:end]), value)
        return Token(kind, tuple(words[i:end]), value)
    if previous is not None and previous.kind in ("REL_LANDMARK", "FROM", "REL_TWO", "AND"):
        end = _match_at(words, i, _table("robot"))
        if end is not None:
            return Token("ROBOT", tuple(words[i:end]))
    if word.word in ("from", "to") and previous is not None and previous.kind == "REL_OPTIONAL":
        return Token("FROM", (word,))
    if word.word == "here":
        return Token("HERE", (word,))
    if word.word == "there" and i == len(words) - 1:
        raise DescriptionError(text, word.column, _POINTING, "pointing")
    if word.word == "and":
        return Token("AND", (word,))
    possessive = word.word.endswith("'s") and word.word not in phrases.CONTRACTIONS
    if possessive and i + 1 < len(words) and _starts_location(words, i + 1):
        stem = Word(word.word[:-2], word.surface[:-2], word.start, word.end - 2)
        return Token("WORD", (stem,), _COPULA_FOLLOWS)
    return Token("WORD", (word,))


_COPULA_FOLLOWS = "'s is a copula"


def _starts_location(words: list[Word], i: int) -> bool:
    """Whether a relation phrase or "here" starts at word ``i`` ("the kitchen's on ...")."""
    if words[i].word == "here":
        return True
    return any(_match_at(words, i, table) is not None for kind, table in _tables()
               if kind in ("REL", "FLOOR", "POINTING"))


def _relation_kind(phrase: RelationPhrase) -> str:
    return {"robot": "REL_ROBOT", "landmark": "REL_LANDMARK", "optional": "REL_OPTIONAL",
            "two": "REL_TWO"}[phrase.follows]


def _opening(words: list[Word]) -> Token | None:
    """The token of a sentence's opening: "this is", "we are in", "this room is called"."""
    for kind, table in (("NAMING", _table("naming")), ("EGO", _table("ego"))):
        end = _match_at(words, 0, table)
        if end is not None:
            subject: tuple[str, ...] = ()
            if kind == "NAMING" and words[end - 1].word == "this":
                end, subject = _naming_subject(words, end)
            return Token(kind, tuple(words[:end]), subject)
    if words[0].word != "this":
        return None
    for kind, table in (("NAMING", _table("subject naming")), ("EGO", _table("subject ego"))):
        for i in range(2, min(len(words), 8)):
            end = _match_at(words, i, table)
            if end is not None and not any(w.word in _PUNCTUATION for w in words[1:i]):
                return Token(kind, tuple(words[:end]), tuple(w.word for w in words[1:i]))
    return None


def _naming_subject(words: list[Word], end: int) -> tuple[int, tuple[str, ...]]:
    """After "we call this": the words up to the name ("room" of "we call this room the
    Cave"), up to its article, else one word when the name follows it."""
    rest = [w.word for w in words[end:]]
    for k, word in enumerate(rest):
        if word in phrases.ARTICLES:
            return end + k, tuple(rest[:k])
    if len(rest) >= 2:
        return end + 1, (rest[0],)
    return end, ()


def _commas(tokens: list[Token]) -> list[Token]:
    """Keep a comma only where it stands for the verb ("on your right, the copy room")."""
    kept = []
    for k, token in enumerate(tokens):
        following = tokens[k + 1].kind if k + 1 < len(tokens) else None
        if token.kind == "COMMA" and following != "WORD":
            continue
        kept.append(token)
    return kept


def _articles(tokens: list[Token]) -> list[Token]:
    """Articles and quantifiers that open a noun phrase become DET ("room A" keeps its A)."""
    out: list[Token] = []
    i = 0
    while i < len(tokens):
        token = tokens[i]
        opens = token.kind == "WORD" and (not out or out[-1].kind not in ("WORD", "DET"))
        if opens:
            length = _quantifier_length(tokens, i)
            if length:
                words = tuple(w for t in tokens[i:i + length] for w in t.words)
                out.append(Token("DET", words))
                i += length
                continue
        out.append(token)
        i += 1
    return out


_QUANTIFIERS = (("a", "couple", "of"), ("a", "few"), ("a", "lot", "of"), ("lots", "of"),
                ("a", "number", "of"), ("a", "couple"))


def _quantifier_length(tokens: list[Token], i: int) -> int:
    """How many WORD tokens at ``i`` are an article or quantifier before another word."""
    words = []
    for token in tokens[i:i + 4]:
        if token.kind != "WORD":
            break
        words.append(token.words[0].word)
    for quantifier in _QUANTIFIERS:
        n = len(quantifier)
        if tuple(words[:n]) == quantifier and len(words) > n:
            return n
    if not words or len(words) < 2:
        return 0
    if words[0] in phrases.ARTICLES or words[0] in phrases.NUMBERS and words[0] != "one":
        return 1
    return 0


# -- phrase tables ----------------------------------------------------------------------
class _Table:
    """A set of patterns compiled to a trie, with what a match means (``value_of``)."""

    def __init__(self, patterns: Iterable[tuple[str, Any]]) -> None:
        self.trie: dict = {}
        for pattern, value in patterns:
            for sequence in phrases.expand(pattern):
                node = self.trie
                for element in sequence:
                    node = node.setdefault(element, {})
                node.setdefault(None, value)

    def value_of(self, words: Sequence[Word], start: int, end: int) -> Any:
        value, count = self._walk(words, start, self.trie, end)
        if isinstance(value, RelationPhrase) and count is not None and value.count is None:
            return RelationPhrase(value.relation, value.follows, count)
        return value

    def _walk(self, words: Sequence[Word], i: int, node: dict, end: int
              ) -> tuple[Any, int | None]:
        """The value at a match ending at ``end``, and any count read on the way."""
        if i == end and None in node:
            return node[None], None
        for step, count, child in _moves(words, i, node):
            if i + step <= end:
                found, inner = self._walk(words, i + step, child, end)
                if found is not None:
                    return found, count if count is not None else inner
        return None, None


_SLOTS = ("<num>", "<ord>", "<path>")


def _number_words() -> dict[str, list[tuple[tuple[str, ...], int]]]:
    """The counts of ``phrases.NUMBERS`` by their first word."""
    by_first: dict[str, list[tuple[tuple[str, ...], int]]] = {}
    for key, value in phrases.NUMBERS.items():
        words = tuple(key.split("_"))
        by_first.setdefault(words[0], []).append((words, value))
    return by_first


_NUMBER_WORDS = _number_words()


def _moves(words: Sequence[Word], i: int, node: dict) -> list[tuple[int, int | None, dict]]:
    """(words taken, count read, child) for every way to go on from ``node`` at ``i``."""
    if i >= len(words):
        return []
    moves: list[tuple[int, int | None, dict]] = []
    literal = node.get(words[i].word)
    if literal is not None:
        moves.append((1, None, literal))
    for slot in _SLOTS:
        child = node.get(slot)
        if child is not None:
            moves += [(step, count, child) for step, count in _slot_steps(words, i, slot)]
    return moves


def _slot_steps(words: Sequence[Word], i: int, slot: str) -> list[tuple[int, int | None]]:
    """How many words a slot can take at ``i``, with the count it reads."""
    word = words[i].word
    if slot == "<num>":
        steps: list[tuple[int, int | None]] = [
            (len(key), value) for key, value in _NUMBER_WORDS.get(word, ())
            if tuple(w.word for w in words[i:i + len(key)]) == key]
        if word.isdigit() and 0 < int(word) <= 20:
            steps.append((1, int(word)))
        return steps
    if slot == "<ord>":
        return [(1, phrases.ORDINALS[word])] if word in phrases.ORDINALS else []
    if word not in ("the", "this", "that"):  # <path>
        return []
    return [(k + 1, None) for k in range(1, 5)
            if i + k < len(words) and words[i + k].word in phrases.PATH_WORDS
            and all(w.word.isalpha() and w.word not in phrases.PATH_WORDS
                    for w in words[i + 1:i + k])]


def _match_at(words: Sequence[Word], start: int, table: _Table) -> int | None:
    """The end of the longest match of ``table`` at ``start``, or None."""
    best = None
    stack = [(start, table.trie)]
    while stack:
        i, node = stack.pop()
        if None in node and i > start and (best is None or i > best):
            best = i
        stack += [(i + step, child) for step, _, child in _moves(words, i, node)]
    return best


def _match_back(words: list[Word], table: _Table) -> int | None:
    """The start of the longest match of ``table`` ending the sentence, or None."""
    for start in range(max(0, len(words) - 4), len(words)):
        if _match_at(words, start, table) == len(words):
            return start
    return None


_PATTERNS = {
    "markers": (phrases.MARKERS,), "fillers": (phrases.FILLERS,), "tags": (phrases.TAGS,),
    "pointing starts": phrases.POINTING_STARTS, "robot": (phrases.ROBOT_WORDS,),
    "ego": phrases.EGO_INTROS, "naming": phrases.NAMING_INTROS,
    "subject ego": phrases.SUBJECT_EGO, "subject naming": phrases.SUBJECT_NAMING,
}
"""The pattern tables of the passes, by name (each a set of patterns meaning "matched")."""
_MAIN = (("FLOOR", phrases.FLOOR_PHRASES), ("POINTING", phrases.POINTING_PHRASES),
         ("COP", phrases.COPULAS), ("THERE_IS", phrases.THERE_IS), ("FIND", phrases.FIND))
"""The token kinds of the main pass besides relation phrases, and their patterns."""


@cache
def _table(name: str) -> _Table:
    return _Table((pattern, True) for pattern in _PATTERNS[name])


@cache
def _tables() -> tuple[tuple[str, _Table], ...]:
    """The main pass's tables: relation phrases (meaning a ``RelationPhrase``), then the
    others."""
    return (("REL", _Table(phrases.RELATION_PHRASES)),
            *((kind, _Table((pattern, True) for pattern in patterns))
              for kind, patterns in _MAIN))
