"""`credalmap infer`: bounds of P(X=1 | evidence) for a UAI INTERVAL credal network.

Variables are named by their UAI index throughout (network file, evidence file,
``--query`` and output). With ``--json`` stdout carries exactly one JSON object, so the
command can sit in a pipeline; everything else (the engine ``auto`` picked, errors) goes
to stderr. Errors name the file, line or variable and exit with status 1.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from ontology.errors import InputError

if TYPE_CHECKING:
    from credal.network import CredalNetwork, Result

ENGINES = ("auto", "l2u", "exact")
EXACT_SECONDS = 10.0
"""Default CPU time of ``--engine exact`` before it gives up and says so."""


class QueryError(InputError):
    """A ``--query`` list naming something that is not a variable of the network."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "infer",
        help="bound P(X=1 | evidence) in a UAI INTERVAL credal network",
        description=(
            "Bound P(X=1 | evidence) for every unobserved variable of a binary credal "
            "network in UAI INTERVAL format. Variables are UAI indices."
        ),
    )
    parser.add_argument("network", metavar="NET", help="network file (UAI INTERVAL format)")
    parser.add_argument(
        "--evidence", metavar="FILE", help="UAI evidence file: N var value var value ..."
    )
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default="auto",
        help="l2u (loopy 2U), exact (credal variable elimination) or auto (default: exact "
        "on small networks, l2u otherwise)",
    )
    parser.add_argument(
        "--time-limit",
        metavar="SECONDS",
        type=float,
        default=EXACT_SECONDS,
        help=f"CPU time the exact engine may take for all variables (default {EXACT_SECONDS:g})",
    )
    parser.add_argument(
        "--query", metavar="VARS", help="comma-separated variable indices to report (default: all)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print one JSON object and nothing else on stdout"
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from credal.inference import InferenceError, OutOfTime, infer
    from credal.network import NetworkError
    from credal.readwrite import FormatError, evidence, uai

    if not args.time_limit > 0:
        return _fail(f"--time-limit must be a positive number of seconds, not {args.time_limit:g}")
    try:
        network = uai.read(args.network)
        observed = evidence.read(args.evidence, network) if args.evidence else None
        wanted = _query(args.query, network, args.network)
        result = infer(network, observed, engine=args.engine, time_limit=args.time_limit,
                       nodes=wanted)
    except OutOfTime:
        return _fail(
            f"the exact engine ran out of its {args.time_limit:g} s (--time-limit) on "
            f"{args.network}: raise it, or use --engine l2u (approximate on loopy networks)"
        )
    except OSError as error:
        return _fail(f"cannot read {error.filename or args.network}: {error.strerror}")
    except (FormatError, InferenceError, NetworkError, QueryError) as error:
        return _fail(str(error))
    if args.engine == "auto":
        print(f"credalmap infer: engine auto picked {result.engine}", file=sys.stderr)

    hidden = set(observed.hard) if observed else set()
    ids = uai.variable_ids(network)
    marginals = {
        ids[node]: result[node]
        for node in sorted(wanted, key=ids.__getitem__)
        if node not in hidden
    }
    if args.json:
        document = {
            "engine": result.engine,
            "converged": bool(result.converged),
            "sweeps": int(result.sweeps),
            "marginals": {str(var): [lo, hi] for var, (lo, hi) in marginals.items()},
        }
        print(json.dumps(document))
    else:
        _print_table(result, marginals)
    return 0


def _query(text: str | None, network: CredalNetwork, source: str) -> list[int]:
    """Node indices of the ``--query`` variables (UAI ids), or every node when absent."""
    from credal.readwrite import uai

    if text is None:
        return list(range(len(network)))
    node_of = {variable: node for node, variable in enumerate(uai.variable_ids(network))}
    nodes: list[int] = []
    for item in text.split(","):
        try:
            variable = int(item)
        except ValueError:
            raise QueryError(f"--query: {item.strip()!r} is not a variable index") from None
        if variable not in node_of:
            raise QueryError(
                f"--query: variable {variable} is not in {source} (variables 0..{len(network) - 1})"
            )
        nodes.append(node_of[variable])
    return nodes


def _print_table(result: Result, marginals: dict[int, tuple[float, float]]) -> None:
    converged = "yes" if result.converged else "NO"
    print(f"engine {result.engine}, converged {converged}, sweeps {result.sweeps}")
    print(f"{'variable':>8}  {'lower':>10}  {'upper':>10}")
    for variable, (lower, upper) in marginals.items():
        print(f"{variable:>8}  {lower:>10.6f}  {upper:>10.6f}")


def _fail(message: str) -> int:
    print(f"credalmap infer: {message}", file=sys.stderr)
    return 1
