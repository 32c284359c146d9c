"""The grammar of descriptions, over the tokens of the normalisation pass.

``parse`` normalises a sentence (``mapping.language.normaliser``: markers, fillers and
adverbs dropped, phrases as single tokens) and reads the tokens with a small LALR grammar:
egocentric forms ("this is NP", "we are in NP", "NP is here", "this room is called NP"),
allocentric ones ("NP is REL...", "there is NP REL...", "you'll find NP REL...") with one or
more relation phrases (joined by "and" or not), inverted ones ("REL... is NP", "on your
right, NP") and "the room REL... is NP". A sentence is read exactly or refused with the
column where reading failed (``DescriptionError``), never guessed at. Every form:
docs/design.md §7.1.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import cache

import lark
from lark.common import LexerConf
from lark.lexer import Lexer

from mapping.language.errors import DescriptionError
from mapping.language.normaliser import Token, normalise
from mapping.language.phrases import RelationPhrase
from mapping.language.sentences import Allocentric, Egocentric, Located, Phrase, Sentence

GRAMMAR = r"""
start: ego | naming | here | located | there | find | inverted | pointed

ego: EGO np
naming: NAMING np
here: np COP HERE
located: np COP _rels
there: THERE_IS np _rels
find: FIND np _rels
inverted: _rels (COP | THERE_IS | FIND | COMMA) np
pointed: np _rels COP np

_rels: rel (AND? rel)*
rel: REL_ROBOT                        -> robot
   | REL_LANDMARK landmark            -> landmark
   | REL_OPTIONAL (FROM landmark)?    -> optional
   | REL_TWO landmark AND landmark    -> two

landmark: ROBOT | HERE | np
np: DET? WORD+

%declare EGO NAMING COP HERE THERE_IS FIND COMMA REL_ROBOT REL_LANDMARK REL_OPTIONAL
%declare REL_TWO FROM AND ROBOT DET WORD
"""

_EXPECTED = {
    "WORD": "a place (such as 'the kitchen')", "DET": "a place (such as 'the kitchen')",
    "COP": "'is'", "THERE_IS": "'there is'", "FIND": "'you'll find'",
    "REL_ROBOT": "where it is (such as 'on your left', 'next to the kitchen')",
    "REL_LANDMARK": "where it is (such as 'on your left', 'next to the kitchen')",
    "REL_OPTIONAL": "where it is (such as 'on your left', 'next to the kitchen')",
    "REL_TWO": "where it is (such as 'on your left', 'next to the kitchen')",
    "HERE": "'here'", "ROBOT": "'you'", "FROM": "'from'", "AND": "'and'", "COMMA": "','",
    "EGO": "'this is'", "NAMING": "'this is called'", "$END": "the end",
}


def parse(text: str) -> Sentence:
    """Read one description; ``DescriptionError`` (with the column) when it is not one."""
    tokens = normalise(text).tokens
    try:
        tree = _parser().parse(tokens)
    except lark.UnexpectedToken as error:
        raise _token_error(text, tokens, error) from error
    sentence = tree.children[0]
    assert isinstance(sentence, lark.Tree), "the start rule holds one sentence rule"
    return _sentence(tokens, sentence)


class _TokenLexer(Lexer):
    """Hands the normaliser's tokens to lark; each carries its index as ``start_pos``."""

    def __init__(self, lexer_conf: LexerConf) -> None:
        pass

    def lex(self, data: Sequence[Token]) -> Iterator[lark.Token]:  # type: ignore[override]
        for index, token in enumerate(data):
            yield lark.Token(token.kind, token.text, start_pos=index, line=1,
                             column=token.column)


@cache
def _parser() -> lark.Lark:
    return lark.Lark(GRAMMAR, parser="lalr", lexer=_TokenLexer)


def _token_error(text: str, tokens: Sequence[Token], error: lark.UnexpectedToken
                 ) -> DescriptionError:
    expected = sorted({_EXPECTED[name] for name in error.interactive_parser.accepts()
                       if name in _EXPECTED})
    wanted = " or ".join(expected) if expected else "the end"
    if error.token.type == "$END":
        return DescriptionError(text, len(text) + 1, f"the sentence ended early; expected "
                                f"{wanted}")
    token = _token_of(tokens, error.token)
    return DescriptionError(text, token.column, f"unexpected {token.text!r}; expected {wanted}")


def _sentence(tokens: Sequence[Token], tree: lark.Tree) -> Sentence:
    phrases = [_phrase(tokens, child) for child in _subtrees(tree, "np")]
    kind = str(tree.data)
    if kind in ("ego", "naming", "here"):
        opening = _token_of(tokens, tree.children[0]) if kind != "here" else None
        subject = tuple(opening.value) if opening is not None and opening.value else ()
        return Egocentric(phrases[0], kind == "naming", subject)
    relations = tuple(_located(tokens, child) for child in tree.children
                      if isinstance(child, lark.Tree)
                      and child.data in ("robot", "landmark", "optional", "two"))
    figure = phrases[-1] if kind in ("inverted", "pointed") else phrases[0]
    return Allocentric(figure, relations)


def _located(tokens: Sequence[Token], tree: lark.Tree) -> Located:
    head = _token_of(tokens, tree.children[0])
    meaning: RelationPhrase = head.value
    landmarks = tuple(_landmark(tokens, child) for child in _subtrees(tree, "landmark"))
    return Located(meaning.relation, tuple(lm for lm in landmarks if lm is not None),
                   head.column, meaning.count)


def _landmark(tokens: Sequence[Token], tree: lark.Tree) -> Phrase | None:
    """The landmark's phrase, None when it is the robot ("you", "here")."""
    nps = list(_subtrees(tree, "np"))
    return _phrase(tokens, nps[0]) if nps else None


def _token_of(tokens: Sequence[Token], leaf: lark.Token | lark.Tree) -> Token:
    """The normaliser's token behind one of lark's (its index is ``start_pos``)."""
    assert isinstance(leaf, lark.Token) and leaf.start_pos is not None, "a lexed token"
    return tokens[leaf.start_pos]


def _subtrees(tree: lark.Tree, name: str) -> Iterator[lark.Tree]:
    return (child for child in tree.children
            if isinstance(child, lark.Tree) and child.data == name)


def _phrase(tokens: Sequence[Token], tree: lark.Tree) -> Phrase:
    parts = [_token_of(tokens, child) for child in tree.children]
    definite = parts[0].kind == "DET"
    words = tuple(word.surface for part in parts if part.kind == "WORD" for word in part.words)
    return Phrase(words, parts[0].column, definite)
