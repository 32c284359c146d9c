"""OWL 2 RDF graph -> Ontology: the inverse of ``ontology.owl_export``.

The reader consumes triples: every triple it interprets is marked used, and whatever is
left at the end is an OWL construct that CRALC cannot express (a cardinality restriction,
disjoint classes, an individual, a data property, ...). Each one becomes a diagnostic that
names the construct and where it was found, instead of being silently dropped: an ontology
imported with a missing axiom would ground to a different network without anyone noticing.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import TypeVar

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

from ontology.errors import Diagnostic, OntologyError, OntologyFormatError
from ontology.model import Ontology
from ontology.owl_vocabulary import (
    ANNOTATION_PROPERTIES,
    CONDITIONED_ON,
    DETECTION_KEEPS,
    DETECTION_SETS_FALSE,
    DETECTOR_LABEL,
    INDIVIDUAL_TYPE,
    LOWER,
    NO_LABEL,
    OBJECT_ROOT,
    OTHER_LABELS,
    PLACE_ROOT,
    REGION_LABEL,
    TYPE_CONCEPT,
    UPPER,
    VOCABULARY,
    VOCABULARY_CLASSES,
    namespace_of,
)
from ontology.printer import format_concept
from ontology.syntax import (
    And,
    Axiom,
    Bottom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    Exists,
    Forall,
    Inclusion,
    Interval,
    LabelDeclaration,
    NegativeLabels,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    RootDeclaration,
    Top,
    TypeDeclaration,
    concept_names_in,
)

Triple = tuple[Node, Node, Node]
AxiomT = TypeVar("AxiomT", bound=Axiom)

#: Annotations for people (labels, comments, ...): allowed on any entity or axiom, ignored.
HUMAN_ANNOTATIONS = frozenset({
    RDFS.label, RDFS.comment, RDFS.seeAlso, RDFS.isDefinedBy, OWL.versionInfo, OWL.deprecated,
    OWL.priorVersion, OWL.backwardCompatibleWith, OWL.incompatibleWith,
})

#: Numerals accepted for cm:lower / cm:upper: the xsd:decimal and xsd:double lexical forms
#: (Python's float() alone would also take "1_0", "inf" or "nan").
_NUMERAL = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
_NUMERIC_TYPES = frozenset({XSD.decimal, XSD.double, XSD.float, XSD.integer, XSD.string})

#: What to call an OWL construct that CRALC cannot express, by predicate ...
_UNSUPPORTED_PREDICATES = {
    OWL.hasValue: "owl:hasValue restriction (individuals)",
    OWL.hasSelf: "owl:hasSelf restriction",
    OWL.cardinality: "cardinality restriction (owl:cardinality)",
    OWL.minCardinality: "cardinality restriction (owl:minCardinality)",
    OWL.maxCardinality: "cardinality restriction (owl:maxCardinality)",
    OWL.qualifiedCardinality: "cardinality restriction (owl:qualifiedCardinality)",
    OWL.minQualifiedCardinality: "cardinality restriction (owl:minQualifiedCardinality)",
    OWL.maxQualifiedCardinality: "cardinality restriction (owl:maxQualifiedCardinality)",
    OWL.oneOf: "enumeration of individuals (owl:oneOf)",
    OWL.onProperties: "n-ary data restriction (owl:onProperties)",
    OWL.disjointWith: "disjoint classes (owl:disjointWith)",
    OWL.disjointUnionOf: "disjoint union (owl:disjointUnionOf)",
    OWL.members: "n-ary axiom (owl:members)",
    OWL.imports: "import of another ontology (owl:imports)",
    RDFS.domain: "property domain (rdfs:domain)",
    RDFS.range: "property range (rdfs:range)",
    RDFS.subPropertyOf: "property hierarchy (rdfs:subPropertyOf)",
    OWL.inverseOf: "inverse property (owl:inverseOf)",
    OWL.equivalentProperty: "equivalent properties (owl:equivalentProperty)",
    OWL.propertyDisjointWith: "disjoint properties (owl:propertyDisjointWith)",
    OWL.propertyChainAxiom: "property chain (owl:propertyChainAxiom)",
    OWL.sameAs: "individual equality (owl:sameAs)",
    OWL.differentFrom: "individual inequality (owl:differentFrom)",
    OWL.hasKey: "key (owl:hasKey)",
}
#: ... and by the class in an rdf:type triple.
_UNSUPPORTED_TYPES = {
    OWL.DatatypeProperty: "data property",
    OWL.NamedIndividual: "individual",
    OWL.FunctionalProperty: "functional property",
    OWL.InverseFunctionalProperty: "inverse-functional property",
    OWL.TransitiveProperty: "transitive property",
    OWL.SymmetricProperty: "symmetric property",
    OWL.AsymmetricProperty: "asymmetric property",
    OWL.ReflexiveProperty: "reflexive property",
    OWL.IrreflexiveProperty: "irreflexive property",
    OWL.AllDisjointClasses: "disjoint classes (owl:AllDisjointClasses)",
    OWL.AllDifferent: "distinct individuals (owl:AllDifferent)",
    OWL.NegativePropertyAssertion: "negative property assertion",
    RDFS.Datatype: "datatype definition",
}
_PREFIXES = {str(OWL): "owl:", str(RDF): "rdf:", str(RDFS): "rdfs:", str(XSD): "xsd:",
             VOCABULARY: "cm:"}
_CONSTRUCTORS = (
    OWL.intersectionOf, OWL.unionOf, OWL.complementOf, OWL.someValuesFrom, OWL.allValuesFrom,
)


def from_graph(graph: Graph, source: str) -> Ontology:
    """The Ontology that ``graph`` (an OWL 2 RDF graph read from ``source``) describes.

    Raises OntologyFormatError listing every construct that CRALC cannot express, and
    OntologyError (from the Ontology constructor) if what it does express is invalid.
    """
    return _GraphReader(graph, source).read()


class _Unsupported(Exception):
    """One problem found while reading; the reader collects them and reports them together."""


class _GraphReader:
    def __init__(self, graph: Graph, source: str) -> None:
        self.graph = graph
        self.source = source
        self.used: set[Triple] = set()
        self.problems: list[str] = []
        self.iri = self._ontology_iri()
        self.namespace = namespace_of(self.iri)

    def read(self) -> Ontology:
        concepts = sorted(self._declared(OWL.Class, "class"))
        roles = sorted(self._declared(OWL.ObjectProperty, "object property"))
        types = self._collect(self._types())
        grounding = self._collect(self._grounding())
        inclusions = self._collect(self._inclusions())
        crisp = {(i.name, i.superconcept) for i in inclusions}
        logical: list[Axiom] = [
            *inclusions,
            *self._collect(self._definitions()),
            *self._collect(self._priors(concepts)),
            *self._collect(self._conditionals(crisp)),
            *self._collect(self._role_assessments(roles)),
        ]
        self._report_leftovers()
        if self.problems:
            located = [Diagnostic(None, f"{self.source}: {p}") for p in self.problems]
            raise OntologyFormatError(located)
        order = _parents_first(concepts, logical)
        axioms: list[Axiom] = []
        if concepts:
            axioms.append(ConceptDeclaration(tuple(sorted(concepts, key=order.index))))
        if roles:
            axioms.append(RoleDeclaration(tuple(roles)))
        axioms += sorted(types, key=lambda t: t.name)
        axioms += [_in_concept_order(a, order) for a in grounding]
        axioms += sorted(logical, key=lambda a: _reading_order(a, order))
        try:
            return Ontology(tuple(axioms), self.iri)
        except OntologyError as err:
            located = [Diagnostic(d.span, f"{self.source}: {d.message}") for d in err.diagnostics]
            raise OntologyError(located) from err

    # -- bookkeeping ------------------------------------------------------------
    def _collect(self, found: Iterator[AxiomT | _Unsupported]) -> list[AxiomT]:
        """The axioms that a reading step yields; its problems go to ``self.problems``."""
        axioms: list[AxiomT] = []
        for item in found:
            if isinstance(item, _Unsupported):
                self.problems.append(str(item))
            else:
                axioms.append(item)
        return axioms

    def _objects(self, subject: Node, predicate: URIRef) -> list[Node]:
        """All objects of (subject, predicate, ?), marked used."""
        objects = list(self.graph.objects(subject, predicate))
        self.used.update((subject, predicate, o) for o in objects)
        return objects

    def _one(self, subject: Node, predicate: URIRef, where: str) -> Node:
        objects = self._objects(subject, predicate)
        if len(objects) != 1:
            raise _Unsupported(
                f"{where}: expected exactly one {self._show(predicate)}, found {len(objects)}"
            )
        return objects[0]

    def _mark_reported(self, node: Node) -> None:
        """Mark the triples of ``node`` (and of the blank nodes under it) used once its
        problem is reported, so that the leftover report does not describe them again."""
        stack = [node]
        while stack:
            for triple in self.graph.triples((stack.pop(), None, None)):
                if triple not in self.used:
                    self.used.add(triple)
                    if isinstance(triple[2], BNode):
                        stack.append(triple[2])

    def _show(self, node: Node) -> str:
        """A node as a person reads it: a local name, a prefixed name, or an anonymous node.

        The prefixes are ours, not the file's: owlready2 calls cm: ``voca:``.
        """
        if isinstance(node, URIRef):
            if node.startswith(self.namespace):
                return node[len(self.namespace):]
            for namespace, prefix in _PREFIXES.items():
                if node.startswith(namespace):
                    return prefix + node[len(namespace):]
            return node.n3()
        if isinstance(node, BNode):
            return "an anonymous node"
        if isinstance(node, Literal) and node.datatype is not None:
            return f'"{node}"^^{self._show(node.datatype)}'
        return node.n3()

    def _local(self, node: Node, kind: str, where: str) -> str:
        """The name of an entity of the ontology's namespace."""
        if isinstance(node, URIRef) and node.startswith(self.namespace):
            local = node[len(self.namespace):]
            if local:
                return local
        raise _Unsupported(
            f"{where}: {kind} {node.n3()} is not a name in the ontology's namespace "
            f"<{self.namespace}>"
        )

    # -- header and declarations ------------------------------------------------
    def _ontology_iri(self) -> str:
        headers = [h for h in self.graph.subjects(RDF.type, OWL.Ontology) if isinstance(h, URIRef)]
        if len(headers) != 1:
            raise OntologyFormatError([Diagnostic(None, (
                f"{self.source}: expected one owl:Ontology with an IRI (it names the namespace "
                f"of the classes and properties), found {len(headers)}"
            ))])
        self.used.add((headers[0], RDF.type, OWL.Ontology))
        self._objects(headers[0], OWL.versionIRI)
        return str(headers[0])

    def _declared(self, kind: URIRef, what: str) -> Iterator[str]:
        """Names of the ontology's entities declared as ``kind`` (cm: and owl: terms skipped)."""
        for subject in list(self.graph.subjects(RDF.type, kind)):
            if isinstance(subject, BNode):
                continue  # an anonymous class expression: read where it is used
            self.used.add((subject, RDF.type, kind))
            if subject in (OWL.Thing, OWL.Nothing) or subject in VOCABULARY_CLASSES:
                continue
            try:
                yield self._local(subject, what, f"declaration of {subject.n3()}")
            except _Unsupported as problem:
                self.problems.append(str(problem))

    # -- class expressions ------------------------------------------------------
    def _concept(self, node: Node, where: str, path: tuple[Node, ...] = ()) -> Concept:
        """The concept that ``node`` denotes; ``path`` guards against cyclic blank nodes."""
        if node == OWL.Thing:
            return Top()
        if node == OWL.Nothing:
            return Bottom()
        if isinstance(node, URIRef):
            return ConceptName(self._local(node, "class", where))
        if not isinstance(node, BNode):
            raise _Unsupported(f"{where}: {node.n3()} is not a class")
        if node in path:
            raise _Unsupported(f"{where}: a class expression contains itself")
        path = (*path, node)
        for kind in self._objects(node, RDF.type):
            if kind not in (OWL.Class, OWL.Restriction):
                raise _Unsupported(f"{where}: an anonymous {self._show(kind)} is not a class")
        for predicate in set(self.graph.predicates(node, None)):
            if predicate in _UNSUPPORTED_PREDICATES:
                raise _Unsupported(
                    f"{where}: {_UNSUPPORTED_PREDICATES[predicate]} is not supported"
                )
            if predicate not in (RDF.type, OWL.onProperty, *_CONSTRUCTORS):
                raise _Unsupported(
                    f"{where}: {self._show(predicate)} on a class expression is not supported"
                )
        constructors = [p for p in _CONSTRUCTORS if (node, p, None) in self.graph]
        if len(constructors) != 1:
            found = ", ".join(self._show(p) for p in constructors) or "none"
            raise _Unsupported(
                f"{where}: an anonymous class needs exactly one of owl:intersectionOf, "
                f"owl:unionOf, owl:complementOf, owl:someValuesFrom, owl:allValuesFrom "
                f"(found {found})"
            )
        constructor = constructors[0]
        argument = self._one(node, constructor, where)
        if constructor in (OWL.intersectionOf, OWL.unionOf):
            items = self._items(argument, where)
            operands = tuple(self._concept(item, where, path) for item in items)
            if len(operands) < 2:
                raise _Unsupported(f"{where}: {self._show(constructor)} needs at least 2 classes")
            return And(operands) if constructor == OWL.intersectionOf else Or(operands)
        if constructor == OWL.complementOf:
            return Not(self._concept(argument, where, path))
        prop = self._one(node, OWL.onProperty, where)
        if isinstance(prop, BNode):
            raise _Unsupported(f"{where}: a property expression (owl:inverseOf) is not supported")
        role = self._local(prop, "object property", where)
        filler = self._concept(argument, where, path)
        return Exists(role, filler) if constructor == OWL.someValuesFrom else Forall(role, filler)

    def _items(self, head: Node, where: str) -> list[Node]:
        """The members of an RDF list, in order."""
        items: list[Node] = []
        seen: set[Node] = set()
        while head != RDF.nil:
            if head in seen or not isinstance(head, BNode):
                raise _Unsupported(f"{where}: malformed RDF list")
            seen.add(head)
            items.append(self._one(head, RDF.first, where))
            head = self._one(head, RDF.rest, where)
        return items

    # -- axioms -------------------------------------------------------------------
    def _definitions(self) -> Iterator[Definition | _Unsupported]:
        for subject, body in list(self.graph.subject_objects(OWL.equivalentClass)):
            self.used.add((subject, OWL.equivalentClass, body))
            try:
                name = self._named_class(subject, "owl:equivalentClass")
                yield Definition(name, self._concept(body, f"the definition of {name}"))
            except _Unsupported as problem:
                yield problem

    def _inclusions(self) -> Iterator[Inclusion | _Unsupported]:
        for subject, superclass in list(self.graph.subject_objects(RDFS.subClassOf)):
            self.used.add((subject, RDFS.subClassOf, superclass))
            try:
                name = self._named_class(subject, "rdfs:subClassOf")
                yield Inclusion(name, self._concept(superclass, f"the superclass of {name}"))
            except _Unsupported as problem:
                yield problem

    def _named_class(self, subject: Node, axiom: str) -> str:
        if isinstance(subject, BNode):
            self._mark_reported(subject)
            raise _Unsupported(
                f"{axiom} with a class expression on its left (a general class axiom): "
                "the left side must be a named class"
            )
        return self._local(subject, "class", f"{axiom} axiom of {subject.n3()}")

    def _priors(self, concepts: list[str]) -> Iterator[ProbabilisticInclusion | _Unsupported]:
        for name in concepts:
            try:
                interval = self._interval(URIRef(self.namespace + name), f"class {name}")
            except _Unsupported as problem:
                yield problem
                continue
            if interval is not None:
                yield ProbabilisticInclusion(name, Top(), interval)

    def _role_assessments(self, roles: list[str]) -> Iterator[RoleAssessment | _Unsupported]:
        for role in roles:
            try:
                interval = self._interval(URIRef(self.namespace + role), f"object property {role}")
            except _Unsupported as problem:
                yield problem
                continue
            if interval is not None:
                yield RoleAssessment(role, interval)

    def _conditionals(
        self, inclusions: set[tuple[str, Concept]]
    ) -> Iterator[ProbabilisticInclusion | _Unsupported]:
        """P(C | D) from owl:Axiom nodes: on a subclass axiom that exists, or on cm:conditionedOn.

        The annotated target is a copy of the superclass's blank nodes (in our files and in
        owlready2's), so the match with the crisp inclusion is by meaning, not by node.
        """
        for node in list(self.graph.subjects(RDF.type, OWL.Axiom)):
            self.used.add((node, RDF.type, OWL.Axiom))
            where = "an owl:Axiom annotation"
            try:
                name = self._named_class(self._one(node, OWL.annotatedSource, where), where)
                where = f"the owl:Axiom annotation on {name}"
                prop = self._one(node, OWL.annotatedProperty, where)
                target = self._one(node, OWL.annotatedTarget, where)
                interval = self._interval(node, where)
                if prop not in (RDFS.subClassOf, CONDITIONED_ON, OWL.equivalentClass):
                    raise _Unsupported(
                        f"{where}: annotations on {self._show(prop)} axioms are not supported"
                    )
                given = self._concept(target, where)
                if interval is None:
                    if prop == CONDITIONED_ON:
                        raise _Unsupported(f"{where}: cm:conditionedOn needs cm:lower and cm:upper")
                    continue  # a comment or label on a crisp axiom
                if prop == OWL.equivalentClass:
                    raise _Unsupported(
                        f"{where}: an interval on an owl:equivalentClass axiom has no meaning "
                        "(a definition is deterministic)"
                    )
                if prop == RDFS.subClassOf and (name, given) not in inclusions:
                    raise _Unsupported(
                        f"{where}: it annotates {name} rdfs:subClassOf {format_concept(given)}, "
                        "but the ontology has no such subclass axiom; use cm:conditionedOn "
                        "for a conditional without a crisp inclusion"
                    )
                yield ProbabilisticInclusion(name, given, interval)
            except _Unsupported as problem:
                self._mark_reported(node)
                yield problem

    def _types(self) -> Iterator[TypeDeclaration | _Unsupported]:
        for individual in list(self.graph.subjects(RDF.type, INDIVIDUAL_TYPE)):
            self.used.add((individual, RDF.type, INDIVIDUAL_TYPE))
            self.used.add((individual, RDF.type, OWL.NamedIndividual))
            where = f"individual type {self._show(individual)}"
            try:
                label = self._one(individual, RDFS.label, where)
                concepts = [
                    self._local(c, "class", where) for c in self._objects(individual, TYPE_CONCEPT)
                ]
                yield TypeDeclaration(str(label), tuple(sorted(concepts)))
            except _Unsupported as problem:
                self._mark_reported(individual)
                yield problem

    def _grounding(self) -> Iterator[Axiom | _Unsupported]:
        """Grounding declarations: roots and label lists on the owl:Ontology, rules of
        negative labels on it (the default) or on a label's class."""
        header = URIRef(self.iri)
        for kind, prop in (("place", PLACE_ROOT), ("object", OBJECT_ROOT)):
            where = f"the ontology's {self._show(prop)}"
            try:
                roots = [self._local(v, "class", where) for v in self._objects(header, prop)]
            except _Unsupported as problem:
                yield problem
                continue
            if len(roots) > 1:
                yield _Unsupported(f"{where}: one class, found {len(roots)}: {', '.join(roots)}")
            elif roots:
                yield RootDeclaration(kind, roots[0])
        for kind, prop in (("detector", DETECTOR_LABEL), ("region", REGION_LABEL)):
            try:
                names = self._locals(header, prop, f"the ontology's {self._show(prop)}")
            except _Unsupported as problem:
                yield problem
                continue
            if names:
                yield LabelDeclaration(kind, names)
        subjects = {*self.graph.subjects(DETECTION_SETS_FALSE, None),
                    *self.graph.subjects(DETECTION_KEEPS, None)}
        for subject in sorted(subjects):
            try:
                yield self._negative_labels(subject, header)
            except _Unsupported as problem:
                yield problem

    def _negative_labels(self, subject: Node, header: URIRef) -> NegativeLabels:
        label = None if subject == header else self._local(subject, "class", "cm:detectionSetsFalse")
        where = "the ontology" if label is None else f"class {label}"
        values = self._objects(subject, DETECTION_SETS_FALSE)
        keeps = self._locals(subject, DETECTION_KEEPS, where)
        markers = [v for v in values if v in (OTHER_LABELS, NO_LABEL)]
        if markers and len(values) > 1 or not values:
            raise _Unsupported(
                f"{where}: cm:detectionSetsFalse takes classes, or cm:otherLabels alone, or "
                f"cm:noLabel alone; found {', '.join(sorted(self._show(v) for v in values))}"
                if values else f"{where}: cm:detectionKeeps needs cm:detectionSetsFalse "
                               "cm:otherLabels")
        if keeps and values != [OTHER_LABELS]:
            raise _Unsupported(f"{where}: cm:detectionKeeps goes with cm:detectionSetsFalse "
                               "cm:otherLabels only")
        if values == [OTHER_LABELS]:
            return NegativeLabels(label, None, keeps)
        if values == [NO_LABEL]:
            return NegativeLabels(label, ())
        return NegativeLabels(label, self._locals(subject, DETECTION_SETS_FALSE, where))

    def _locals(self, subject: Node, predicate: URIRef, where: str) -> tuple[str, ...]:
        return tuple(sorted(self._local(v, "class", where) for v in self._objects(subject,
                                                                                   predicate)))

    # -- intervals ----------------------------------------------------------------
    def _interval(self, subject: Node, where: str) -> Interval | None:
        lowers = self._objects(subject, LOWER)
        uppers = self._objects(subject, UPPER)
        if not lowers and not uppers:
            return None
        if len(lowers) != 1 or len(uppers) != 1:
            raise _Unsupported(
                f"{where}: an interval needs one cm:lower and one cm:upper, found "
                f"{len(lowers)} cm:lower and {len(uppers)} cm:upper"
            )
        return Interval(self._number(lowers[0], where), self._number(uppers[0], where))

    def _number(self, value: Node, where: str) -> float:
        """A probability as written: xsd:decimal, xsd:double, or the plain numeral Protégé
        stores when no datatype is picked. float() of the text is exact for our own repr()
        digits and the nearest double for a person's."""
        numeric = isinstance(value, Literal) and (
            value.datatype in _NUMERIC_TYPES or value.datatype is None
        )
        if not numeric or not _NUMERAL.fullmatch(str(value).strip()):
            raise _Unsupported(f"{where}: {self._show(value)} is not a number")
        return float(str(value).strip())

    # -- what is left -------------------------------------------------------------
    def _report_leftovers(self) -> None:
        """Describe every triple nothing above interpreted (people's annotations excepted).

        Only the root of an uninterpreted structure is described, and nothing under a
        blank node that an axiom reader already visited: that reader reported it.
        """
        ignorable = HUMAN_ANNOTATIONS | {
            p for p in self.graph.subjects(RDF.type, OWL.AnnotationProperty)
            if not p.startswith(VOCABULARY)
        }
        visited = {o for _, _, o in self.used if isinstance(o, BNode)}
        leftover = [
            t for t in self.graph if t not in self.used and not self._harmless(t, ignorable)
        ]
        referenced = {o for _, _, o in leftover if isinstance(o, BNode)} | visited
        described: set[Node] = set()
        # rdf:type first: it names the construct best, and an anonymous one is told once.
        for subject, predicate, obj in sorted(leftover, key=lambda t: (t[0], t[1] != RDF.type, t)):
            if subject in referenced or (isinstance(subject, BNode) and subject in described):
                continue
            described.add(subject)
            self.problems.append(self._describe(subject, predicate, obj))

    def _harmless(self, triple: Triple, ignorable: set[Node]) -> bool:
        """Annotation property declarations, and people's annotations on entities and axioms."""
        subject, predicate, obj = triple
        if predicate == RDF.type and obj == OWL.AnnotationProperty:
            return not subject.startswith(VOCABULARY) or subject in ANNOTATION_PROPERTIES
        return predicate in ignorable and (isinstance(subject, URIRef) or self._is_axiom(subject))

    def _is_axiom(self, node: Node) -> bool:
        return (node, RDF.type, OWL.Axiom) in self.graph

    def _describe(self, subject: Node, predicate: Node, obj: Node) -> str:
        entity = self._show(subject)
        if predicate == RDF.type and obj in _UNSUPPORTED_TYPES:
            return f"{entity}: {_UNSUPPORTED_TYPES[obj]} is not supported"
        if predicate in _UNSUPPORTED_PREDICATES:
            return f"{entity}: {_UNSUPPORTED_PREDICATES[predicate]} is not supported"
        if predicate == RDF.type and isinstance(obj, URIRef) and obj.startswith(self.namespace):
            member = self._show(obj)
            return f"{entity}: individuals in classes ({entity} is a {member}) are not supported"
        if isinstance(predicate, URIRef) and predicate.startswith(VOCABULARY):
            if predicate not in ANNOTATION_PROPERTIES:
                known = ", ".join(self._show(p) for p in ANNOTATION_PROPERTIES)
                return f"{entity}: unknown CredalMap term {self._show(predicate)} (known: {known})"
            return (
                f"{entity}: {self._show(predicate)} is not used as docs/owl-annotations.md says "
                "(intervals go on classes, object properties and owl:Axiom nodes)"
            )
        return f"{entity}: unsupported OWL construct {self._show(predicate)} {self._show(obj)}"


def _parents_first(concepts: list[str], axioms: list[Axiom]) -> list[str]:
    """Concept names by depth (primitives first, then what they describe, ...), alphabetical
    within a depth: RDF has no order, and this is how a person would write the file."""
    uses: dict[str, set[str]] = {name: set() for name in concepts}
    for axiom in axioms:
        match axiom:
            case Definition(name=name, body=body) | Inclusion(name=name, superconcept=body):
                uses.setdefault(name, set()).update(concept_names_in(body))
            case ProbabilisticInclusion(name=name, given=given):
                uses.setdefault(name, set()).update(concept_names_in(given))
    depths: dict[str, int] = {}

    def depth(name: str, visiting: frozenset[str] = frozenset()) -> int:
        if name not in depths:
            parents = uses.get(name, set()) - visiting - {name}  # a cycle counts as a root
            depths[name] = 1 + max((depth(p, visiting | {name}) for p in parents), default=-1)
        return depths[name]

    return sorted(uses, key=lambda name: (depth(name), name))


def _in_concept_order(axiom: Axiom, order: list[str]) -> Axiom:
    """A grounding declaration with its lists in the order of the concept declaration."""
    match axiom:
        case LabelDeclaration(kind=kind, names=names):
            return LabelDeclaration(kind, tuple(sorted(names, key=order.index)))
        case NegativeLabels(label=label, sets_false=sets_false, keeps=keeps):
            listed = None if sets_false is None else tuple(sorted(sets_false, key=order.index))
            return NegativeLabels(label, listed, tuple(sorted(keeps, key=order.index)))
    return axiom


def _reading_order(axiom: Axiom, order: list[str]) -> tuple[int, int, str]:
    """Sort key of imported axioms: by concept, parents first, crisp before probabilistic;
    role assessments last."""
    match axiom:
        case Definition(name=name, body=body):
            return (order.index(name), 0, format_concept(body))
        case Inclusion(name=name, superconcept=body):
            return (order.index(name), 1, format_concept(body))
        case ProbabilisticInclusion(name=name, given=given):
            return (order.index(name), 2, format_concept(given))
        case RoleAssessment(role=role):
            return (len(order), 3, role)
    return (len(order), 4, "")
