"""The ``credalmap`` command line: one sub-command per module of this package.

Each command module exposes ``register(subparsers)``, which adds its parser and sets
``run`` (a function of the parsed arguments returning the exit code). Command modules
import their heavy dependencies inside ``run`` so that ``credalmap --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="credalmap",
        description="A credal description-logic knowledge base that tells robots what places are.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.run(args) or 0)
