"""The ``credalmap`` command line: one sub-command per module of this package.

Each command module exposes ``register(subparsers)``, which adds its parser and sets
``run`` (a function of the parsed arguments returning the exit code). Command modules
import their heavy dependencies inside ``run`` so that ``credalmap --help`` stays fast.

``main`` keeps the habits of a Unix tool for every command: Ctrl-C exits with status
130 without a traceback, and output into a closed pipe (``credalmap infer | head``)
ends the command quietly with status 141, as a tool killed by SIGPIPE reports.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

COMMAND_MODULES = (
    "api.cli.check",
    "api.cli.convert",
    "api.cli.classify",
    "api.cli.infer",
    "api.cli.detect",
    "api.cli.label",
    "api.cli.serve",
)
INTERRUPTED = 130
"""128 + SIGINT, what a shell reports for a command stopped by Ctrl-C."""
BROKEN_PIPE = 141
"""128 + SIGPIPE."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="credalmap",
        description="A credal description-logic knowledge base that tells robots what places are.",
    )
    parser.add_argument("--version", action="version", version=f"credalmap {version()}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def version() -> str:
    """The installed distribution's version (the one pyproject.toml gives)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed_version

    try:
        return installed_version("credalmap")
    except PackageNotFoundError:
        return "(not installed)"


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status = int(args.run(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
    except KeyboardInterrupt:
        print(f"credalmap {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        # Python flushes stdout again at exit; pointing it at /dev/null keeps that quiet
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return BROKEN_PIPE
    return status
