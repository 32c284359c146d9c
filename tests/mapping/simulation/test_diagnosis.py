"""Failure causes (``mapping.simulation.diagnosis``) on hand-made stop rows, and the stop
rows of a real map."""

from __future__ import annotations

import csv

from mapping.simulation.diagnosis import FAILURES, StopRow, failures, stop_rows, write_rows
from tests.support.simulated_maps import mapped_start

LABELS = ("Office", "Classroom", "Hallway")


def row(stop: int, place: int, true_region: int, true_label: str, region: int, label: str,
        spurious: dict[str, int] | None = None, revisit: bool = False,
        measured: bool = False, joined: bool = False) -> StopRow:
    flat = label == "unknown"
    distribution = {k: 1 / 3 if flat else float(k == label) for k in LABELS}
    return StopRow(stop, place, true_region, true_label, region, label, distribution, {}, {},
                   spurious or {}, revisit, measured, False, joined)


def test_each_wrong_stop_gets_the_first_cause_that_applies() -> None:
    rows = [
        # map region 0: four hallway stops and one office stop, labelled Office
        row(0, 0, 0, "Hallway", 0, "Office"),
        row(1, 1, 0, "Hallway", 0, "Office"),
        row(2, 2, 0, "Hallway", 0, "Hallway"),
        row(3, 3, 0, "Hallway", 0, "Office"),
        row(4, 10, 1, "Office", 0, "Office"),
        # map region 1: an office and a hallway stop after it, labelled Office
        row(5, 11, 2, "Office", 1, "Office"),
        row(6, 4, 0, "Hallway", 1, "Office"),
        # map region 2: a classroom whose stop saw a spurious monitor, labelled Office
        row(7, 12, 3, "Classroom", 2, "Office", spurious={"Monitor": 1}),
        # map region 3: a classroom labelled Office, nothing odd: misleading views
        row(8, 13, 4, "Classroom", 3, "Office"),
        # map region 4: no evidence
        row(9, 14, 5, "Classroom", 4, "unknown"),
        # a revisit of place 13 the map did not join, though measured; one it did join
        row(10, 13, 4, "Classroom", 3, "Classroom", revisit=True, measured=True),
        row(11, 0, 0, "Hallway", 5, "Hallway", revisit=True, joined=True),
    ]
    counts = failures(rows)
    assert set(counts) <= set(FAILURES)
    # stops 0, 1, 3; and 6, in a region of one office and one hallway stop, where the
    # tie goes to the stop's own kind
    assert counts["cause: region holds other kinds"] == 4
    assert counts["cause: hallway in room region"] == 0
    assert counts["cause: spurious object in region"] == 1
    assert counts["cause: misleading views"] == 1
    assert counts["cause: flat"] == 1
    assert counts["labelled unknown"] == 1
    assert counts["hallway labelled room"] == 4
    assert counts["room labelled another room kind"] == 2
    assert counts["room labelled hallway"] == 0
    # true region 0 (hallway) falls in map regions 0, 1, 5; office 1 in 0; office 2 in 1
    assert counts["split pieces (hallway)"] == 2
    assert counts["split pieces (room)"] == 0
    # map region 0 holds true regions 0 and 1, map region 1 holds 2 and 0
    assert counts["merged regions"] == 2
    assert counts["unjoined revisits (measured)"] == 1
    assert counts["unjoined revisits (no measurement)"] == 0


def test_a_stop_absorbed_into_a_region_of_another_kind() -> None:
    rows = [row(0, 0, 1, "Office", 0, "Office"), row(1, 1, 1, "Office", 0, "Office"),
            row(2, 2, 0, "Hallway", 0, "Office"),
            row(3, 3, 0, "Hallway", 1, "Hallway"), row(4, 4, 0, "Hallway", 1, "Hallway"),
            row(5, 5, 2, "Classroom", 1, "Hallway")]
    counts = failures(rows)
    assert counts["cause: hallway in room region"] == 1
    assert counts["cause: room in other region"] == 1
    assert counts["room labelled hallway"] == 1


def test_stop_rows_of_a_real_map(tmp_path) -> None:
    short, topological_map = mapped_start("long_corridor", 1, 25)
    frames = short.frames
    rows = stop_rows(topological_map, short)
    assert [r.stop for r in rows] == list(range(25))
    for r, frame in zip(rows, frames, strict=True):
        assert (r.place, r.true_label) == (frame.truth.place, frame.truth.label)
        assert r.seen == frame.objects
        for concept, extra in r.spurious.items():
            assert frame.objects[concept] - r.in_view.get(concept, 0) == extra > 0
        assert r.revisit == any(f.truth.place == r.place for f in frames[:r.stop])
    path = tmp_path / "stops.csv"
    write_rows(path, rows, topological_map.labels)
    read = list(csv.DictReader(path.open()))
    assert len(read) == 25 and read[3]["true_label"] == rows[3].true_label
    assert float(read[3]["P(Hallway)"]) == round(rows[3].distribution["Hallway"], 3)
