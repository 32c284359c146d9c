"""The guide-sentence corpus: sentences with the structure they must be read as.

benchmarks/data/guide_sentences/ holds JSON-lines files: ``tuning.jsonl`` (the
sentences the grammar and lexicon were written against), ``held_out.jsonl`` (written
first, before the grammar, and never used to tune it) and the later parts
(``LATER_PARTS``: ``held_out_2.jsonl``, whose misses the grammar was since mended for,
and ``held_out_3.jsonl``, committed before those mends and first run after them). Each line has the
sentence (``text``), its ``family``, optional ``context`` (sentences said before it,
such as the naming of the Fishbowl) and either the expected structure (``kind``
egocentric or allocentric, ``figure``, ``relations`` as [relation, landmark] pairs,
optional ``label``) or ``kind`` refused with a ``refusal`` category
(docs/benchmarks.md, "language").
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mapping.language import (
    DescriptionError,
    Lexicon,
    Reading,
    Relation,
    Understood,
    understand,
)

CORPUS = Path(__file__).parent / "data" / "guide_sentences"
PARTS = ("tuning", "held_out")
LATER_PARTS = ("held_out_2", "held_out_3")
INDOOR_LABELS = ("Office", "Classroom", "Hallway")

RELATION_NAMES = {
    Relation.HERE: "here", Relation.NEAR: "near", Relation.NEXT: "next",
    Relation.FAR: "far", Relation.FRONT: "front", Relation.BEHIND: "behind",
    Relation.LEFT: "left", Relation.RIGHT: "right", Relation.DOWN: "down",
    Relation.END: "end", Relation.ACROSS: "across", Relation.DOORS: "doors",
    Relation.CORNER: "corner", Relation.PAST: "past", Relation.IN: "in",
    Relation.BETWEEN: "between",
}


def load(part: str) -> list[dict[str, Any]]:
    lines = (CORPUS / f"{part}.jsonl").read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines if line.strip()]


@dataclass(frozen=True)
class Outcome:
    """How one entry was read: the structure found (None if refused), the refusal."""

    entry: dict[str, Any]
    structure: dict[str, Any] | None
    error: DescriptionError | None
    label: str | None

    @property
    def expected_refusal(self) -> bool:
        return self.entry["kind"] == "refused"

    @property
    def right(self) -> bool:
        if self.expected_refusal:
            return self.error is not None
        return self.structure == expected_structure(self.entry)

    @property
    def label_right(self) -> bool | None:
        """Whether the figure's label is the expected one (None: no label expected)."""
        if "label" not in self.entry or self.structure is None:
            return None if "label" not in self.entry else False
        return self.label == self.entry["label"]


def expected_structure(entry: dict[str, Any]) -> dict[str, Any]:
    return {"kind": entry["kind"], "figure": entry["figure"],
            "relations": [list(pair) for pair in entry["relations"]]}


def structure(understood: Understood) -> dict[str, Any]:
    """The corpus's form of a reading: kind, figure key, [relation, landmark] pairs."""
    if understood.egocentric:
        return {"kind": "egocentric", "figure": _key(understood.figure), "relations": []}
    relations = []
    for predicate in understood.predicates:
        name = RELATION_NAMES[predicate.relation]
        if predicate.relation is Relation.DOORS:
            name = f"doors:{predicate.count}"
        landmark = " & ".join(_key(lm) for lm in predicate.landmarks) or "robot"
        relations.append([name, landmark])
    return {"kind": "allocentric", "figure": _key(understood.figure), "relations": relations}


def _key(reading: Reading) -> str:
    return reading.phrase.key


def read_entry(entry: dict[str, Any], labels: Iterable[str] = INDOOR_LABELS) -> Outcome:
    """Read one entry with a fresh lexicon, its context's names learned first."""
    lexicon = Lexicon(tuple(labels))
    names: set[str] = set()
    for said in entry.get("context", []):
        understood = understand(said, lexicon, names)
        if understood.figure.name is not None:
            names.add(understood.figure.name)
    try:
        understood = understand(entry["text"], lexicon, names)
    except DescriptionError as error:
        return Outcome(entry, None, error, None)
    return Outcome(entry, structure(understood), None, understood.figure.label)


def read_part(part: str) -> list[Outcome]:
    return [read_entry(entry) for entry in load(part)]
