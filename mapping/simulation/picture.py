"""Pictures of simulated tours: the floor plan, the true path and the drifting odometry.

``python -m mapping.simulation.picture PNG [SEED]`` draws every family's building of
that seed (default 0) side by side, as in ``docs/region-test-ground.md``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mapping.frame import truths_of
from mapping.simulation.families import FAMILIES, HELD_OUT_FAMILIES
from mapping.simulator import LABELS, Tour

COLOURS = {"Office": "tab:blue", "Classroom": "tab:orange", "Hallway": "0.55"}
PICTURES_PER_ROW = 4


def draw_tour(axes: Any, tour: Tour, title: str) -> None:
    """Places coloured by true label (rooms outlined by region), the true path and the
    odometry (dashed) on ``axes``."""
    truth = np.array([t.pose for t in truths_of(tour.frames)])
    odometry = np.array([f.odometry for f in tour.frames])
    axes.plot(truth[:, 0], truth[:, 1], color="0.75", linewidth=0.8, zorder=1)
    axes.plot(odometry[:, 0], odometry[:, 1], "--", color="tab:red", linewidth=0.6,
              zorder=1)
    places = np.array([p.position for p in tour.places])
    colours = [COLOURS.get(p.label, "k") for p in tour.places]
    axes.scatter(places[:, 0], places[:, 1], c=colours, s=30, edgecolors="k",
                 linewidths=0.4, zorder=2)
    axes.set_title(title, fontsize=8)
    axes.set_aspect("equal", adjustable="datalim")
    axes.tick_params(labelsize=6)


def families_png(path: str | Path, seed: int = 0) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    from mapping.simulation import simulate

    columns = min(len(FAMILIES), PICTURES_PER_ROW)
    rows = -(-len(FAMILIES) // columns)
    figure, grid = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.6 * rows),
                                squeeze=False)
    try:
        cells = list(grid.flat)
        for axes, name in zip(cells, FAMILIES, strict=False):
            tour = simulate(name, seed)
            held_out = " (held out)" if name in HELD_OUT_FAMILIES else ""
            draw_tour(axes, tour, f"{name}{held_out}, seed {seed}: {len(tour.frames)} stops")
        for axes in cells[len(FAMILIES):]:
            axes.set_axis_off()
        for label in LABELS:
            cells[0].scatter([], [], color=COLOURS[label], label=label)
        cells[0].plot([], [], color="0.75", label="true path")
        cells[0].plot([], [], "--", color="tab:red", label="odometry")
        cells[0].legend(fontsize=6, loc="best")
        figure.tight_layout()
        figure.savefig(path, dpi=90)
    finally:
        plt.close(figure)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mapping.simulation.picture",
                                     description="every family's building of one seed")
    parser.add_argument("png", type=Path)
    parser.add_argument("seed", type=int, nargs="?", default=0)
    args = parser.parse_args(argv)
    families_png(args.png, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
