"""The error of the dataset readers: it names the file and where in it."""

from __future__ import annotations

from mapping.errors import MappingError
from ontology.errors import InputError


class DatasetError(MappingError, InputError):
    """A recorded tour that cannot be read; the message starts with ``file[:line]``."""

    def __init__(self, where: str, reason: str) -> None:
        super().__init__(f"{where}: {reason}")
        self.where = where
        self.reason = reason
