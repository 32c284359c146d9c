"""From noun phrases to the ontology's place concepts, or to colloquial names.

A phrase is read in this order (all comparisons lowercase):

1. the whole phrase is a label or a synonym -> that label, no name
   ("the corridor" -> Hallway, "a lecture hall" -> Classroom);
2. its last word (the English head noun) is a label or a synonym -> that label and the
   whole phrase as a colloquial name ("Jun's office" -> Office named "jun's office",
   "the conference room" -> Room named "conference room");
3. otherwise the whole phrase is a colloquial name with no label ("Jun's lab",
   "the kitchen" when Kitchen is not a concept). Names identify one place, so every
   sentence about the same name is about the same region.

The synonym table (``DEFAULT_SYNONYMS``) only maps words whose meaning is the concept's:
a hall or corridor is a Hallway; a lecture or seminar room is a Classroom; a study is an
Office. "lab" is deliberately absent: a lab may hold desks and monitors like an Office
or benches and machines the ontology has no concept for, so reading it as Office would
be a guess; it stays a name. Entries whose target is not among the labels are ignored,
so the same table serves any label set.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mapping.language.sentences import Phrase

HALLWAY_WORDS = frozenset({"hall", "hallway", "corridor", "passage", "passageway"})
"""Words for a hallway; also the only paths "down the ..." is understood along."""

DEFAULT_SYNONYMS: Mapping[str, str] = {
    **{word: "Hallway" for word in HALLWAY_WORDS},
    "office": "Office",
    "study": "Office",
    "classroom": "Classroom",
    "class room": "Classroom",
    "lecture room": "Classroom",
    "lecture hall": "Classroom",
    "seminar room": "Classroom",
    "room": "Room",
}


@dataclass(frozen=True)
class Reading:
    """What a phrase refers to: a label (or None) and a colloquial name (or None)."""

    phrase: Phrase
    label: str | None
    name: str | None


class Lexicon:
    """Matches phrases to ``labels`` (case-insensitive) through a synonym table."""

    def __init__(
        self, labels: Sequence[str], synonyms: Mapping[str, str] = DEFAULT_SYNONYMS
    ) -> None:
        self.labels = tuple(labels)
        self._words = {word.lower(): label for word, label in synonyms.items()
                       if label in self.labels}
        self._words.update({label.lower(): label for label in self.labels})

    def read(self, phrase: Phrase) -> Reading:
        whole = self._words.get(phrase.key)
        if whole is not None:
            return Reading(phrase, whole, None)
        head = self._words.get(phrase.words[-1].lower())
        return Reading(phrase, head, phrase.key)
