"""What no part of the OWL reader interpreted, described by kind of construct.

Only the root of an uninterpreted structure is described (a blank node under one is part
of it), and each entity once per kind: an individual with its class and property
assertions is one individual, a data property with its domain and range one data
property. People's annotations (labels, comments, any declared annotation property, and
when importing leniently any property that is not an OWL, RDF or CredalMap term nor a
declared object or data property) are not constructs and are ignored.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from rdflib import BNode, Graph, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

from ontology.owl_expressions import Triple
from ontology.owl_report import Finding
from ontology.owl_vocabulary import ANNOTATION_PROPERTIES, VOCABULARY

#: Annotations for people (labels, comments, ...): allowed on any entity or axiom, ignored.
HUMAN_ANNOTATIONS = frozenset({
    RDFS.label, RDFS.comment, RDFS.seeAlso, RDFS.isDefinedBy, OWL.versionInfo, OWL.deprecated,
    OWL.priorVersion, OWL.backwardCompatibleWith, OWL.incompatibleWith,
})

_VOCABULARIES = (str(OWL), str(RDF), str(RDFS), str(XSD), VOCABULARY)
_INDIVIDUAL = "individual (with its class and property assertions)"
_EQUALITY = "individual equality or inequality (owl:sameAs, owl:differentFrom, owl:AllDifferent)"
_DATA_PROPERTY = "data property (with its domain, range and characteristics)"
_PROPERTY_AXIOM = "object property axiom (domain, range, hierarchy, inverse, chain)"
_CHARACTERISTIC = "object property characteristic (functional, transitive, ...)"
_CHARACTERISTICS: dict[Node, str] = {
    OWL.FunctionalProperty: "functional", OWL.InverseFunctionalProperty: "inverse-functional",
    OWL.TransitiveProperty: "transitive", OWL.SymmetricProperty: "symmetric",
    OWL.AsymmetricProperty: "asymmetric", OWL.ReflexiveProperty: "reflexive",
    OWL.IrreflexiveProperty: "irreflexive",
}
_PROPERTY_AXIOMS: set[Node] = {RDFS.domain, RDFS.range, RDFS.subPropertyOf, OWL.inverseOf,
                    OWL.equivalentProperty, OWL.propertyDisjointWith, OWL.propertyChainAxiom}
_KINDS_BY_TYPE: dict[Node, str] = {
    OWL.AllDifferent: _EQUALITY,
    OWL.NegativePropertyAssertion: _INDIVIDUAL,
    RDFS.Datatype: "datatype definition",
    OWL.Axiom: "annotated axiom that is left out",
    OWL.AllDisjointProperties: _PROPERTY_AXIOM,
}
_KINDS_BY_PREDICATE: dict[Node, str] = {
    OWL.sameAs: _EQUALITY, OWL.differentFrom: _EQUALITY,
    OWL.hasKey: "key (owl:hasKey)",
    OWL.imports: "import of another ontology (owl:imports)",
}


def describe_leftovers(graph: Graph, used: set[Triple], ignorable: set[Node],
                       show: Callable[[Node], str], lenient: bool) -> Iterator[Finding]:
    """A finding for every construct among the triples of ``graph`` not in ``used``."""
    described = _Leftovers(graph, used, ignorable, show, lenient)
    yield from described.findings()


class _Leftovers:
    def __init__(self, graph: Graph, used: set[Triple], ignorable: set[Node],
                 show: Callable[[Node], str], lenient: bool) -> None:
        self.graph = graph
        self.show = show
        self.lenient = lenient
        self.ignorable = ignorable
        self.object_properties = set(graph.subjects(RDF.type, OWL.ObjectProperty))
        self.data_properties = set(graph.subjects(RDF.type, OWL.DatatypeProperty))
        self.leftover = [t for t in graph if t not in used and not self._harmless(t)]
        visited = {o for _, _, o in used if isinstance(o, BNode)}
        self.referenced = {o for _, _, o in self.leftover if isinstance(o, BNode)} | visited

    def _harmless(self, triple: tuple[Node, Node, Node]) -> bool:
        """Annotation property declarations, and people's annotations."""
        subject, predicate, obj = triple
        if predicate == RDF.type and obj == OWL.AnnotationProperty:
            return not str(subject).startswith(VOCABULARY) or subject in ANNOTATION_PROPERTIES
        if predicate in self.ignorable and (isinstance(subject, URIRef) or self.lenient
                                            or (subject, RDF.type, OWL.Axiom) in self.graph):
            return True
        return self.lenient and self._is_annotation(predicate)

    def _is_annotation(self, predicate: Node) -> bool:
        return (isinstance(predicate, URIRef) and not str(predicate).startswith(_VOCABULARIES)
                and predicate not in self.object_properties
                and predicate not in self.data_properties)

    def findings(self) -> Iterator[Finding]:
        by_subject: dict[Node, list[tuple[Node, Node, Node]]] = {}
        for triple in self.leftover:
            by_subject.setdefault(triple[0], []).append(triple)
        for subject in sorted(by_subject, key=lambda n: (isinstance(n, BNode), str(n))):
            if subject in self.referenced:
                continue  # part of a structure described at its root
            yield from self._subject(subject, by_subject[subject])

    def _subject(self, subject: Node, triples: list[Triple]) -> Iterator[Finding]:
        """The findings of one entity's leftover triples: one for an entity that is a
        construct as a whole (an individual, a data property, a datatype, an anonymous
        structure), else one per triple (a property's characteristics and axioms)."""
        name = self.show(subject)
        types = {o for _, p, o in triples if p == RDF.type}
        if OWL.DatatypeProperty in types or subject in self.data_properties:
            yield Finding(_DATA_PROPERTY, name)
        elif self._is_individual(subject, types, triples):
            classes = [self.show(t) for t in sorted(types, key=str)
                       if not str(t).startswith(_VOCABULARIES)]
            yield Finding(_INDIVIDUAL, f"{name} (a {', '.join(classes)})" if classes else name)
        elif isinstance(subject, BNode) or types & set(_KINDS_BY_TYPE):
            first = sorted(triples, key=lambda t: (t[1] != RDF.type, t))[0]
            yield Finding(*self._kind(subject, first[1], first[2]))
        else:
            for _, predicate, obj in sorted(triples, key=lambda t: (t[1] != RDF.type, t)):
                yield Finding(*self._kind(subject, predicate, obj))

    def _is_individual(self, subject: Node, types: set[Node], triples: list[Triple]) -> bool:
        if OWL.NamedIndividual in types or any(
            isinstance(t, URIRef) and not str(t).startswith(_VOCABULARIES) for t in types
        ):
            return True
        return any(p in self.object_properties for _, p, _ in triples)

    def _kind(self, subject: Node, predicate: Node, obj: Node) -> tuple[str, str]:
        entity = self.show(subject)
        if predicate == RDF.type and obj in _CHARACTERISTICS:
            return _CHARACTERISTIC, f"{entity}: {_CHARACTERISTICS[obj]}"
        if predicate == RDF.type and obj in _KINDS_BY_TYPE:
            return _KINDS_BY_TYPE[obj], entity
        if predicate in _PROPERTY_AXIOMS:
            return _PROPERTY_AXIOM, f"{entity} {self.show(predicate)} {self.show(obj)}"
        if predicate in _KINDS_BY_PREDICATE:
            target = f" {self.show(obj)}" if isinstance(obj, URIRef) else ""
            return _KINDS_BY_PREDICATE[predicate], entity + target
        if isinstance(predicate, URIRef) and predicate.startswith(VOCABULARY):
            if predicate not in ANNOTATION_PROPERTIES:
                return "unknown CredalMap term", f"{entity}: {self.show(predicate)}"
            return ("CredalMap term not used as docs/owl-annotations.md says",
                    f"{entity}: {self.show(predicate)}")
        return "other RDF", f"{entity} {self.show(predicate)} {self.show(obj)}"
