"""`credalmap check FILE...`: validate ontology files and report every problem.

Prints ``PATH: ok (N concepts, M roles, K axioms)`` for each valid file (K counts the
statements other than declarations) and each problem of an invalid one as
``file:line:col: what is wrong`` on stderr. Exit status 0 when every file is valid, else 1.
OWL/RDF files (``.owl .rdf .ttl .nt``) are read through ``ontology.owl``, all others as
CRALC text.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ontology.model import Ontology


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "check",
        help="validate ontology files (CRALC text or OWL)",
        description="Validate ontology files and print every problem as file:line:col.",
    )
    parser.add_argument("files", nargs="+", type=Path, metavar="FILE",
                        help=".cralc text, or OWL as .owl/.rdf (RDF/XML), .ttl, .nt")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ontology.errors import OntologyError

    all_ok = True
    for path in args.files:
        try:
            ontology = _read(path)
        except OntologyError as error:
            all_ok = False
            # Every reader names the file, in the span or else in the message.
            for diagnostic in error.diagnostics:
                print(diagnostic, file=sys.stderr)
            continue
        print(f"{path}: ok ({_summary(ontology)})")
    return 0 if all_ok else 1


def _read(path: Path) -> Ontology:
    """The ontology in ``path``, read by the reader its suffix calls for."""
    from ontology.errors import Diagnostic, OntologyFormatError
    from ontology.formats import OWL_EXTENSIONS

    if not path.is_file():
        problem = "is a directory" if path.is_dir() else "no such file"
        raise OntologyFormatError([Diagnostic(None, f"{path}: {problem}")])
    if path.suffix.lower() in OWL_EXTENSIONS:
        from ontology import owl

        return owl.read(path)
    from ontology import text

    return text.read(path)


def _summary(ontology: Ontology) -> str:
    from ontology.syntax import ConceptDeclaration, RoleDeclaration, TypeDeclaration

    declarations = ConceptDeclaration | RoleDeclaration | TypeDeclaration
    statements = sum(not isinstance(a, declarations) for a in ontology.axioms)
    return f"{len(ontology.concepts)} concepts, {len(ontology.roles)} roles, {statements} axioms"
