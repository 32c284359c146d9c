"""From noun phrases to the ontology's place concepts, or to colloquial names.

A ``PlaceWords`` table (a ``.places`` file beside the ontology: the bundled ones are
ontology/data/indoor.places and home.places) says which words and phrases name which
place concept, which name a place of no concept ("kitchen" under an office ontology) and
which a part of a place ("area"); every label's own name is a word for it too
("MeetingRoom" is "meeting room"). Without a table of its own, a lexicon takes the
bundled table that names the most of its labels (``places_for``): a map knows its labels,
not the file its ontology came from.

``Lexicon.read`` finds the head of a phrase (its last word, before any room number:
"classroom 101"; else the word before "of" or "for": "the office of the dean") and the longest
entry ending there ("main lecture hall" is a lecture hall). The file format, the order of
the rules and why: docs/design.md §7.2.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

from mapping.language.errors import LanguageError
from mapping.language.sentences import Phrase

NO_CONCEPT = "places"
"""The section of a places file listing words that name a place of no concept."""
GENERIC = "generic"
"""The section listing words for a part of a place ("the kitchen area")."""
BUNDLED_PLACES = ("indoor.places", "home.places")
"""The places files beside the bundled ontologies, the default ontology's first."""

_IDENTIFIER = re.compile(r"^(\d+[a-z]?|[a-z]|[a-z]{1,2}\d+[a-z]?|\d+(\.\d+)+|[a-z]+-\d+"
                         r"|\d+-[a-z0-9]+|[ivx]+)$")
"""A room number or letter: "204", "3b", "a", "b12", "2.14", "g-07", "iii"."""


class PlacesFileError(LanguageError):
    """A places file that cannot be read; the message says where (``file:line``)."""


@dataclass(frozen=True)
class PlaceWords:
    """Which word sequences name which concept (None: a place of no concept), and
    which are generic."""

    concepts: Mapping[tuple[str, ...], str | None]
    generic: frozenset[tuple[str, ...]]

    def words_for(self, concept: str) -> tuple[str, ...]:
        """The words and phrases that name ``concept``, in the file's order."""
        return tuple(" ".join(key) for key, named in self.concepts.items() if named == concept)

    def names(self, labels: Sequence[str]) -> int:
        """How many of ``labels`` the table has words for."""
        named = set(self.concepts.values())
        return sum(label in named for label in labels)


def read_places(text: str, origin: str = "<places>") -> PlaceWords:
    """Parse a places file (format: the bundled file's header); ``PlacesFileError``
    naming the line of the first problem."""
    concepts: dict[tuple[str, ...], str | None] = {}
    generic: set[tuple[str, ...]] = set()
    for number, section, words in _entries(text, origin):
        for entry in words:
            key = tuple(entry.lower().split())
            if not key:
                raise PlacesFileError(f"{origin}:{number}: an empty word in {section!r}")
            if section == GENERIC:
                generic.add(key)
            else:
                concepts[key] = None if section == NO_CONCEPT else section
    return PlaceWords(concepts, frozenset(generic))


def _entries(text: str, origin: str) -> list[tuple[int, str, list[str]]]:
    """(line, section, words) per entry; continuation lines start with whitespace."""
    entries: list[tuple[int, str, list[str]]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0]
        if not line.strip():
            continue
        if line[0].isspace():
            if not entries:
                raise PlacesFileError(f"{origin}:{number}: a continuation line before any "
                                      "'Concept: words' line")
            entries[-1][2].extend(w.strip() for w in line.split(",") if w.strip())
            continue
        section, colon, rest = line.partition(":")
        if not colon or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", section.strip()):
            raise PlacesFileError(f"{origin}:{number}: expected 'Concept: word, word, ...', "
                                  f"got {line.strip()!r}")
        entries.append((number, section.strip(),
                        [w.strip() for w in rest.split(",") if w.strip()]))
    return entries


def load_places(path: Path) -> PlaceWords:
    """The places file at ``path``."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise PlacesFileError(f"{path}: cannot be read: {error}") from error
    return read_places(text, str(path))


@cache
def bundled_tables() -> tuple[PlaceWords, ...]:
    """The places files of the bundled ontologies (``BUNDLED_PLACES``' order)."""
    folder = resources.files("ontology.data")
    return tuple(read_places(folder.joinpath(name).read_text("utf-8"), name)
                 for name in BUNDLED_PLACES)


def bundled_places() -> PlaceWords:
    """The places file of the default ontology."""
    return bundled_tables()[0]


def places_for(labels: Sequence[str]) -> PlaceWords:
    """The bundled table naming the most of ``labels`` (the first on a tie); when none
    names any, no place words but the default table's generic ones (the labels' own
    names are the lexicon's words then)."""
    best = max(bundled_tables(), key=lambda table: table.names(labels))
    if best.names(labels) == 0:
        return PlaceWords({}, bundled_places().generic)
    return best


@dataclass(frozen=True)
class Reading:
    """What a phrase refers to: a label (or None), a colloquial name (or None), and
    whether it names a place at all (a place word heads it, or it is a room number)."""

    phrase: Phrase
    label: str | None
    name: str | None
    place: bool = True


class Lexicon:
    """Reads phrases as places of ``labels`` (case-insensitive) through ``places``."""

    def __init__(self, labels: Sequence[str], places: PlaceWords | None = None) -> None:
        self.labels = tuple(labels)
        self.places = places if places is not None else places_for(self.labels)
        self._concepts = dict(self.places.concepts)
        self._concepts.update({concept_words(label): label for label in self.labels})
        self._generic = self.places.generic
        self._longest = max(len(key) for key in (*self._concepts, *self._generic))

    def words_for(self, label: str) -> tuple[str, ...]:
        """The words for ``label``: its table's, else its own name ("living room")."""
        return self.places.words_for(label) or (" ".join(concept_words(label)),)

    def examples(self, count: int = 2) -> str:
        """Places to name, for messages: "'the office', 'the classroom'"."""
        return ", ".join(f"'the {self.words_for(label)[0]}'" for label in self.labels[:count])

    def read(self, phrase: Phrase) -> Reading:
        """The label and name of ``phrase`` (module docstring); a phrase with no place
        word is a name with no label, and not a place."""
        words = tuple(word.lower() for word in phrase.words)
        match = self._head(words)
        if match is None:
            if len(words) == 1 and _IDENTIFIER.match(words[0]):
                return Reading(phrase, None, phrase.key)  # "this is 204"
            return Reading(phrase, None, phrase.key, place=False)
        start, end, concept = match
        label = concept if concept in self.labels else None
        whole = start == 0 and end == len(words)
        return Reading(phrase, label, None if whole and label is not None else phrase.key)

    def names_a_place(self, words: Sequence[str]) -> bool:
        """Whether ``words`` (a subject: "room" of "this room is ...") hold a place word,
        generic ones included."""
        lowered = tuple(word.lower() for word in words)
        return any(self._entry(lowered[s:e]) is not None or lowered[s:e] in self._generic
                   for s in range(len(lowered)) for e in range(s + 1, len(lowered) + 1))

    def _head(self, words: tuple[str, ...]) -> tuple[int, int, str | None] | None:
        """(start, end, concept) of the place entry heading ``words``, or None."""
        ends = [len(words)]
        if len(words) > 1 and _IDENTIFIER.match(words[-1]):
            ends.append(len(words) - 1)
        for joint in ("of", "for"):
            if joint in words[1:]:
                ends.append(words.index(joint, 1))
        for end in ends:
            match = self._ending_at(words, end)
            if match is not None:
                return match
        return None

    def _ending_at(self, words: tuple[str, ...], end: int) -> tuple[int, int, str | None] | None:
        """The longest entry ending at ``end``; a generic one ("area") gives way to a
        place entry before it ("kitchen area"), and alone names no place."""
        for start in range(max(0, end - self._longest), end):
            span = words[start:end]
            found = self._entry(span)
            if found is not None:
                return start, end, found[0]
            if span in self._generic or _singular_forms(span, self._generic):
                return self._ending_at(words, start)
        return None

    def _entry(self, span: tuple[str, ...]) -> tuple[str | None] | None:
        """(concept,) of ``span`` or of its singular ("offices"), None if no entry."""
        if span in self._concepts:
            return (self._concepts[span],)
        for singular in _singulars(span):
            if singular in self._concepts:
                return (self._concepts[singular],)
        return None


def _singulars(span: tuple[str, ...]) -> list[tuple[str, ...]]:
    """The spans the plural ``span`` may be the plural of ("libraries" -> "library")."""
    if not span or len(span[-1]) < 3 or not span[-1].endswith("s"):
        return []
    last, head = span[-1], span[:-1]
    forms = [last[:-1]]
    if last.endswith("ies"):
        forms.append(last[:-3] + "y")
    if last.endswith("es"):
        forms.append(last[:-2])
    return [(*head, form) for form in forms]


def _singular_forms(span: tuple[str, ...], table: frozenset[tuple[str, ...]]) -> bool:
    return any(singular in table for singular in _singulars(span))


def concept_words(concept: str) -> tuple[str, ...]:
    """A concept's name as words: "MeetingRoom" -> ("meeting", "room")."""
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])|_", " ", concept)
    return tuple(spaced.lower().split())
