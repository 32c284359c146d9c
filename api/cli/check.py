"""`credalmap check FILE...`: validate ontology files and report every problem.

Prints ``PATH: ok (N concepts, M roles, K axioms)`` for each valid file (K counts the
statements other than declarations) and each problem of an invalid one as
``file:line:col: what is wrong`` on stderr; a warning (valid, but e.g. its places cannot be
classified yet) as ``file:line:col: warning: ...``. When there was any problem, a last
line sums them up. Exit status 0 when every file is valid, else 1.

OWL/RDF files (``.owl .rdf .ttl .nt``) are read through ``ontology.owl``: the ALC part is
imported and what is left out is reported as warnings, one line per kind of construct;
``--strict`` refuses such a file instead. All other files are CRALC text.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ontology.errors import Diagnostic
    from ontology.model import Ontology


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "check",
        help="validate ontology files (CRALC text or OWL)",
        description="Validate ontology files and print every problem as file:line:col.",
    )
    parser.add_argument("files", nargs="+", type=Path, metavar="FILE",
                        help=".cralc text, or OWL as .owl/.rdf (RDF/XML), .ttl, .nt")
    parser.add_argument("--strict", action="store_true",
                        help="refuse an OWL file with anything outside CRALC (cardinalities, "
                             "individuals, ...) instead of importing its ALC part")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ontology.errors import OntologyError

    errors = warnings = invalid = 0
    for path in args.files:
        try:
            ontology, notes = _read(path, args.strict)
        except OntologyError as error:
            invalid += 1
            errors += len(error.diagnostics)
            # Every reader names the file, in the span or else in the message.
            for diagnostic in error.diagnostics:
                print(diagnostic, file=sys.stderr)
            continue
        found = [*notes, *ontology.warnings]
        warnings += len(found)
        for warning in found:
            print(_warning(path, warning), file=sys.stderr)
        print(f"{path}: ok ({_summary(ontology)}{_count(len(found), 'warning', ', ')})")
    if errors or warnings:
        print(f"check: {_count(errors, 'error')}, {_count(warnings, 'warning')}; {invalid} of "
              f"{_count(len(args.files), 'file')} invalid", file=sys.stderr)
    return 1 if invalid else 0


def _read(path: Path, strict: bool) -> tuple[Ontology, list[Diagnostic]]:
    """The ontology in ``path`` and the import's notes, read by the reader its suffix
    calls for (any suffix but OWL's is the text format)."""
    from ontology.errors import Diagnostic, OntologyFormatError
    from ontology.formats import OWL_EXTENSIONS, import_ontology

    if not path.is_file():
        problem = "is a directory" if path.is_dir() else "no such file"
        raise OntologyFormatError([Diagnostic(None, f"{path}: {problem}")])
    if path.suffix.lower() in OWL_EXTENSIONS:
        return import_ontology(path, strict)
    from ontology import text

    return text.read(path), []


def _warning(path: Path, warning: Diagnostic) -> str:
    where = warning.span if warning.span is not None else path
    return f"{where}: warning: {warning.message}"


def _count(number: int, noun: str, lead: str = "") -> str:
    """``3 errors``, ``1 warning``; nothing at all for 0 when ``lead`` is given."""
    if lead and not number:
        return ""
    return f"{lead}{number} {noun}{'' if number == 1 else 's'}"


def _summary(ontology: Ontology) -> str:
    from ontology.syntax import (
        GROUNDING_DECLARATIONS,
        ConceptDeclaration,
        RoleDeclaration,
        TypeDeclaration,
    )

    declarations = (ConceptDeclaration, RoleDeclaration, TypeDeclaration, *GROUNDING_DECLARATIONS)
    statements = sum(not isinstance(a, declarations) for a in ontology.axioms)
    return f"{len(ontology.concepts)} concepts, {len(ontology.roles)} roles, {statements} axioms"
