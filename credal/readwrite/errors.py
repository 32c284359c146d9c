"""Errors of the file readers and writers, each naming where the input went wrong."""

from __future__ import annotations

from credal.errors import CredalError
from ontology.errors import InputError


class FormatError(CredalError, InputError):
    """Malformed input: ``source:line[:column]: message``, so a user can jump to the spot."""

    def __init__(self, source: str, line: int, message: str, column: int | None = None) -> None:
        self.source = source
        self.line = line
        self.column = column
        self.message = message
        where = f"{source}:{line}" if column is None else f"{source}:{line}:{column}"
        super().__init__(f"{where}: {message}")


class UAIFormatError(FormatError):
    """A UAI INTERVAL network file that is not a valid binary credal network."""


class EvidenceFormatError(FormatError):
    """A UAI evidence file that is malformed or does not fit the network."""


class UnsupportedNetworkError(CredalError, InputError):
    """A network the target format cannot represent (lifted edges, huge gates, bad vertex)."""
