"""Semantic maps from natural language: descriptions and questions about regions.

People describe places egocentrically ("this is the kitchen") or allocentrically ("the
kitchen is down the hall"); ``LanguageModel`` grounds them over a ``MapView`` of the
map's regions and returns ``LabelEvidence`` (Dirichlet pseudo-counts per region and
label), and chooses yes/no questions that reduce the uncertainty of its groundings.
"""

from mapping.language.errors import DescriptionError, LanguageError, QuestionError, ViewError
from mapping.language.grounding import NoiseModel
from mapping.language.lexicon import DEFAULT_SYNONYMS, Lexicon
from mapping.language.model import DESCRIPTION_WEIGHT, Grounding, LanguageModel
from mapping.language.parser import parse
from mapping.language.questions import Question, QuestionCosts
from mapping.language.relations import RelationParameters
from mapping.language.sentences import Allocentric, Egocentric, Phrase, Relation
from mapping.language.view import MapView, RegionView, fuse, view_of_map
from mapping.language_anchoring import LabelEvidence

__all__ = [
    "DEFAULT_SYNONYMS", "DESCRIPTION_WEIGHT", "Allocentric", "DescriptionError", "Egocentric",
    "Grounding", "LabelEvidence", "LanguageError", "LanguageModel", "Lexicon", "MapView",
    "NoiseModel", "Phrase", "Question", "QuestionCosts", "QuestionError", "RegionView",
    "Relation", "RelationParameters", "ViewError", "fuse", "parse", "view_of_map",
]
