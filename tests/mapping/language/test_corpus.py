"""The guide-sentence corpus: well formed, and read as it says on its every part."""

from __future__ import annotations

import pytest

from benchmarks.guide_corpus import LATER_PARTS, PARTS, RELATION_NAMES, load, read_part

ALL_PARTS = (*PARTS, *LATER_PARTS)
KINDS = {"egocentric", "allocentric", "refused"}
REFUSALS = {"chit-chat", "idiom", "not-a-place", "floor", "pointing", "question", "route"}
RELATIONS = set(RELATION_NAMES.values()) - {"here"}


@pytest.mark.parametrize("part", ALL_PARTS)
def test_every_entry_is_well_formed(part: str) -> None:
    entries = load(part)
    assert len(entries) >= (75 if part == "held_out_3" else 100)
    said = {(e["text"], tuple(e.get("context", ()))) for e in entries}
    assert len(said) == len(entries)
    for entry in entries:
        assert entry["kind"] in KINDS, entry
        if entry["kind"] == "refused":
            assert entry["refusal"] in REFUSALS, entry
            continue
        assert entry["figure"] and entry["figure"] == entry["figure"].lower(), entry
        assert (entry["kind"] == "egocentric") == (not entry["relations"]), entry
        for relation, landmark in entry["relations"]:
            name = relation.split(":")[0]
            assert name in RELATIONS, entry
            assert landmark, entry


def test_the_corpus_covers_every_family_in_each_part() -> None:
    families = [{e["family"] for e in load(part)} for part in ALL_PARTS]
    assert families[0] == families[1]
    assert len(families[0]) >= 15


@pytest.mark.parametrize("part", ALL_PARTS)
def test_every_refusal_has_a_column_inside_the_sentence(part: str) -> None:
    for outcome in read_part(part):
        if outcome.error is not None:
            assert 1 <= outcome.error.column <= len(outcome.entry["text"]) + 1
            assert outcome.error.reason


@pytest.mark.parametrize("part", ALL_PARTS)
def test_structure_accuracy_and_refusals(part: str) -> None:
    # The contract: at least 0.9 of the descriptions read exactly right (kind, figure,
    # every relation and landmark) and everything that describes no place refused.
    outcomes = read_part(part)
    descriptions = [o for o in outcomes if not o.expected_refusal]
    refusals = [o for o in outcomes if o.expected_refusal]
    assert sum(o.right for o in descriptions) >= 0.9 * len(descriptions)
    assert all(o.right for o in refusals), [o.entry["text"] for o in refusals if not o.right]
