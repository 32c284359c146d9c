"""Ontology files by extension: the text format or one of the OWL 2 serialisations.

One place decides what an extension means, so every command that takes an ontology file
(``convert``, ``check``, ...) accepts the same ones and names them in the same error.
The OWL modules are imported only when an OWL file is actually read or written: they pull
in rdflib and owlready2, which a ``.cralc`` user never needs.
"""

from __future__ import annotations

import os
from pathlib import Path

from ontology.errors import Diagnostic, OntologyError, OntologyFormatError
from ontology.model import Ontology

TEXT_EXTENSIONS = (".cralc", ".txt")
OWL_EXTENSIONS = (".owl", ".rdf", ".ttl", ".nt")
KNOWN_EXTENSIONS = TEXT_EXTENSIONS + OWL_EXTENSIONS


class UnknownFormatError(OntologyError):
    """A path whose extension names no ontology format."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        super().__init__([Diagnostic(
            None,
            f"{path}: unknown ontology file extension {Path(path).suffix or '(none)'!r}; "
            f"known: {', '.join(KNOWN_EXTENSIONS)}",
        )])


def check_extension(path: str | os.PathLike[str]) -> None:
    """Raise UnknownFormatError unless ``path`` has one of KNOWN_EXTENSIONS."""
    if Path(path).suffix.lower() not in KNOWN_EXTENSIONS:
        raise UnknownFormatError(path)


def read_ontology(path: str | os.PathLike[str]) -> Ontology:
    """Read ``path`` in the format its extension names (OntologyError if it is not valid).
    An OWL file is read strictly (``ontology.owl.read``); one refused for constructs
    outside CRALC is refused with the way in for any OWL 2 file added: the lenient
    import of ``convert``, whose output a user completes by hand (roots, intervals)."""
    check_extension(path)
    if Path(path).suffix.lower() in TEXT_EXTENSIONS:
        from ontology import text

        return text.read(path)
    from ontology import owl
    from ontology.owl_report import UNSUPPORTED

    try:
        return owl.read(path)
    except OntologyFormatError as error:
        if not any(UNSUPPORTED in d.message for d in error.diagnostics):
            raise
        raise OntologyFormatError([*error.diagnostics, Diagnostic(None, (
            f"{path}: read as a CRALC ontology in OWL, which it is not; `credalmap convert "
            f"{path} {Path(path).with_suffix('.cralc').name}` imports the ALC part of any "
            "OWL 2 file and reports the rest (docs/owl-annotations.md)"))]) from error




def import_ontology(path: str | os.PathLike[str],
                    strict: bool = False) -> tuple[Ontology, list[Diagnostic]]:
    """The ontology in ``path`` and what its import left out or changed: an OWL file's ALC
    part unless ``strict`` (``ontology.owl.import_file``); a text file has nothing to say."""
    check_extension(path)
    if Path(path).suffix.lower() in TEXT_EXTENSIONS:
        return read_ontology(path), []
    from ontology import owl

    imported = owl.import_file(path, strict=strict)
    return imported.ontology, imported.notes()


def write_ontology(ontology: Ontology, path: str | os.PathLike[str]) -> None:
    """Write ``ontology`` to ``path`` atomically, in the format its extension names."""
    check_extension(path)
    if Path(path).suffix.lower() in TEXT_EXTENSIONS:
        from ontology import text

        text.write(ontology, path)
        return
    from ontology import owl

    owl.write(ontology, path)
