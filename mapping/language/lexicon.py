"""From noun phrases to the ontology's place concepts, or to colloquial names.

``Lexicon`` reads a phrase as a label when the whole phrase or its head noun is a label
or a synonym (``DEFAULT_SYNONYMS``), the phrase then also a name when only its head
noun was ("Jun's office"); any other phrase is a name with no label ("Jun's lab"). The
order and the synonym table: docs/design.md §7.2.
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
