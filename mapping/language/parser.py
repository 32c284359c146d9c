"""The grammar of descriptions, and the parser that turns a sentence into a ``Sentence``.

Egocentric forms ("this is NP", "we are in NP"), allocentric ones ("NP is REL L",
"there is NP REL L") and robot-only ones ("NP is to your left", "NP is down the hall").
A sentence is read exactly or rejected with the column where reading failed
(``DescriptionError``), never guessed at. Every form: docs/design.md §7.1.
"""

from __future__ import annotations

from functools import cache

import lark

from mapping.language.errors import DescriptionError
from mapping.language.lexicon import HALLWAY_WORDS
from mapping.language.sentences import Allocentric, Egocentric, Phrase, Relation, Sentence

GRAMMAR = r"""
start: sentence END?
?sentence: egocentric | allocentric

egocentric: _intro phrase
          | phrase IS HERE               -> egocentric_here
_intro: THIS IS | HERE IS | HERE_S | _subject (IN | AT)
_subject: WE ARE | I AM | YOU ARE | WE_RE | I_M | YOU_RE

allocentric: phrase IS relation
           | (THERE IS | THERE_S) phrase relation

relation: _near landmark                       -> near
        | FAR AWAY? FROM landmark              -> far
        | BEHIND landmark                      -> behind
        | (IN FRONT | AHEAD) OF landmark       -> front
        | ((TO | ON) THE)? LEFT OF landmark    -> left
        | ((TO | ON) THE)? RIGHT OF landmark   -> right
        | (TO | ON) _owner LEFT                -> robot_left
        | (TO | ON) _owner RIGHT               -> robot_right
        | DOWN phrase                          -> down
_near: NEAR TO? | NEXT TO | CLOSE TO | BY | BESIDE
_owner: YOUR | MY | OUR

landmark: (YOU | ME | US | HERE)               -> robot
        | phrase
phrase: (THE | A | AN)? WORD+

THIS: "this"i
IS: "is"i
HERE: "here"i
HERE_S: "here's"i
WE: "we"i
ARE: "are"i
I: "i"i
AM: "am"i
YOU: "you"i
WE_RE: "we're"i
I_M: "i'm"i
YOU_RE: "you're"i
IN: "in"i
AT: "at"i
THERE: "there"i
THERE_S: "there's"i
NEAR: "near"i
TO: "to"i
NEXT: "next"i
CLOSE: "close"i
BY: "by"i
BESIDE: "beside"i
FAR: "far"i
AWAY: "away"i
FROM: "from"i
BEHIND: "behind"i
FRONT: "front"i
AHEAD: "ahead"i
OF: "of"i
ON: "on"i
LEFT: "left"i
RIGHT: "right"i
YOUR: "your"i
MY: "my"i
OUR: "our"i
ME: "me"i
US: "us"i
DOWN: "down"i
THE: "the"i
A: "a"i
AN: "an"i
WORD: /[a-z0-9][a-z0-9'\-]*/i
END: /[.!]/

%import common.WS
%ignore WS
"""

_DETERMINERS = {"THE", "A", "AN"}


def parse(text: str) -> Sentence:
    """Read one description; ``DescriptionError`` (with the column) when it is not one."""
    normalised = text.replace("\u2019", "'")  # same length: columns stay right
    try:
        tree = _parser().parse(normalised)
    except lark.UnexpectedCharacters as error:
        raise DescriptionError(text, error.column,
                               f"unexpected character {error.char!r}"
                               ) from error
    except lark.UnexpectedToken as error:
        raise _token_error(text, error) from error
    except lark.UnexpectedEOF as error:
        raise DescriptionError(text, len(text) + 1, "the sentence ended early") from error
    sentence = tree.children[0]
    assert isinstance(sentence, lark.Tree), "the start rule holds one sentence rule"
    return _sentence(text, sentence)


@cache
def _parser() -> lark.Lark:
    return lark.Lark(GRAMMAR, parser="lalr", lexer="basic")


def _token_error(text: str, error: lark.UnexpectedToken) -> DescriptionError:
    if error.token.type == "$END":
        column, found = len(text) + 1, "the sentence ended"
    else:
        column, found = error.column, f"unexpected {str(error.token)!r}"
    expected = sorted(_terminal_text(name) for name in error.interactive_parser.accepts())
    return DescriptionError(text, column, f"{found}; expected {' or '.join(expected)}")


def _terminal_text(name: str) -> str:
    if name == "WORD":
        return "a word"
    if name == "END":
        return "'.'"
    if name == "$END":
        return "the end"
    return repr(name.lower().replace("_s", "'s").replace("_re", "'re").replace("_m", "'m"))


def _sentence(text: str, tree: lark.Tree) -> Sentence:
    if tree.data in ("egocentric", "egocentric_here"):
        return Egocentric(_phrase(next(_subtrees(tree, "phrase"))))
    figure = _phrase(next(_subtrees(tree, "phrase")))
    relation_tree = next(child for child in tree.children
                         if isinstance(child, lark.Tree) and child.data != "phrase")
    return _allocentric(text, figure, relation_tree)


_RELATIONS = {
    "near": Relation.NEAR, "far": Relation.FAR, "behind": Relation.BEHIND,
    "front": Relation.FRONT, "left": Relation.LEFT, "right": Relation.RIGHT,
    "robot_left": Relation.LEFT, "robot_right": Relation.RIGHT, "down": Relation.DOWN,
}


def _allocentric(text: str, figure: Phrase, relation_tree: lark.Tree) -> Allocentric:
    relation = _RELATIONS[str(relation_tree.data)]
    if relation is Relation.DOWN:
        path = _phrase(next(_subtrees(relation_tree, "phrase")))
        if path.words[-1].lower() not in HALLWAY_WORDS:
            raise DescriptionError(text, path.column,
                                   f"'down' is only understood along a hall "
                                   f"({', '.join(sorted(HALLWAY_WORDS))}), not {path.text!r}")
        return Allocentric(figure, relation, None)
    landmark_trees = list(_subtrees(relation_tree, "landmark", "robot"))
    if not landmark_trees or landmark_trees[0].data == "robot":
        return Allocentric(figure, relation, None)
    return Allocentric(figure, relation, _phrase(landmark_trees[0].children[0]))


def _subtrees(tree: lark.Tree, *names: str):
    return (child for child in tree.children
            if isinstance(child, lark.Tree) and child.data in names)


def _phrase(tree: lark.Tree) -> Phrase:
    tokens = [token for token in tree.children if isinstance(token, lark.Token)]
    definite = tokens[0].type in _DETERMINERS
    words = tuple(str(token) for token in tokens if token.type == "WORD")
    column = tokens[0].column
    assert column is not None, "lexed tokens have positions"
    return Phrase(words, column, definite)
