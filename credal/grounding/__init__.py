"""Grounding a CRALC ontology over a place and its detected objects (DESIGN.md §2)."""

from credal.grounding.domain import EvidenceClass, Objects
from credal.grounding.errors import GroundingError, UnknownObjectError
from credal.grounding.grounder import Grounder, ground
from credal.grounding.options import GroundingOptions, NegativeLabels, leaf_labels
from credal.grounding.template import Fixed, Grounding, Template

__all__ = [
    "EvidenceClass",
    "Fixed",
    "Grounder",
    "Grounding",
    "GroundingError",
    "GroundingOptions",
    "NegativeLabels",
    "Objects",
    "Template",
    "UnknownObjectError",
    "ground",
    "leaf_labels",
]
