"""What a parsed sentence says, before any word is matched to the map's labels."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Relation(Enum):
    """Spatial relations of descriptions and questions (see ``mapping.language.relations``)."""

    HERE = "here"  # the figure is the region the robot is in
    NEAR = "near"
    NEXT = "next to"
    FAR = "far from"
    FRONT = "in front of"
    BEHIND = "behind"
    LEFT = "left of"
    RIGHT = "right of"
    DOWN = "down the hall from"
    END = "at the end of the hall"
    ACROSS = "across from"
    DOORS = "doors down from"
    CORNER = "around the corner from"
    PAST = "past"
    IN = "in"
    BETWEEN = "between"
    THERE = "the place pointed at"  # questions only: a region the robot points to


@dataclass(frozen=True)
class Phrase:
    """A noun phrase as written: its words without the article, where it starts.

    ``column`` is 1-based (the article's column when there is one); ``definite`` says
    whether it had an article, so questions can say "the kitchen" but "Jun's lab".
    Possessive determiners stay among the words ("my office" is a name of its own).
    """

    words: tuple[str, ...]
    column: int
    definite: bool

    @property
    def key(self) -> str:
        """The words lowercased and single-spaced: what lexicon lookups compare."""
        return " ".join(word.lower() for word in self.words)

    @property
    def text(self) -> str:
        return ("the " if self.definite else "") + " ".join(self.words)


@dataclass(frozen=True)
class Located:
    """One relation phrase: the figure is ``relation`` to ``landmarks``.

    No landmark means the robot ("behind you", "on the left", "down the hall"); two
    are "between A and B". ``count`` is the number of doors of DOORS ("two doors
    down"); ``column`` is where the relation phrase starts.
    """

    relation: Relation
    landmarks: tuple[Phrase, ...]
    column: int
    count: int | None = None


@dataclass(frozen=True)
class Egocentric:
    """"this is the kitchen": the place the robot is in is ``place``.

    ``naming`` is true when the sentence gives the place a name ("this is called the
    Fishbowl"); ``subject`` holds the words between "this" and the verb ("room" of
    "this room is the Fishbowl"). Either lets the name be a word of no place.
    """

    place: Phrase
    naming: bool = False
    subject: tuple[str, ...] = ()


@dataclass(frozen=True)
class Allocentric:
    """"the kitchen is down the hall on the left": ``figure`` stands in every relation
    of ``relations`` (one or more, all of them at once)."""

    figure: Phrase
    relations: tuple[Located, ...]


Sentence = Egocentric | Allocentric
