"""Where a map goes wrong on a simulated tour: one row per stop and failures by cause.

``stop_rows`` lines up, per stop, the truth, what the map made of it and what the stop
sensed; ``write_rows`` writes them as CSV. ``failures`` gives each stop labelled wrong the
first cause that applies (``CAUSES``, in order), counts wrong labels by confusion, and
counts the segmentation's split pieces and merged regions and the topology's unjoined
revisits (docs/region-test-ground.md, "Failure causes").
"""

from __future__ import annotations

import csv
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from mapping.frame import truths_of
from mapping.posterior import UNKNOWN, most_probable_label
from mapping.simulator import Tour
from mapping.topological_map import TopologicalMap

HALLWAY = "Hallway"
CAUSES = ("flat", "hallway in room region", "room in other region",
          "region holds other kinds", "spurious object in region", "misleading views")
FAILURES = (
    "labelled unknown", "hallway labelled room", "room labelled hallway",
    "room labelled another room kind", *(f"cause: {c}" for c in CAUSES),
    "split pieces (hallway)", "split pieces (room)", "merged regions",
    "unjoined revisits (measured)", "unjoined revisits (no measurement)",
)
"""Every name ``failures`` counts, in the order to show them."""


@dataclass(frozen=True)
class StopRow:
    stop: int
    place: int
    true_region: int
    true_label: str
    region: int
    label: str
    distribution: dict[str, float]
    seen: dict[str, int]
    in_view: dict[str, int]
    spurious: dict[str, int]
    revisit: bool
    measured: bool
    """A true measurement to an earlier stop of its place."""
    false_match: bool
    joined: bool
    """The MAP topology joins it to an earlier stop."""


def stop_rows(topological_map: TopologicalMap, tour: Tour) -> list[StopRow]:
    frames = tour.frames
    truths = truths_of(frames)
    region_of = {n: r.id for r in topological_map.regions() for n in r.nodes}
    topology = topological_map.map_topology()
    rows = []
    for frame, truth in zip(frames, truths, strict=True):
        t = frame.index
        in_view = tour.places[truth.place].objects
        distribution = topological_map.pose_label_distribution(t)
        targets = {truths[m.target].place == truth.place for m in frame.relative}
        rows.append(StopRow(
            stop=t, place=truth.place, true_region=truth.region, true_label=truth.label,
            region=region_of[t], label=most_probable_label(distribution),
            distribution=distribution, seen=dict(frame.objects), in_view=dict(in_view),
            spurious={c: n - in_view.get(c, 0) for c, n in frame.objects.items()
                      if n > in_view.get(c, 0)},
            revisit=any(u.place == truth.place for u in truths[:t]),
            measured=True in targets, false_match=False in targets,
            joined=topology[t] != t))
    return rows


def failures(rows: Sequence[StopRow]) -> Counter[str]:
    """Counts per cause (module docstring)."""
    counts: Counter[str] = Counter()
    by_region: dict[int, list[StopRow]] = {}
    by_true_region: dict[int, set[int]] = {}
    for row in rows:
        by_region.setdefault(row.region, []).append(row)
        by_true_region.setdefault(row.true_region, set()).add(row.region)
    for row in rows:
        if row.label != row.true_label:
            counts[f"cause: {_cause(row, by_region[row.region])}"] += 1
            counts[_confusion(row)] += 1
    kinds = {row.true_region: row.true_label for row in rows}
    for true_region, pieces in by_true_region.items():
        kind = "hallway" if kinds[true_region] == HALLWAY else "room"
        counts[f"split pieces ({kind})"] += len(pieces) - 1
    for members in by_region.values():
        counts["merged regions"] += len({r.true_region for r in members}) - 1
    for row in rows:
        if row.revisit and not row.joined:
            counts["unjoined revisits (measured)" if row.measured
                   else "unjoined revisits (no measurement)"] += 1
    return counts


def _cause(row: StopRow, region: Sequence[StopRow]) -> str:
    if row.label == UNKNOWN:
        return "flat"
    kinds = Counter(r.true_label for r in region)
    majority = max(kinds, key=lambda k: (kinds[k], k == row.true_label))
    if majority != row.true_label:
        return "hallway in room region" if row.true_label == HALLWAY else "room in other region"
    if len(kinds) > 1:
        return "region holds other kinds"
    if any(r.spurious for r in region):
        return "spurious object in region"
    return "misleading views"


def _confusion(row: StopRow) -> str:
    if row.label == UNKNOWN:
        return "labelled unknown"
    if row.true_label == HALLWAY:
        return "hallway labelled room"
    return "room labelled hallway" if row.label == HALLWAY else "room labelled another room kind"


def write_rows(path: str | Path, rows: Sequence[StopRow], labels: Sequence[str]) -> None:
    """The rows as CSV: one column per field, ``P(label)`` per label, objects as
    ``Chair=2;Table=1``."""
    with Path(path).open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["stop", "place", "true_region", "true_label", "region", "label",
                         *(f"P({label})" for label in labels), "seen", "in_view", "spurious",
                         "revisit", "measured", "false_match", "joined"])
        for r in rows:
            writer.writerow([r.stop, r.place, r.true_region, r.true_label, r.region, r.label,
                             *(f"{r.distribution[label]:.3f}" for label in labels),
                             _objects(r.seen), _objects(r.in_view), _objects(r.spurious),
                             int(r.revisit), int(r.measured), int(r.false_match),
                             int(r.joined)])


def _objects(objects: dict[str, int]) -> str:
    return ";".join(f"{name}={count}" for name, count in sorted(objects.items()))
