"""The root of the mapping layer's errors, and the error of input the map refuses."""

from __future__ import annotations

from ontology.errors import CredalMapError, InputError


class MappingError(CredalMapError):
    """Raised by the mapping layer (the map, its snapshots, datasets, language)."""


class MapInputError(MappingError, InputError):
    """Input the map refuses (an observation, settings, evidence, frames to score); the
    message names the item and why, and the map is unchanged."""
