"""A picture of the map: nodes and edges, regions coloured by label.

It draws what it is given (``TopologicalMap.render_png`` gives the most probable poses
and the map's regions), so it depends on no map type.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np

from mapping.posterior import UNKNOWN


class DrawnRegion(Protocol):
    """What a region needs for its picture (``TopologicalMap.regions()`` items have it)."""

    @property
    def id(self) -> int: ...

    @property
    def nodes(self) -> Sequence[int]: ...

    @property
    def label(self) -> str: ...


def render_png(
    labels: Sequence[str],
    poses: np.ndarray,
    loop_closures: Iterable[tuple[int, int]],
    regions: Iterable[DrawnRegion],
    size_inches: float = 6.0,
) -> bytes:
    """PNG bytes: odometry edges grey (between consecutive ``poses``, rows x, y, theta),
    loop closures red dashed, nodes coloured by the most probable label of their region,
    light grey for a region that is ``unknown`` (its stops saw nothing), one legend entry
    per label (and for unknown when a region is)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    palette = plt.get_cmap("tab10")
    colour = {label: palette(i % 10) for i, label in enumerate(labels)}
    drawn = list(regions)
    if any(region.label not in colour for region in drawn):
        colour[UNKNOWN] = (0.85, 0.85, 0.85, 1.0)  # light grey
    figure, axes = plt.subplots(figsize=(size_inches, size_inches))
    try:
        axes.plot(poses[:, 0], poses[:, 1], color="0.6", linewidth=1, zorder=1)
        for old, new in loop_closures:
            axes.plot(poses[[old, new], 0], poses[[old, new], 1], "r--", linewidth=1,
                      zorder=2)
        for region in drawn:
            nodes = list(region.nodes)
            axes.scatter(poses[nodes, 0], poses[nodes, 1], color=colour[region.label], s=40,
                         zorder=3, edgecolors="k", linewidths=0.5)
            centre = poses[nodes, :2].mean(axis=0)
            axes.annotate(f"{region.id}:{region.label}", centre, fontsize=7)
        for label, shade in colour.items():
            axes.scatter([], [], color=shade, label=label)
        axes.legend(loc="best", fontsize=7)
        axes.set_aspect("equal", adjustable="datalim")
        axes.set_xlabel("x [m]")
        axes.set_ylabel("y [m]")
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=80)
        return buffer.getvalue()
    finally:
        plt.close(figure)
