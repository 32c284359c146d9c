"""Areas along a frame sequence: hand-worked sequences and properties of the rule."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from perception.continuity import Area, areas


def test_gaps_between_frames_of_one_label_take_that_label() -> None:
    assert areas(["Office", None, None, "Office"]) == [Area(0, 3, "Office")]


def test_a_change_of_label_starts_a_new_area() -> None:
    labels = ["Office", None, "Office", "Hallway", None, "Hallway", "Office"]
    assert areas(labels) == [Area(0, 2, "Office"), Area(3, 5, "Hallway"), Area(6, 6, "Office")]


def test_gaps_at_the_ends_or_between_different_labels_belong_to_no_area() -> None:
    labels = [None, "Office", None, None, "Hallway", None]
    assert areas(labels) == [Area(1, 1, "Office"), Area(4, 4, "Hallway")]


def test_no_labels_no_areas() -> None:
    assert areas([]) == []
    assert areas([None, None]) == []


LABELS = st.lists(st.sampled_from(["A", "B", "C", None]), max_size=40)


@settings(max_examples=200, deadline=None)
@given(LABELS)
def test_areas_are_ordered_disjoint_and_agree_with_every_labelled_frame(labels) -> None:
    found = areas(labels)
    for area in found:
        assert area.start <= area.end
        assert labels[area.start] == area.label == labels[area.end]
        # inside an area, frames are that label or unlabelled
        assert all(label in (None, area.label) for label in labels[area.start : area.end + 1])
    for before, after in zip(found, found[1:], strict=False):
        assert before.end < after.start
        assert before.label != after.label
    covered = {i for a in found for i in range(a.start, a.end + 1)}
    assert all(i in covered for i, label in enumerate(labels) if label is not None)
    # and the gaps left out are exactly unlabelled frames
    assert all(labels[i] is None for i in set(range(len(labels))) - covered)
