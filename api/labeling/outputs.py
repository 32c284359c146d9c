"""Writers of the run's tables and documents: labels.csv, skipped.csv, the JSON files.

Everything written here is a function of the data alone (fixed column order, sorted
keys, numbers at fixed precision), so the same dataset labelled in-process or on a
Dask cluster gives byte-identical ``labels.csv`` and ``map.json``. Timings, which
vary from run to run, go to ``timings.json`` only.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from api.labeling.source import Skipped
from mapping.posterior import most_probable_label

LABELS_CSV = "labels.csv"
SKIPPED_CSV = "skipped.csv"
MAP_JSON = "map.json"
MAP_PNG = "map.png"
TIMINGS_JSON = "timings.json"
ACCURACY_JSON = "accuracy.json"
REPORT_HTML = "report.html"
DIGITS = 6


@dataclass(frozen=True)
class LabelRow:
    """One labelled frame: where it is in the map and what it is."""

    frame: int
    time: float
    area: int | None
    region: int
    intervals: dict[str, tuple[float, float]]
    label_mean: dict[str, float]


def number(value: float) -> str:
    """Fixed, short, locale-free text of a float (``DIGITS`` significant digits)."""
    return f"{value:.{DIGITS}g}"


def seconds(value: float) -> str:
    """A time stamp to the microsecond, without trailing zeros: a bag's stamps are
    seconds since 1970, where significant digits would keep only the year."""
    return f"{value:.6f}".rstrip("0").rstrip(".")


def write_labels(path: Path, rows: Sequence[LabelRow], concepts: Sequence[str],
                 labels: Sequence[str]) -> None:
    header = ["frame", "time", "area", "region", "label"]
    header += [f"{c}_{end}" for c in concepts for end in ("lower", "upper")]
    header += [f"{label}_mean" for label in labels]
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(header)
        for row in rows:
            bounds = [number(v) for c in concepts for v in row.intervals[c]]
            means = [number(row.label_mean[label]) for label in labels]
            area = "" if row.area is None else str(row.area)
            label = most_probable_label(row.label_mean)
            writer.writerow([row.frame, seconds(row.time), area, row.region, label, *bounds,
                             *means])


def write_skipped(path: Path, skipped: Sequence[Skipped]) -> None:
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["frame", "where", "reason"])
        for item in skipped:
            writer.writerow(["" if item.frame is None else item.frame, item.where, item.reason])


def write_json(path: Path, document: Any) -> None:
    path.write_text(json.dumps(_rounded(document), indent=1, sort_keys=True) + "\n",
                    encoding="utf-8")


def _rounded(value: Any) -> Any:
    """Floats at ``DIGITS`` significant digits, recursively."""
    if isinstance(value, float):
        return float(number(value))
    if isinstance(value, dict):
        return {str(k): _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value
