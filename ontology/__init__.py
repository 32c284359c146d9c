"""The CRALC language: syntax tree, validation, the text format and the default ontology.

OWL/RDF import-export lives in ``ontology.owl`` and is not imported here, so that using
the text format never loads owlready2 or rdflib.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from ontology.errors import OntologyError, OntologyFormatError
from ontology.grounding import GroundingRoles, NotClassifiableError, require_classifiable
from ontology.model import Ontology
from ontology.text import (
    MAX_CONCEPT_DEPTH,
    MAX_CONCEPT_SIZE,
    dumps,
    parse,
    parse_concept,
    read,
    write,
)

#: The bundled indoor spatial ontology (docs/design.md §1.7), in the text format.
DEFAULT_ONTOLOGY_PATH = Path(__file__).parent / "data" / "indoor.cralc"


@cache
def default_ontology() -> Ontology:
    """The bundled indoor ontology, read once (an ``Ontology`` is immutable, so sharing it
    is safe)."""
    return read(DEFAULT_ONTOLOGY_PATH)


__all__ = [
    "DEFAULT_ONTOLOGY_PATH",
    "GroundingRoles",
    "MAX_CONCEPT_DEPTH",
    "MAX_CONCEPT_SIZE",
    "NotClassifiableError",
    "Ontology",
    "OntologyError",
    "OntologyFormatError",
    "default_ontology",
    "dumps",
    "parse",
    "parse_concept",
    "read",
    "require_classifiable",
    "write",
]
