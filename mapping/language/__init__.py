"""Semantic maps from natural language: descriptions and questions about regions.

People describe places egocentrically ("this is the kitchen") or allocentrically ("the
kitchen is down the hall on the left"), the way guides speak (markers, fillers,
inverted order, bare directions); ``understand`` reads a sentence into a figure and its
relations or refuses it with a column, ``LanguageModel`` grounds what was said over a
``MapView`` of the map's regions and returns ``LabelEvidence`` (Dirichlet pseudo-counts
per region and label, weighed by each speaker's reliability), and chooses yes/no
questions worth a person's time.
"""

from mapping.language.errors import DescriptionError, LanguageError, QuestionError, ViewError
from mapping.language.grounding import DEFAULT_SPEAKER, NoiseModel
from mapping.language.label_evidence import SpeakerReliability
from mapping.language.lexicon import (
    Lexicon,
    PlacesFileError,
    PlaceWords,
    Reading,
    bundled_places,
    load_places,
    places_for,
    read_places,
)
from mapping.language.model import DESCRIPTION_WEIGHT, Grounding, LanguageModel
from mapping.language.parser import parse
from mapping.language.questions import Question, QuestionCosts
from mapping.language.relations import RelationParameters
from mapping.language.reliability import ReliabilityPrior
from mapping.language.sentences import Allocentric, Egocentric, Located, Phrase, Relation
from mapping.language.understanding import Predicate, Understood, understand
from mapping.language.view import MapView, RegionView, fuse, view_of_map
from mapping.language_anchoring import LabelEvidence

__all__ = [
    "DEFAULT_SPEAKER", "DESCRIPTION_WEIGHT", "Allocentric", "DescriptionError", "Egocentric",
    "Grounding", "LabelEvidence", "LanguageError", "LanguageModel", "Lexicon", "Located",
    "MapView", "NoiseModel", "Phrase", "PlaceWords", "PlacesFileError", "Predicate",
    "Question", "QuestionCosts", "QuestionError", "Reading", "RegionView", "Relation",
    "RelationParameters", "ReliabilityPrior", "SpeakerReliability", "Understood",
    "ViewError", "bundled_places", "fuse", "load_places", "parse", "places_for",
    "read_places", "understand", "view_of_map",
]
