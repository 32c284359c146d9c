"""`credalmap convert IN OUT`: an ontology from one file format to another.

Formats come from the extensions: ``.cralc``/``.txt`` (the text format), ``.owl``/``.rdf``
(RDF/XML), ``.ttl`` (Turtle), ``.nt`` (N-Triples). The input is read and validated in full
before anything is written, and the output is replaced atomically, so a bad input leaves
OUT exactly as it was. OUT may not be IN itself (by path, symbolic link or hard link):
a canonical rewrite would drop the comments and layout a person wrote.

An OWL input is imported leniently: its ALC part is written, and what was left out or
changed is reported on stderr, one line per kind of construct, then a summary.
``--strict`` refuses such an input instead.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "convert",
        help="convert an ontology between the text format and OWL (RDF/XML, Turtle, N-Triples)",
        description=(
            "Convert an ontology file; the formats come from the extensions: .cralc/.txt "
            "(text), .owl/.rdf (RDF/XML), .ttl (Turtle), .nt (N-Triples)."
        ),
    )
    parser.add_argument("input", metavar="IN", type=Path, help="ontology file to read")
    parser.add_argument("output", metavar="OUT", type=Path, help="ontology file to write")
    parser.add_argument("--strict", action="store_true",
                        help="refuse an OWL input with anything outside CRALC (cardinalities, "
                             "individuals, ...) instead of importing its ALC part")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ontology.errors import OntologyError
    from ontology.formats import (
        UnknownFormatError,
        check_extension,
        import_ontology,
        write_ontology,
    )

    try:
        check_extension(args.input)
        check_extension(args.output)
    except UnknownFormatError as error:
        print(f"credalmap convert: {error}", file=sys.stderr)
        return 2
    if _same_file(args.input, args.output):
        print(f"credalmap convert: {args.output} is the input file {args.input}: converting "
              "would overwrite it (and its comments); choose another OUT", file=sys.stderr)
        return 2
    try:
        ontology, notes = import_ontology(args.input, strict=args.strict)
    except OntologyError as error:
        for diagnostic in error.diagnostics:
            print(diagnostic, file=sys.stderr)
        return 1
    for note in notes:
        print(f"{args.input}: {note.message}", file=sys.stderr)
    try:
        write_ontology(ontology, args.output)
    except (OSError, OntologyError) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else error
        print(f"credalmap convert: cannot write {args.output}: {reason}", file=sys.stderr)
        return 1
    print(f"wrote {args.output}: {len(ontology.concepts)} concepts, {len(ontology.roles)} roles")
    return 0


def _same_file(first: Path, second: Path) -> bool:
    """Whether two paths name one file: the same resolved path, or the same inode."""
    if first.resolve() == second.resolve():
        return True
    try:
        return os.path.samefile(first, second)
    except OSError:  # one of them does not exist (yet)
        return False
