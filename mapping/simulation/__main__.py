"""``python -m mapping.simulation FAMILY SEED FOLDER``: write a family's tour as a dataset
folder (``mapping.dataset``) with ground truth, for ``credalmap label FOLDER --out DIR``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from mapping.dataset import write_folder
from mapping.frame import truths_of
from mapping.simulation import FAMILIES, simulate


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mapping.simulation", description=__doc__)
    parser.add_argument("family", choices=sorted(FAMILIES))
    parser.add_argument("seed", type=int)
    parser.add_argument("folder", type=Path)
    args = parser.parse_args(argv)
    tour = simulate(args.family, args.seed)
    write_folder(args.folder, tour.frames, tour.labels)
    truths = truths_of(tour.frames)
    print(f"{args.folder}: {len(tour.frames)} frames of {args.family} seed {args.seed}, "
          f"{len({t.place for t in truths})} places, {len({t.region for t in truths})} regions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
