"""Errors of the language layer; each says where the problem is (a column, an id, a field)."""

from __future__ import annotations

from mapping.errors import MappingError
from ontology.errors import InputError


class LanguageError(MappingError, InputError):
    """Base of every error the language model raises on bad input; nothing was changed."""


class DescriptionError(LanguageError):
    """A sentence the grammar cannot read, or reads but cannot understand.

    ``column`` is 1-based into ``text`` (``len(text) + 1`` when the sentence ended too
    early), so a UI can underline the place where reading stopped. ``kind`` says why, in
    one word: ``unreadable`` (no form of the grammar), ``not-a-place`` (a phrase that
    names no place: "this is it"), ``floor`` (what a one-floor map cannot hold:
    "upstairs"), ``pointing`` ("over there"), ``question``, ``route`` ("turn left"),
    ``chit-chat`` (nothing left once the fillers are gone: "okay").
    """

    def __init__(self, text: str, column: int, reason: str, kind: str = "unreadable") -> None:
        self.text = text
        self.column = column
        self.reason = reason
        self.kind = kind
        super().__init__(f"column {column}: {reason} in {text!r}")


class ViewError(LanguageError):
    """A region view that cannot be used: duplicate ids, unknown labels, non-finite numbers."""


class QuestionError(LanguageError, LookupError):
    """An answer to a question that was never asked or was already answered."""
