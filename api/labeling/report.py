"""report.html: one self-contained page (figures embedded as base64 PNG, no links out)
that a person can open from the output folder or mail around."""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from api.labeling.source import Skipped


@dataclass(frozen=True)
class Figure:
    title: str
    png: bytes


def render(
    title: str,
    summary: Mapping[str, object],
    accuracy: Mapping[str, float] | None,
    timings: Sequence[Mapping[str, object]],
    figures: Sequence[Figure],
    skipped: Sequence[Skipped],
) -> str:
    parts = [
        "<!DOCTYPE html>",
        f"<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
        "td,th{border:1px solid #bbb;padding:2px 8px;text-align:left}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        "<h2>Summary</h2>", _table(["", ""], [[k, v] for k, v in summary.items()]),
    ]
    if accuracy is not None:
        parts += ["<h2>Accuracy against the recorded ground truth</h2>",
                  _table(["measure", "value"], [[k, f"{v:.4f}"] for k, v in accuracy.items()])]
    if timings:
        columns = list(timings[0])
        parts += ["<h2>Metric maps: optimisation times</h2>",
                  _table(columns, [[row[c] for c in columns] for row in timings])]
    for figure in figures:
        data = base64.b64encode(figure.png).decode("ascii")
        parts += [f"<h2>{html.escape(figure.title)}</h2>",
                  f"<img alt='{html.escape(figure.title)}' src='data:image/png;base64,{data}'>"]
    parts.append(f"<h2>Skipped frames ({len(skipped)})</h2>")
    if skipped:
        parts.append(_table(["frame", "where", "reason"],
                            [["" if s.frame is None else s.frame, s.where, s.reason]
                             for s in skipped]))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>"
                   for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"
