"""``owl:imports`` resolved from the files beside the importing one, never the network.

An import names an ontology IRI, which a file beside the importing one may provide. It is
looked up as Protégé does, in order: the XML catalog ``catalog-v001.xml`` in that folder
(its ``<uri name="IRI" uri="FILE"/>`` entries), a file named like the IRI's last segment
(``http://example.org/core.owl`` or ``.../core`` as ``core.owl``, ``core.ttl``, ...), then
any OWL file there whose ``owl:Ontology`` (or ``owl:versionIRI``) is that IRI. Imports of
imports are followed, each file read once. An import that none provides is reported once,
and the import goes on without it: reading a network address from a file would make the
result depend on what a server answers that day.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from xml.etree import ElementTree

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF

from ontology.owl_report import Finding

CATALOG = "catalog-v001.xml"

#: Reads one file into a graph (the OWL reader's own parser, by extension).
Parser = Callable[[Path], Graph]


def resolve(path: Path, graph: Graph, parse: Parser,
            extensions: tuple[str, ...]) -> tuple[Graph, list[Finding]]:
    """``graph`` (read from ``path``) with every import found beside it merged in, and
    the findings: each import read, each not found."""
    pending = _imports_of(graph)
    if not pending:
        return graph, []
    folder = path.parent
    resolver = _Resolver(folder, parse, extensions, path)
    merged = Graph()
    _merge(merged, graph)
    findings: list[Finding] = []
    read = [graph]  # an import of one of these (back to the file itself) is there already
    seen: set[str] = set()
    while pending:
        iri = pending.pop(0)
        if iri in seen or any(_names_ontology(g, iri) for g in read):
            continue
        seen.add(iri)
        found = resolver.find(iri)
        if found is None:
            findings.append(Finding("owl:imports that no file beside it provides", f"<{iri}>"))
            continue
        imported = resolver.read(found)
        findings.append(Finding("owl:imports", f"<{iri}> from {found.name}",
                                "read from the file beside it"))
        read.append(imported)
        _merge(merged, imported)
        pending += _imports_of(imported)
    return merged, findings


def _merge(into: Graph, graph: Graph) -> None:
    """Add the triples of ``graph`` and its prefixes (which name foreign classes on a
    clash), the first file's binding of a prefix winning."""
    for prefix, namespace in graph.namespaces():
        if prefix not in dict(into.namespaces()):
            into.bind(prefix, namespace, override=False)
    for triple in graph:
        into.add(triple)


def _imports_of(graph: Graph) -> list[str]:
    return sorted(str(o) for o in graph.objects(None, OWL.imports) if isinstance(o, URIRef))


def _same_iri(first: str, second: str) -> bool:
    return first.rstrip("#/") == second.rstrip("#/")


class _Resolver:
    def __init__(self, folder: Path, parse: Parser, extensions: tuple[str, ...],
                 main: Path) -> None:
        self.folder = folder
        self.parse = parse
        self.extensions = extensions
        self.main = main.resolve()
        self.graphs: dict[Path, Graph] = {}
        self.catalog = _catalog(folder / CATALOG)

    def read(self, path: Path) -> Graph:
        if path not in self.graphs:
            self.graphs[path] = self.parse(path)
        return self.graphs[path]

    def find(self, iri: str) -> Path | None:
        for name, target in self.catalog.items():
            if _same_iri(name, iri):
                candidate = (self.folder / target).resolve()
                if candidate.is_file():
                    return candidate
        segment = iri.rstrip("#/").rsplit("/", 1)[-1]
        names = [segment] if Path(segment).suffix.lower() in self.extensions else []
        names += [segment + extension for extension in self.extensions]
        for name in names:
            candidate = (self.folder / name).resolve()
            if candidate.is_file() and candidate != self.main:
                return candidate
        for candidate in sorted(self.folder.iterdir()):
            if (candidate.suffix.lower() in self.extensions and candidate.resolve() != self.main
                    and candidate.is_file() and _names_ontology(self.read(candidate), iri)):
                return candidate.resolve()
        return None


def _names_ontology(graph: Graph, iri: str) -> bool:
    for header in graph.subjects(RDF.type, OWL.Ontology):
        versions = [str(v) for v in graph.objects(header, OWL.versionIRI)]
        if any(_same_iri(str(name), iri) for name in [str(header), *versions]):
            return True
    return False


def _catalog(path: Path) -> dict[str, str]:
    """name -> file of a Protégé XML catalog's ``uri`` entries (nothing if there is none,
    or if it is not XML: a broken catalog only means the other two ways are tried)."""
    if not path.is_file():
        return {}
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError:
        return {}
    entries: dict[str, str] = {}
    for element in root.iter():
        name, target = element.get("name"), element.get("uri")
        if element.tag.rsplit("}", 1)[-1] == "uri" and name and target:
            entries[name] = target
    return entries
