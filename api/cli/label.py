"""`credalmap label`: label a recorded tour offline, locally or on a Dask cluster.

    credalmap label DATASET --out DIR [--templates DIR] [--ontology FILE]
                    [--workers N | --scheduler ADDRESS] [--batch-size N] [--seed N]

Errors go to stderr with exit status 1 (2 for bad arguments). Inputs and outputs:
docs/datasets.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "label",
        help="label a recorded dataset (folder or ROS bag) offline",
        description=(
            "Detect and classify every frame of a recorded tour, segment it into areas, "
            "build the topological map and write labels, the map and a report."
        ),
    )
    parser.add_argument("dataset", metavar="DATASET",
                        help="dataset folder, or ROS bag (.bag, ROS2 bag folder, .db3, .mcap)")
    parser.add_argument("--out", metavar="DIR", required=True, type=Path,
                        help="output folder (created; an earlier run's results are resumed)")
    parser.add_argument("--templates", metavar="DIR", type=Path,
                        help="template library (one sub-folder per object concept); "
                             "default: use the detections recorded in the dataset")
    parser.add_argument("--ontology", metavar="FILE", type=Path,
                        help="ontology file; default: the bundled indoor ontology")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", metavar="N", type=_positive,
                       help="run the frames on a Dask LocalCluster of N worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the frames on the Dask scheduler at ADDRESS (tcp://host:port)")
    parser.add_argument("--batch-size", metavar="N", type=_positive, default=8,
                        help="frames per task (default 8)")
    parser.add_argument("--seed", metavar="N", type=int, default=0,
                        help="seed of the particle filter (default 0)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from api.labeling import LabelingError, LabelingOptions, label_dataset

    options = LabelingOptions(
        dataset=Path(args.dataset), out=args.out, templates=args.templates,
        ontology=args.ontology, workers=args.workers, scheduler=args.scheduler,
        batch_size=args.batch_size, seed=args.seed,
    )
    try:
        label_dataset(options)
    except (LabelingError, OSError) as error:
        print(f"credalmap label: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("credalmap label: interrupted; run again to resume", file=sys.stderr)
        return 1
    return 0


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value
