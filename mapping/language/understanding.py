"""A parsed sentence checked against the places it may speak of.

Every phrase of a description must name a place: a place word heads it ("Dr. Chen's
lab", "room 204"), or it is a name learned before ("the Fishbowl", once "this room is
called the Fishbowl" was said). A sentence that names a place of its own ("this room
is ...", "this is called ...") may give it any name. Anything else is refused with the
column of the phrase: "this is it", "this is Maria", and the idioms shaped like
descriptions ("the project is close to done", "the day is far from over"). Why:
docs/design.md §7.2.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from mapping.language.errors import DescriptionError
from mapping.language.lexicon import Lexicon, Reading
from mapping.language.parser import parse
from mapping.language.relations import LANDMARK_ONLY
from mapping.language.sentences import Allocentric, Egocentric, Located, Phrase, Relation

PRONOUNS = frozenset({"it", "this", "that", "they", "them", "these", "those", "he", "she",
                      "him", "her", "i", "we", "you", "one", "everything", "something"})


@dataclass(frozen=True)
class Predicate:
    """"the referent is ``relation`` to ``landmarks``" (none: the robot); ``count``
    is the door count of DOORS; for THERE (questions only), ``target`` is the region
    the robot points at."""

    relation: Relation
    landmarks: tuple[Reading, ...] = ()
    count: int | None = None
    target: int | None = None


@dataclass(frozen=True)
class Understood:
    """A description: its figure, read, and what it says of it (HERE for "this is")."""

    text: str
    figure: Reading
    predicates: tuple[Predicate, ...]

    @property
    def egocentric(self) -> bool:
        return self.predicates[0].relation is Relation.HERE


def understand(text: str, lexicon: Lexicon, names: Collection[str]) -> Understood:
    """Parse ``text`` and read its phrases; ``DescriptionError`` (with the column of the
    phrase) for a phrase that names no place and no learned name."""
    sentence = parse(text)
    if isinstance(sentence, Egocentric):
        own = sentence.naming or lexicon.names_a_place(sentence.subject)
        figure = _place(text, sentence.place, lexicon, names, may_be_new=own)
        return Understood(text, figure, (Predicate(Relation.HERE, ()),))
    assert isinstance(sentence, Allocentric)
    figure = _place(text, sentence.figure, lexicon, names)
    alone = len(sentence.relations) == 1
    predicates = tuple(_predicate(text, located, figure, lexicon, names, alone)
                       for located in sentence.relations)
    if predicates == (Predicate(Relation.IN),):  # "the kitchen is in here"
        return Understood(text, figure, (Predicate(Relation.HERE),))
    return Understood(text, figure, predicates)


def _predicate(text: str, located: Located, figure: Reading, lexicon: Lexicon,
               names: Collection[str], alone: bool) -> Predicate:
    landmarks = tuple(_place(text, phrase, lexicon, names) for phrase in located.landmarks)
    wanted = 2 if located.relation is Relation.BETWEEN else 1
    in_here = located.relation is Relation.IN and not landmarks and alone
    if located.relation in LANDMARK_ONLY and len(landmarks) != wanted and not in_here:
        raise DescriptionError(text, located.column, f"{located.relation.value!r} needs "
                               f"{'two places' if wanted == 2 else 'a place'}, not the robot")
    for phrase, landmark in zip(located.landmarks, landmarks, strict=True):
        if landmark.name is not None and landmark.name == figure.name:
            raise DescriptionError(text, phrase.column, f"{figure.phrase.text!r} cannot be "
                                   f"{located.relation.value} itself")
    return Predicate(located.relation, landmarks, located.count)


def _place(text: str, phrase: Phrase, lexicon: Lexicon, names: Collection[str],
           may_be_new: bool = False) -> Reading:
    reading = lexicon.read(phrase)
    if reading.place or reading.name in names:
        return reading
    if may_be_new and phrase.key not in PRONOUNS:
        return reading
    if phrase.key in PRONOUNS:
        reason = (f"{phrase.text!r} does not say which place: name it ({lexicon.examples()}, "
                  "'room 204')")
    else:
        reason = (f"{phrase.text!r} is not a place I know: name a place "
                  f"({lexicon.examples()}, 'room 204'), or name this place first ('this room "
                  "is called ...')")
    raise DescriptionError(text, phrase.column, reason, "not-a-place")
