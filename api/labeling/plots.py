"""The report's figures as PNG bytes (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from api.labeling.outputs import LabelRow
    from mapping.topological_map import RegionSummary

DPI = 80


def interval_bands(rows: Sequence[LabelRow], concepts: Sequence[str]) -> bytes:
    """One panel per place concept: the band [lower, upper] over time."""
    plt = _pyplot()
    figure, axes = plt.subplots(len(concepts), 1, sharex=True, squeeze=False,
                                figsize=(8, 1.4 * len(concepts) + 0.6))
    times = [row.time for row in rows]
    palette = plt.get_cmap("tab10")
    for i, (concept, panel) in enumerate(zip(concepts, axes[:, 0], strict=True)):
        lower = [row.intervals[concept][0] for row in rows]
        upper = [row.intervals[concept][1] for row in rows]
        colour = palette(i % 10)
        panel.fill_between(times, lower, upper, step="mid", color=colour, alpha=0.4)
        for bound in (lower, upper):  # edges, so that a point interval still shows
            panel.step(times, bound, where="mid", color=colour, linewidth=0.8)
        panel.set_ylim(0.0, 1.0)
        panel.set_ylabel(concept, rotation=0, ha="right", fontsize=8)
        panel.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    figure.suptitle("P(place concept | objects seen) per frame", fontsize=9)
    return _png(figure)


def region_objects(regions: Sequence[RegionSummary]) -> bytes:
    """Grouped bars: per region of the map, how many of each object concept it holds."""
    plt = _pyplot()
    concepts = sorted({name for region in regions for name in region.objects})
    figure, axes = plt.subplots(figsize=(8, 3.5))
    width = 0.8 / max(1, len(concepts))
    palette = plt.get_cmap("tab20")
    for k, concept in enumerate(concepts):
        positions = [i + k * width for i in range(len(regions))]
        values = [region.objects.get(concept, 0) for region in regions]
        axes.bar(positions, values, width, label=concept, color=palette(k % 20))
    axes.set_xticks([i + 0.4 - width / 2 for i in range(len(regions))])
    axes.set_xticklabels([f"{r.id}\n{r.label}" for r in regions], fontsize=7)
    axes.set_ylabel("objects (largest count at one stop)")
    if concepts:
        axes.legend(fontsize=7, ncol=4)
    return _png(figure)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    return pyplot


def _png(figure: Figure) -> bytes:
    buffer = io.BytesIO()
    try:
        figure.tight_layout()
        figure.savefig(buffer, format="png", dpi=DPI)
    finally:
        _pyplot().close(figure)
    return buffer.getvalue()
