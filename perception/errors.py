"""Errors of the perception layer: every one names the file or folder at fault and why.

``PerceptionInputError`` is the input perception cannot use, so a caller that only wants
"this input could not be used" catches one class; the CLI prints ``str(error)`` and moves
on to the next image.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ontology.errors import CredalMapError, InputError


class PerceptionError(CredalMapError):
    """Raised by the perception layer."""


class PerceptionInputError(PerceptionError, InputError):
    """Input that perception cannot use (an image, a template folder, a setting); the
    message says which and why."""


class ImageError(PerceptionInputError):
    """An image file that cannot be used as a frame or a template."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class ImageNotFoundError(ImageError):
    """The path does not exist or is not a regular file."""


class EmptyImageError(ImageError):
    """A zero-byte file."""


class CorruptImageError(ImageError):
    """Not an image in any format we can decode, or a truncated one."""


class ImageTooLargeError(ImageError):
    """More pixels than the configured limit (checked from the header, before decoding)."""


class TemplateLibraryError(PerceptionInputError):
    """A template folder that cannot be turned into a library."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class UnknownConceptError(TemplateLibraryError):
    """A sub-folder named after a concept the ontology does not declare."""

    def __init__(self, path: str | Path, concept: str, known: Iterable[str]) -> None:
        self.concept = concept
        self.known = tuple(sorted(known))
        listing = ", ".join(self.known) if self.known else "(none)"
        super().__init__(path, f"unknown concept {concept!r}; the ontology knows: {listing}")


class EmptyTemplateFolderError(TemplateLibraryError):
    """A library folder without concept sub-folders, or a concept folder without images."""
