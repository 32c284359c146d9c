"""What a parsed sentence says, before any word is matched to the map's labels."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Relation(Enum):
    """Spatial relations of descriptions and questions (see ``mapping.language.relations``)."""

    HERE = "here"  # the figure is the region the robot is in
    NEAR = "near"
    FAR = "far"
    FRONT = "in front of"
    BEHIND = "behind"
    LEFT = "left of"
    RIGHT = "right of"
    DOWN = "down the hall from"
    THERE = "the place pointed at"  # questions only: a region the robot points to


@dataclass(frozen=True)
class Phrase:
    """A noun phrase as written: its words without the determiner, where it starts.

    ``column`` is 1-based (the determiner's column when there is one); ``definite`` says
    whether it had a determiner, so questions can say "the kitchen" but "Jun's lab".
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
class Egocentric:
    """"this is the kitchen": the place the robot is in is ``place``."""

    place: Phrase


@dataclass(frozen=True)
class Allocentric:
    """"the kitchen is down the hall": ``figure`` stands in ``relation`` to ``landmark``.

    ``landmark`` is None when it is the robot itself ("behind you", "near me", "down
    the hall").
    """

    figure: Phrase
    relation: Relation
    landmark: Phrase | None


Sentence = Egocentric | Allocentric
