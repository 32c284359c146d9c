"""Grounding a CRALC ontology over a place and its detected objects (docs/design.md §2)."""

from credal.grounding.cost import MAX_GROUNDING_DEPTH, GroundingCost
from credal.grounding.domain import EvidenceClass, Objects
from credal.grounding.errors import GroundingError, UnknownObjectError
from credal.grounding.grounder import Grounder, ground
from credal.grounding.options import GroundingOptions, leaf_labels
from credal.grounding.template import Fixed, Grounding, Template

__all__ = [
    "EvidenceClass",
    "MAX_GROUNDING_DEPTH",
    "Fixed",
    "Grounder",
    "GroundingCost",
    "Grounding",
    "GroundingError",
    "GroundingOptions",
    "Objects",
    "Template",
    "UnknownObjectError",
    "ground",
    "leaf_labels",
]
