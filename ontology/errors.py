"""The project's root exception and its two kinds, and the ontology layer's errors.

The root is here because ontology is the lowest package: every other imports it and it
imports none of them. Each layer has its own root beneath ``CredalMapError``; an
``InputError`` is refused input (a 4xx in the service), an ``InternalError`` a bug (a 500):
docs/architecture.md, "Errors".
"""

from __future__ import annotations

from dataclasses import dataclass

from ontology.syntax import Span


class CredalMapError(Exception):
    """Root of every error the project raises on purpose."""


class InputError(CredalMapError, ValueError):
    """Input the project refuses; the message says where and why, and nothing changed.

    A ``ValueError`` too, so callers that catch ``ValueError`` for bad arguments keep
    working; the service answers these (and only these, with its own refusals) with a 4xx.
    """


class InternalError(CredalMapError, RuntimeError):
    """A broken internal invariant: a bug, never the caller's input (the service: a 500)."""


@dataclass(frozen=True)
class Diagnostic:
    """One problem in an ontology: where (may be unknown for programmatic input) and what."""

    span: Span | None
    message: str

    def __str__(self) -> str:
        return f"{self.span}: {self.message}" if self.span else self.message


class OntologyError(InputError):
    """Root of the ontology layer: an ontology that cannot be accepted; ``diagnostics``
    lists every problem found. Everything this layer refuses is input (text, a file, axioms
    built in code), so its root is an ``InputError`` itself."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        self.diagnostics = list(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))


class OntologyFormatError(OntologyError):
    """A file that could not be read as an ontology at all (syntax, encoding, bad RDF)."""
