"""Loop closures from images: ``credalmap label`` on rendered tours that record no
relative measurements, against the same tours with every revisit measured and with
no validation at all.

Tours are the simulator's with place- and heading-consistent camera frames
(``api.labeling.sample.PlaceRenderer``); objects are the recorded ones, so the figures
are about closures, not detection. Per validation: closures in the most probable map,
false ones (joining two true places), topological accuracy, segmentation Jaccard, label
accuracy, regions, CPU seconds of the whole labeling run. Groups: the ring (tuning seeds, then
held-out seeds) and look-alike buildings whose six rooms are all offices holding the
same furniture (held out: never tuned on), where a loose image check would merge rooms.
After each group, the image matches of its default runs by what the two stops truly saw:
the same view (one place, the same wall), a look-alike (another place of the same kind),
another place. The columns: docs/benchmarks.md, "closures".
"""

from __future__ import annotations

import io
import json
import math
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from api.labeling import LabelingOptions, label_dataset
from api.labeling.sample import WALLS, SampleTour, write_sample_tour
from mapping.closure_validation import ViewCriteria
from mapping.simulator import SimulationSettings
from ontology.errors import InternalError

GROUPS = (
    ("ring, tuning", SimulationSettings(laps=2), (0, 1, 2)),
    ("ring, held out", SimulationSettings(laps=2), (100, 101, 102)),
    ("look-alike, held out", SimulationSettings(laps=2, rooms=("Office",) * 6), (200, 201)),
)
LOOSE = ViewCriteria(min_coverage=0.0, ratio=1.0)
"""The inlier count alone, as relative_transform decides a match: no whole-view test, no
ratio test."""
MODES = ("recorded", "images", "images, loose", "none")


@dataclass(frozen=True)
class Row:
    closures: int
    false: int
    topological: float
    jaccard: float
    label: float
    regions: int
    cpu: float


def main() -> None:
    print(f"{'group':<22} {'validation':<14} {'tours':>5} {'closures':>8} {'false':>5} "
          f"{'topo':>5} {'Jacc':>5} {'label':>5} {'regions':>7} {'CPU s':>6}")
    for name, settings, seeds in GROUPS:
        rows: dict[str, list[Row]] = {mode: [] for mode in MODES}
        pairs: dict[str, list[tuple[int, float]]] = {kind: [] for kind in PAIR_KINDS}
        for seed in seeds:
            runs, matches = run_tour(settings, seed)
            for mode, row in runs.items():
                rows[mode].append(row)
            for kind, found in matches.items():
                pairs[kind].extend(found)
        for mode in MODES:
            print(_line(name, mode, rows[mode]), flush=True)
        for kind in PAIR_KINDS:
            print(_pair_line(kind, pairs[kind]), flush=True)


def run_tour(settings: SimulationSettings, seed: int
             ) -> tuple[dict[str, Row], dict[str, list[tuple[int, float]]]]:
    """The rows of every mode, and the default image run's matches by kind of pair."""
    with tempfile.TemporaryDirectory(prefix="bench-closures-") as folder:
        root = Path(folder)
        measured = write_sample_tour(root / "measured", seed, settings, rendered=True)
        bare = write_sample_tour(root / "bare", seed, settings, rendered=True,
                                 measurements=False)
        runs = {"recorded": (measured, False, ViewCriteria()),
                "images": (bare, True, ViewCriteria()),
                "images, loose": (bare, True, LOOSE),
                "none": (bare, False, ViewCriteria())}
        rows = {mode: _labelled(sample, matching, criteria, root / mode.replace(", ", "-"))
                for mode, (sample, matching, criteria) in runs.items()}
        return rows, matches_by_kind(bare, root / "images" / "matches.jsonl")


PAIR_KINDS = ("same view", "look-alike", "other place")


def matches_by_kind(sample: SampleTour, journal: Path) -> dict[str, list[tuple[int, float]]]:
    """(inliers, coverage) of every pair matched, by what the two stops truly saw."""
    frames = sample.tour.frames
    found: dict[str, list[tuple[int, float]]] = {kind: [] for kind in PAIR_KINDS}
    for line in journal.read_text().splitlines()[1:]:
        match = json.loads(line)
        new, old = frames[match["new"]].truth, frames[match["old"]].truth
        if new is None or old is None or new.pose is None or old.pose is None:
            raise InternalError("a sample tour has ground truth on every frame")
        if new.place == old.place:
            if _wall(new.pose[2]) != _wall(old.pose[2]):
                continue  # one place seen facing two ways: two views, neither kind
            kind = "same view"
        else:
            kind = "look-alike" if new.label == old.label else "other place"
        found[kind].append((match["inliers"], match["coverage"]))
    return found


def _wall(heading: float) -> int:
    return round(heading / (2.0 * math.pi / WALLS)) % WALLS


def _labelled(sample, matching: bool, criteria: ViewCriteria, out: Path) -> Row:
    start = time.process_time()
    summary = label_dataset(LabelingOptions(sample.folder, out, image_matching=matching,
                                            image_criteria=criteria), io.StringIO())
    cpu = time.process_time() - start
    document = json.loads((out / "map.json").read_text())
    frames = sample.tour.frames
    place = [frames[i].truth.place for i in document["frames"]]
    false = sum(place[a] != place[b] for a, b in document["loop_closures"])
    scores = summary.accuracy
    if scores is None:
        raise InternalError("a sample tour has ground truth on every frame")
    return Row(len(document["loop_closures"]), false, scores["topological_accuracy"],
               scores["segmentation_jaccard"], scores["label_accuracy"], summary.regions, cpu)


def _pair_line(kind: str, pairs: list[tuple[int, float]]) -> str:
    if not pairs:
        return f"  pairs {kind:<12} none"
    inliers = sorted(p[0] for p in pairs)
    coverage = sorted(p[1] for p in pairs)
    return (f"  pairs {kind:<12} {len(pairs):>6}: inliers {inliers[0]}-{inliers[-1]} "
            f"(median {statistics.median(inliers):g}), coverage {coverage[0]:.2f}-"
            f"{coverage[-1]:.2f}")


def _line(group: str, mode: str, rows: list[Row]) -> str:
    def mean(field: str) -> float:
        return statistics.fmean(getattr(r, field) for r in rows)

    return (f"{group:<22} {mode:<14} {len(rows):>5} {mean('closures'):>8.1f} "
            f"{sum(r.false for r in rows):>5} {mean('topological'):>5.2f} "
            f"{mean('jaccard'):>5.2f} {mean('label'):>5.2f} {mean('regions'):>7.1f} "
            f"{mean('cpu'):>6.1f}")


if __name__ == "__main__":
    main()
