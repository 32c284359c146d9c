"""CRALC names for the IRIs of an OWL file's classes and properties.

A class of the ontology's own namespace is named by its local name, as our own exports
write it. Anything else is named too, when importing leniently: a class of an imported
ontology or of a foreign namespace by its local name (``cora:Robot`` is ``Robot``), a local
name that is no CRALC name made into one (``has-part`` is ``has_part``, ``3D`` is ``_3D``,
a keyword gets a trailing ``_``), and when two IRIs would get one name, the one of the
ontology's namespace keeps it and the other takes its namespace's prefix
(``core_Robot``). Every such naming is reported; a strict import refuses them instead.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from rdflib import URIRef

from ontology.owl_report import Finding
from ontology.printer import is_name

_NOT_NAME = re.compile(r"[^A-Za-z0-9_]")


def local_name(iri: str) -> str:
    """The part of an IRI after its last ``#``, else after its last ``/`` or ``:``."""
    stripped = iri.rstrip("#/")
    for separator in ("#", "/", ":"):
        if separator in stripped:
            return stripped.rsplit(separator, 1)[1]
    return stripped


def _as_name(text: str) -> str:
    name = _NOT_NAME.sub("_", text) or "unnamed"
    if name[0].isdigit():
        name = "_" + name
    return name if is_name(name) else name + "_"


class Namer:
    """Names every IRI of ``entities`` at once, so that clashes are settled the same way
    whatever order the reader meets them in: the ontology's namespace first, then by IRI."""

    def __init__(self, namespace: str, entities: Iterable[URIRef],
                 prefixes: dict[str, str]) -> None:
        self.namespace = namespace
        self.prefixes = prefixes
        self.names: dict[URIRef, str] = {}
        self.findings: list[Finding] = []
        self._pending: dict[URIRef, list[Finding]] = {}
        self._iris: dict[str, URIRef] = {}
        taken: set[str] = set()
        home = sorted(e for e in set(entities) if self.is_home(e))
        foreign = sorted(e for e in set(entities) if not self.is_home(e))
        for iri in [*home, *foreign]:
            self._pending[iri] = []
            self.names[iri] = self._choose(iri, taken)
            taken.add(self.names[iri])

    def iri_of(self, name: str) -> URIRef | None:
        """The IRI named ``name`` (None if there is none)."""
        if len(self._iris) != len(self.names):
            self._iris = {n: i for i, n in self.names.items()}
        return self._iris.get(name)

    def is_home(self, iri: URIRef) -> bool:
        return iri.startswith(self.namespace) and len(iri) > len(self.namespace)

    def name(self, iri: URIRef) -> str:
        """The name of ``iri``; how it was named is reported the first time it is used."""
        if iri not in self.names:  # not among the entities: named on its own
            self._pending[iri] = []
            self.names[iri] = self._choose(iri, set(self.names.values()))
        self.findings += self._pending.pop(iri, [])
        return self.names[iri]

    def _choose(self, iri: URIRef, taken: set[str]) -> str:
        local = iri[len(self.namespace):] if self.is_home(iri) else local_name(iri)
        name = _as_name(local)
        notes = self._pending[iri]
        if not self.is_home(iri):
            notes.append(Finding(
                "class or property outside the ontology's namespace", f"{iri.n3()} as {name}",
                "named by its local name"))
        if name != local:
            notes.append(Finding("name that is not a CRALC name", f"{local} as {name}",
                                 "renamed"))
        if name not in taken:
            return name
        prefix = self.prefixes.get(iri[: len(iri) - len(local)], "ns")
        candidate, number = f"{_as_name(prefix)}_{name}", 2
        while candidate in taken:
            candidate, number = f"{_as_name(prefix)}_{name}{number}", number + 1
        notes.append(Finding("local names that clash", f"{iri.n3()} as {candidate}",
                             "renamed with its namespace's prefix"))
        return candidate
