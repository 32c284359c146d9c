"""``python -m mapping.simulation FAMILY SEED FOLDER``: write a family's tour as a dataset
folder (``mapping.dataset``) with ground truth, for ``credalmap label FOLDER --out DIR``.

``ring`` is the simulator's own ring of rooms, furnished from an ontology's definitions
(``--ontology FILE``, default the bundled one; ``--corridor`` names the ring's label)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from mapping.dataset import write_folder
from mapping.frame import truths_of
from mapping.simulation import FAMILIES, simulate
from mapping.simulation.ontology_furnishing import settings_of
from mapping.simulator import simulate_tour
from ontology.errors import InputError
from ontology.model import Ontology

RING = "ring"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mapping.simulation", description=__doc__)
    parser.add_argument("family", choices=[RING, *sorted(FAMILIES)])
    parser.add_argument("seed", type=int)
    parser.add_argument("folder", type=Path)
    parser.add_argument("--ontology", type=Path, help="ring: the ontology to furnish from")
    parser.add_argument("--corridor", help="ring: the region label of the ring (default: "
                                           "the ontology's last region label)")
    args = parser.parse_args(argv)
    if args.family == RING:
        try:
            tour = simulate_tour(args.seed, settings_of(_ontology(args.ontology),
                                                        args.corridor))
        except (InputError, OSError) as error:
            parser.error(str(error))
    else:
        tour = simulate(args.family, args.seed)
    write_folder(args.folder, tour.frames, tour.labels)
    truths = truths_of(tour.frames)
    print(f"{args.folder}: {len(tour.frames)} frames of {args.family} seed {args.seed}, "
          f"{len({t.place for t in truths})} places, {len({t.region for t in truths})} regions")
    return 0


def _ontology(path: Path | None) -> Ontology:
    from ontology import default_ontology
    from ontology.formats import read_ontology

    return default_ontology() if path is None else read_ontology(path)


if __name__ == "__main__":
    sys.exit(main())
