"""`credalmap classify`: interval probabilities of the place concepts from detected objects.

    credalmap classify --objects Chair=3,Table=1,Monitor=1,Cabinet=1,Door=1 [--json]
                       [--engine l2u|exact|auto] [--time-limit SECONDS]

With ``--json`` stdout carries exactly one JSON object ``{"Office": {"lower": L,
"upper": U}, ...}`` (with exact or auto each entry names its engine); otherwise a table,
then the engine and whether it converged, and for exact or auto a column naming the
engine of each row. Errors go to stderr with exit status 1, among them an ontology whose
places cannot be classified (``ontology.require_classifiable``: no place or object root).
Where the objects come from is decided by ``objects_from_args`` alone
(docs/command-line.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from ontology.errors import InputError

if TYPE_CHECKING:
    from credal.classify import Classification
    from ontology.model import Ontology

ENGINES = ("l2u", "exact", "auto")


class ObjectsError(InputError):
    """Command-line arguments that do not describe a list of detected objects."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "classify",
        help="classify a place from the objects detected in it",
        description=(
            "Bound the probability of every place concept (those under the ontology's "
            "place root: Office, Hallway, ... in the bundled one) for a place in which the "
            "given objects were detected."
        ),
    )
    parser.add_argument(
        "--ontology", metavar="FILE",
        help="ontology file (.cralc, .owl, .ttl, ...); default: the bundled indoor ontology",
    )
    parser.add_argument(
        "--objects", metavar="COUNTS",
        help="detected objects as LABEL=COUNT pairs, e.g. Chair=3,Table=1,Door=1",
    )
    parser.add_argument(
        "--engine", choices=ENGINES, default="l2u",
        help="l2u (loopy 2U on the lifted network, default); exact (the exact bounds over "
             "the credal set, or an inner bracket where they take longer than the time "
             "limit); auto (exact where it is quick, l2u elsewhere)",
    )
    parser.add_argument(
        "--time-limit", type=float, metavar="SECONDS",
        help="CPU time of the exact engine for all place concepts (default 10 for exact, "
             "1 for auto)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object and nothing else on stdout"
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from credal.classify import classify
    from credal.grounding import GroundingError
    from credal.inference import InferenceError
    from ontology import require_classifiable
    from ontology.errors import OntologyError
    from ontology.formats import UnknownFormatError

    if args.time_limit is not None and not args.time_limit > 0:
        print("credalmap classify: --time-limit must be a positive number of seconds",
              file=sys.stderr)
        return 1
    try:
        ontology = _ontology(args.ontology)
        require_classifiable(ontology)
        result = classify(ontology, objects_from_args(args), engine=args.engine,
                          seconds=args.time_limit)
    except (OntologyError, UnknownFormatError, ObjectsError, GroundingError,
            InferenceError) as error:
        print(f"credalmap classify: {error}", file=sys.stderr)
        return 1
    print(json.dumps(result.to_json()) if args.json else _table(result))
    return 0


def objects_from_args(args: argparse.Namespace) -> dict[str, int]:
    """The detected objects the arguments describe (``--objects`` counts)."""
    if args.objects is None:
        raise ObjectsError("no objects given: use --objects LABEL=COUNT[,LABEL=COUNT...]")
    return parse_counts(args.objects)


def parse_counts(text: str) -> dict[str, int]:
    """``"Chair=3,Table=1"`` -> ``{"Chair": 3, "Table": 1}``; each count an integer >= 0."""
    if not text.strip():
        raise ObjectsError("--objects is empty: expected LABEL=COUNT[,LABEL=COUNT...]")
    counts: dict[str, int] = {}
    for position, item in enumerate(text.split(","), start=1):
        label, sign, count = (part.strip() for part in item.partition("="))
        where = f"--objects item {position} ({item.strip()!r})"
        if not label or not sign:
            raise ObjectsError(f"{where}: expected LABEL=COUNT")
        if not (count.isascii() and count.isdigit()):
            raise ObjectsError(f"{where}: the count must be an integer >= 0")
        if label in counts:
            raise ObjectsError(f"{where}: {label} is listed twice")
        counts[label] = int(count)
    return counts


def _ontology(path: str | None) -> Ontology:
    if path is None:
        from ontology import default_ontology

        return default_ontology()
    from ontology.formats import read_ontology

    return read_ontology(path)


def _table(result: Classification) -> str:
    from credal.classify import SEARCH

    width = max(len("place"), *(len(c) for c in result.intervals))
    sourced = result.engine != "l2u"
    lines = [f"{'place':<{width}}  lower   upper" + ("   engine" if sourced else "")]
    for concept, (lo, hi) in result.intervals.items():
        line = f"{concept:<{width}}  {lo:.4f}  {hi:.4f}"
        if sourced:
            line += f"  {result.sources[concept]}"
        if concept in result.l2u:
            low, high = result.l2u[concept]
            line += f" (width {hi - lo:.4f}; l2u {low:.4f} {high:.4f})"
        lines.append(line)
    state = "converged" if result.converged else "did NOT converge"
    loop = f"{state} after {result.sweeps} sweeps (largest last change {result.change:.1e})"
    if not sourced:
        lines.append(f"engine: l2u, {loop}")
        return "\n".join(lines)
    used = set(result.sources.values())
    lines.append(f"engine: {result.engine}")
    if "exact" in used:
        lines.append("  exact: the bounds over the whole credal set")
    if SEARCH in used:
        lines.append(
            "  search: exact ran out of time, so this is an inner bracket: probabilities "
            "that members of the credal set attain (the exact interval contains it), "
            "with its width and l2u's interval beside it"
        )
    if "l2u" in used or SEARCH in used:
        lines.append(f"  l2u: {loop}")
    return "\n".join(lines)
