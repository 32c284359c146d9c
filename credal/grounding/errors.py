"""Errors of grounding: each names the concept, individual or object that caused it."""

from __future__ import annotations

from collections.abc import Iterable

from credal.errors import CredalError
from ontology.errors import InputError


class GroundingError(CredalError, InputError):
    """An ontology, option or object list that cannot be grounded into a credal network."""


class UnknownObjectError(GroundingError):
    """A detected object whose label is not one of the labels the detector can report.

    ``label`` is the offending label and ``known`` the accepted ones, so a caller (the CLI,
    the REST layer) can show the user what they could have meant.
    """

    def __init__(self, label: str, known: Iterable[str]) -> None:
        self.label = label
        self.known = tuple(sorted(known))
        super().__init__(
            f"unknown object concept {label!r}; known labels: {', '.join(self.known)}"
        )
