"""OWL 2 files of CRALC ontologies: RDF/XML (``.owl``, ``.rdf``), Turtle (``.ttl``), N-Triples.

The mapping lives in ``ontology.owl_export`` (``to_graph``) and ``ontology.owl_import``
(``from_graph``); this module moves graphs to and from files: RDF/XML written by
owlready2, everything parsed with rdflib. rdflib and owlready2 are imported here and in
the owl_* modules only, never by ``ontology/__init__.py`` (docs/design.md §1.8).
``read`` is strict: the file must be a CRALC ontology in OWL. ``import_file`` takes the
ALC part of any OWL 2 file, with the imports found beside it, and reports the rest.
"""

from __future__ import annotations

import io
import os
import xml.sax
from collections import Counter
from pathlib import Path
from xml.etree import ElementTree

from rdflib import Graph, URIRef
from rdflib.exceptions import ParserError
from rdflib.namespace import OWL, RDF
from rdflib.term import Node

from ontology.errors import Diagnostic, OntologyError, OntologyFormatError
from ontology.files import replace_atomically
from ontology.model import Ontology
from ontology.owl_export import to_graph
from ontology.owl_import import DEFAULT_INTERVAL, Imported, from_graph, import_graph
from ontology.owl_imports import resolve
from ontology.owl_names import local_name
from ontology.owl_report import Finding
from ontology.owl_vocabulary import ontology_iri
from ontology.syntax import Interval, Span

__all__ = ["EXTENSIONS", "Imported", "from_graph", "import_file", "read", "to_graph", "write"]

#: rdflib parser/serialiser name of each OWL file extension.
EXTENSIONS = {".owl": "xml", ".rdf": "xml", ".ttl": "turtle", ".nt": "nt"}

_XML_BASE = "{http://www.w3.org/XML/1998/namespace}base"
_OWL_XML_ROOT = "{http://www.w3.org/2002/07/owl#}Ontology"


def read(path: str | os.PathLike[str]) -> Ontology:
    """Read a CRALC ontology in OWL 2, RDF/XML, Turtle or N-Triples (by extension),
    strictly: anything outside the mapping of docs/owl-annotations.md is an error."""
    return from_graph(_read_graph(Path(path)), str(path))


def import_file(path: str | os.PathLike[str], strict: bool = False,
                default_interval: Interval = DEFAULT_INTERVAL) -> Imported:
    """The ontology of an OWL 2 file and the report of its import.

    Leniently (the default) its ALC part, with the ``owl:imports`` found beside it
    (``ontology.owl_imports``); strictly, as ``read``.
    """
    path = Path(path)
    graph = _read_graph(path)
    if strict:
        return import_graph(graph, str(path), strict=True)
    header, findings = _main_header(graph)
    graph, imported = resolve(path, graph, _read_graph, tuple(EXTENSIONS))
    return import_graph(graph, str(path), strict=False, header=header,
                        findings=[*findings, *imported], default_interval=default_interval)


def _main_header(graph: Graph) -> tuple[URIRef | None, list[Finding]]:
    """The file's own owl:Ontology (its IRI names the namespace of its classes): the one
    header, else the one no other header imports, else, with no header at all, the
    namespace most of the file's classes and properties are in (None: the reader says
    what is wrong)."""
    headers = sorted(h for h in graph.subjects(RDF.type, OWL.Ontology) if isinstance(h, URIRef))
    imported = set(graph.objects(None, OWL.imports))
    if len(headers) > 1:
        own = [h for h in headers if h not in imported] or headers
        return own[0], [Finding("several owl:Ontology headers in one file", f"<{own[0]}>",
                                "the first one no other imports names the ontology")]
    if headers:
        return headers[0], []
    entities = [str(s) for kind in (OWL.Class, OWL.ObjectProperty)
                for s in graph.subjects(RDF.type, kind) if isinstance(s, URIRef)]
    namespaces = Counter(e[: len(e) - len(local_name(e))] for e in entities)
    if not namespaces:
        return None, []
    namespace = min(namespaces, key=lambda n: (-namespaces[n], n))
    return URIRef(namespace), [Finding("no owl:Ontology header", f"<{namespace}>",
                                       "named by the namespace of most of its classes")]


def _read_graph(path: Path) -> Graph:
    rdf_format = _format_of(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise OntologyFormatError(
            [Diagnostic(None, f"{path}: cannot read: {error.strerror or error}")]
        ) from error
    return _parse(data, rdf_format, path)


def _parse(data: bytes, rdf_format: str, path: Path) -> Graph:
    source = str(path)
    root = _xml_root(data) if rdf_format == "xml" else None
    if root is not None and root.tag == _OWL_XML_ROOT:
        raise OntologyFormatError([Diagnostic(None, (
            f"{source}: this is OWL/XML syntax, which is not supported: save it as RDF/XML "
            "or Turtle (Protégé: File > Save as... > RDF/XML Syntax)"
        ))])
    syntax = _other_owl_syntax(data)
    if syntax is not None:
        raise OntologyFormatError([Diagnostic(None, (
            f"{source}: this is OWL {syntax} syntax, which is not supported: save it as "
            "RDF/XML or Turtle (Protégé: File > Save as... > RDF/XML Syntax)"
        ))])
    graph = Graph()
    try:
        graph.parse(data=data, format=rdf_format, publicID=path.absolute().as_uri())
    except (SyntaxError, xml.sax.SAXParseException, ParserError, ValueError) as error:
        raise OntologyFormatError([_syntax_diagnostic(error, source, data)]) from error
    if root is not None:
        graph = _resolve_fragments(graph, root.get(_XML_BASE, ""))
    return graph


def _other_owl_syntax(data: bytes) -> str | None:
    """"Manchester" or "functional" when the file starts as those OWL syntaxes do."""
    lines = (line.strip() for line in data.splitlines())
    first = next((line for line in lines if line and not line.startswith((b"#", b"//"))), b"")
    if first.startswith((b"Prefix:", b"Ontology:")):
        return "Manchester"
    if first.startswith((b"Prefix(", b"Ontology(")):
        return "functional"
    return None


def write(ontology: Ontology, path: str | os.PathLike[str]) -> None:
    """Write ``ontology`` atomically, in the format its extension names.

    The file's stem names the default ontology IRI when ``ontology.iri`` is None.
    """
    target = Path(path)
    rdf_format = _format_of(target)
    graph = to_graph(ontology, stem=target.stem)
    if rdf_format == "xml":
        data = _rdfxml_by_owlready2(graph, ontology_iri(ontology.iri, target.stem))
    elif rdf_format == "nt":
        data = _sorted_ntriples(graph)
    else:
        data = graph.serialize(format=rdf_format, encoding="utf-8")
    replace_atomically(target, data)


def _format_of(path: Path) -> str:
    try:
        return EXTENSIONS[path.suffix.lower()]
    except KeyError:
        known = ", ".join(EXTENSIONS)
        raise OntologyError([Diagnostic(
            None, f"{path}: unknown OWL file extension (known: {known})")]) from None


def _rdfxml_by_owlready2(graph: Graph, iri: str) -> bytes:
    """RDF/XML as owlready2 writes it, from a fresh World so that nothing else leaks in.

    owlready2 keeps blank-node class expressions, RDF lists in order, owl:Axiom annotations
    and the digits of xsd:decimal literals (all tested by round trips).
    """
    import owlready2  # type: ignore[import-untyped]  # owlready2 has no type stubs

    world = owlready2.World()
    try:
        triples = io.BytesIO(_sorted_ntriples(graph))
        owl_ontology = world.get_ontology(iri).load(fileobj=triples, format="ntriples")
        out = io.BytesIO()
        owl_ontology.save(file=out, format="rdfxml")
        return out.getvalue()
    finally:
        world.close()


def _xml_root(data: bytes) -> ElementTree.Element | None:
    """The root element of an XML document (read no further), or None if it is not XML."""
    try:
        _, root = next(ElementTree.iterparse(io.BytesIO(data), events=("start",)))
    except (ElementTree.ParseError, StopIteration):
        return None
    return root if isinstance(root, ElementTree.Element) else None


def _sorted_ntriples(graph: Graph) -> bytes:
    """N-Triples in sorted lines: rdflib's own order follows string hashes, which change
    from run to run, and one ontology should always give one file (owlready2's RDF/XML
    follows the order it is fed)."""
    lines = graph.serialize(format="nt", encoding="utf-8").splitlines(keepends=True)
    return b"".join(sorted(line for line in lines if line.strip()))


def _resolve_fragments(graph: Graph, xml_base: str) -> Graph:
    """Resolve ``#name`` references that rdflib left relative.

    owlready2 writes names as ``rdf:about="#A"`` under ``xml:base``; rdflib resolves them
    with Python's urljoin, which returns ``#A`` unchanged when the base is not hierarchical
    (``urn:...``). RFC 3986 resolves a fragment-only reference to the base plus the fragment.
    """
    relative = {n for triple in graph for n in triple if isinstance(n, URIRef) and n[:1] == "#"}
    if not relative:
        return graph
    base = xml_base.partition("#")[0]
    if not base:
        return graph

    def resolved(node: Node) -> Node:
        return URIRef(base + node) if isinstance(node, URIRef) and node in relative else node

    fixed = Graph(namespace_manager=graph.namespace_manager)
    for subject, predicate, obj in graph:
        fixed.add((resolved(subject), resolved(predicate), resolved(obj)))
    return fixed


def _syntax_diagnostic(error: Exception, source: str, data: bytes) -> Diagnostic:
    """Where rdflib's parser stopped: its own line/column when it has them."""
    if isinstance(error, xml.sax.SAXParseException):
        line, column = error.getLineNumber(), error.getColumnNumber()
        span = None if line is None or column is None else Span(source, line, column + 1)
        return Diagnostic(span, f"malformed RDF/XML: {error.getMessage()}")
    if isinstance(error, SyntaxError) and hasattr(error, "lines"):  # rdflib's Turtle BadSyntax
        why = getattr(error, "_why", None) or str(error)
        return Diagnostic(_turtle_span(error, source), f"malformed Turtle: {why}")
    if isinstance(error, ParserError) and (line := _first_bad_ntriples_line(data)) is not None:
        return Diagnostic(Span(source, line, 1), f"malformed N-Triples: {error}")
    return Diagnostic(None, f"{source}: malformed RDF: {error}")


def _turtle_span(error: SyntaxError, source: str) -> Span:
    """BadSyntax counts lines from 0 and keeps the character offset where it stopped."""
    line = int(error.lines) + 1  # type: ignore[attr-defined]
    text, offset = getattr(error, "_str", b""), getattr(error, "_i", None)
    if not isinstance(text, bytes) or offset is None:
        return Span(source, line, 1)
    return Span(source, line, offset - (text.rfind(b"\n", 0, offset) + 1) + 1)


def _first_bad_ntriples_line(data: bytes) -> int | None:
    """N-Triples is one triple a line, but rdflib's error names none: find the line."""
    for number, line in enumerate(data.splitlines(), start=1):
        try:
            Graph().parse(data=line, format="nt")
        except ParserError:
            return number
    return None
