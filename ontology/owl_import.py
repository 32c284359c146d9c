"""OWL 2 RDF graph -> Ontology: the inverse of ``ontology.owl_export``, and the ALC part of
any OWL 2 file.

The reader consumes triples: every triple it interprets is marked used, and whatever is
left at the end is an OWL construct that CRALC cannot express (an individual, a data
property, a property axiom, ...). Nothing is dropped silently: each construct becomes a
finding of the import's report (``ontology.owl_report``), one line per kind.

**Strict** (``strict=True``, what ``owl.read`` does): the file must be exactly a CRALC
ontology in OWL, as our exports are; any finding refuses it.

**Lenient** (``credalmap check`` and ``convert`` unless ``--strict``): the ALC part of any
OWL 2 file is imported. docs/owl-annotations.md lists what is done with what:

- class expressions outside ALC are weakened soundly (``ontology.owl_expressions``); a
  definition that cannot be read exactly becomes an inclusion;
- several superclass axioms of one class become one inclusion, with ``and``;
- a class with a definition keeps it, and its inclusion is left out: CRALC gives each
  concept its probability one way;
- disjointness A/B is folded into an inclusion, A sub ... and not B, of whichever class
  has one, oriented so that no cycle arises (``ontology.owl_folding``);
- an axiom that would close a cycle is left out;
- classes and properties of other namespaces are named by their local names
  (``ontology.owl_names``); a class or role without an interval gets DEFAULT_INTERVAL.
"""

from __future__ import annotations

import re
import typing
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

from ontology.dependencies import parents_first
from ontology.errors import Diagnostic, OntologyError, OntologyFormatError
from ontology.model import Ontology
from ontology.owl_expressions import EXACT, POSITIVE, ExpressionReader, Inexact, Unreadable
from ontology.owl_folding import Shapes
from ontology.owl_leftovers import HUMAN_ANNOTATIONS, describe_leftovers
from ontology.owl_names import Namer
from ontology.owl_report import Finding, ImportReport
from ontology.owl_vocabulary import (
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
from ontology.printer import format_concept, format_interval
from ontology.syntax import (
    Axiom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    DetectionRule,
    Inclusion,
    Interval,
    LabelDeclaration,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    RootDeclaration,
    Top,
    TypeDeclaration,
    concept_names_in,
)

__all__ = ["DEFAULT_INTERVAL", "Imported", "from_graph", "import_graph"]

AxiomT = typing.TypeVar("AxiomT", bound=Axiom)

#: The interval of a primitive class or an object property that has none, in a lenient
#: import: imprecise, like the bundled ontology's, and strictly inside (0, 1). [0, 1]
#: would say as little, but at its extreme P(C) = 0 every detection of a C is
#: impossible, and classifying fails with "the evidence has probability zero".
DEFAULT_INTERVAL = Interval(0.2, 0.8)

#: Numerals accepted for cm:lower / cm:upper: the xsd:decimal and xsd:double lexical forms
#: (Python's float() alone would also take "1_0", "inf" or "nan").
_NUMERAL = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
_NUMERIC_TYPES = frozenset({XSD.decimal, XSD.double, XSD.float, XSD.integer, XSD.string})
_VOCABULARIES = (str(OWL), str(RDF), str(RDFS), str(XSD), VOCABULARY)
#: Predicates whose subjects or objects are classes or properties (to name them all).
_ENTITY_POSITIONS = (RDFS.subClassOf, OWL.equivalentClass, OWL.disjointWith,
                     OWL.someValuesFrom, OWL.allValuesFrom, OWL.onClass, OWL.complementOf,
                     OWL.onProperty, RDF.first, OWL.disjointUnionOf)
_DISJOINT = "disjoint classes"


@dataclass(frozen=True)
class Imported:
    """An imported ontology and the report of what the import did (empty when strict)."""

    ontology: Ontology
    report: ImportReport

    def notes(self) -> list[Diagnostic]:
        """The report as warnings: one line per kind, then a summary; nothing if there is
        nothing to say."""
        if not self.report:
            return []
        statements = sum(not isinstance(a, ConceptDeclaration | RoleDeclaration)
                         for a in self.ontology.axioms)
        summary = self.report.summary(len(self.ontology.concepts), len(self.ontology.roles),
                                      statements)
        return [Diagnostic(None, line) for line in [*self.report.lines(), summary]]


def from_graph(graph: Graph, source: str) -> Ontology:
    """The Ontology that ``graph`` (an OWL 2 RDF graph read from ``source``) describes,
    strictly: OntologyFormatError lists every kind of construct CRALC cannot express, and
    OntologyError (from the Ontology constructor) says what is invalid in the rest."""
    return import_graph(graph, source, strict=True).ontology


def import_graph(graph: Graph, source: str, *, strict: bool = False,
                 header: URIRef | None = None, findings: Iterable[Finding] = (),
                 default_interval: Interval = DEFAULT_INTERVAL) -> Imported:
    """Import ``graph`` strictly or leniently (module docstring). ``header`` is the
    owl:Ontology of the file itself when ``graph`` also holds its imports; ``findings``
    come from reading the file (its imports)."""
    reader = _GraphReader(graph, source, strict, header, default_interval)
    for finding in findings:
        reader.report.add(finding)
    return reader.read()


class _GraphReader:
    def __init__(self, graph: Graph, source: str, strict: bool, header: URIRef | None,
                 default_interval: Interval) -> None:
        self.graph = graph
        self.source = source
        self.strict = strict
        self.default_interval = default_interval
        self.used: set[tuple[Node, Node, Node]] = set()
        self.report = ImportReport(source)
        self.header = header if header is not None else self._header()
        self.iri = str(self.header)
        self.namespace = namespace_of(self.iri)
        self._mark_headers()
        self.data_properties = {s for s in graph.subjects(RDF.type, OWL.DatatypeProperty)}
        prefixes = {str(ns): prefix for prefix, ns in graph.namespace_manager.namespaces()
                    if prefix}
        self.namer = Namer(self.namespace, self._entities(), prefixes)
        self.classes: set[str] = set()
        self.home_classes: set[str] = set()  # named in the ontology's namespace
        self.properties: set[str] = set()
        self.expressions = ExpressionReader(graph, self._class, self._role,
                                            lambda p: p in self.data_properties, self.used)

    # -- the whole import ---------------------------------------------------------------
    def read(self) -> Imported:
        declared = self._declared(OWL.Class) + self._declared(RDFS.Class)
        declared_roles = self._declared(OWL.ObjectProperty)
        shapes = Shapes(self.report, lenient=not self.strict)
        types = list(self._collect(self._types()))
        grounding = list(self._collect(self._grounding()))
        self._equivalences(shapes)
        self._subclasses(shapes)
        self._disjointness(shapes)
        self._annotated_axioms(shapes)
        shapes.with_prior = {self.namer.names[s] for s in self.graph.subjects(LOWER, None)
                             if isinstance(s, URIRef) and s in self.namer.names}
        logical: list[Axiom] = list(shapes.axioms())
        for name in sorted(self.home_classes - set(declared)):
            self._note("class used but not declared", name, "declared")
        for finding in self.namer.findings:
            self.report.add(finding)
        concepts = sorted(self.classes | set(declared))
        roles = sorted(self.properties | set(declared_roles))
        logical += self._intervals(concepts, roles, shapes)
        self._leftovers()
        if self.strict and self.report:
            raise OntologyFormatError(self.report.errors())
        order = {name: rank for rank, name in enumerate(_parents_first(concepts, logical))}
        axioms: list[Axiom] = []
        if concepts:
            axioms.append(ConceptDeclaration(tuple(sorted(concepts, key=order.__getitem__))))
        if roles:
            axioms.append(RoleDeclaration(tuple(roles)))
        axioms += sorted(types, key=lambda t: t.name)
        axioms += [_in_concept_order(a, order) for a in grounding]
        axioms += sorted(logical, key=lambda a: _reading_order(a, order))
        try:
            return Imported(Ontology(tuple(axioms), self.iri), self.report)
        except OntologyError as err:
            located = [Diagnostic(d.span, f"{self.source}: {d.message}") for d in err.diagnostics]
            raise OntologyError(located) from err

    # -- bookkeeping ----------------------------------------------------------------------
    def _note(self, kind: str, example: str, change: str | None = None) -> None:
        self.report.add(Finding(kind, example, change))

    def _collect(self, found: Iterable[AxiomT | Finding]) -> Iterator[AxiomT]:
        for item in found:
            if isinstance(item, Finding):
                self.report.add(item)
            else:
                yield item

    def _objects(self, subject: Node, predicate: URIRef) -> list[Node]:
        """All objects of (subject, predicate, ?), marked used."""
        found = list(self.graph.objects(subject, predicate))
        self.used.update((subject, predicate, o) for o in found)
        return found

    def _show(self, node: Node) -> str:
        """A node as a person reads it: a local name, a prefixed name, or an anonymous node."""
        if isinstance(node, URIRef):
            if node.startswith(self.namespace):
                return node[len(self.namespace):]
            prefixes = {str(OWL): "owl:", str(RDF): "rdf:", str(RDFS): "rdfs:",
                        str(XSD): "xsd:", VOCABULARY: "cm:"}
            for namespace, prefix in prefixes.items():
                if node.startswith(namespace):
                    return prefix + node[len(namespace):]
            return node.n3(self.graph.namespace_manager)
        if isinstance(node, BNode):
            kinds = sorted(self._show(t) for t in self.graph.objects(node, RDF.type))
            return f"an anonymous {kinds[0]}" if kinds else "an anonymous node"
        if isinstance(node, Literal) and node.datatype is not None:
            return f'"{node}"^^{self._show(node.datatype)}'
        return node.n3()

    def _class(self, iri: URIRef) -> str:
        name = self.namer.name(iri)
        self.classes.add(name)
        if self.namer.is_home(iri):
            self.home_classes.add(name)
        return name

    def _role(self, iri: URIRef) -> str:
        name = self.namer.name(iri)
        self.properties.add(name)
        return name

    def _named_class(self, node: Node, what: str, other: Node) -> str | None:
        """The name of a named class, or None (after a finding) for a class expression
        (``other`` is the right side of the axiom, for the example)."""
        if isinstance(node, URIRef) and node not in (OWL.Thing, OWL.Nothing):
            return self._class(node)
        word = "sub" if what == "rdfs:subClassOf" else "equiv"
        self._note(f"general class axiom ({what} with a class expression on its left)",
                   f"{self._text(node)} {word} {self._text(other)}")
        return None

    def _text(self, node: Node) -> str:
        """A class expression as text, for an example (its own findings are not kept)."""
        try:
            concept = self.expressions.read(node, "", POSITIVE).concept
        except Unreadable:
            concept = None
        finally:
            if isinstance(node, BNode):
                self.expressions.mark(node)
        if concept is None:
            return self._show(node)
        text = format_concept(concept)
        return text if isinstance(concept, ConceptName) else f"({text})"

    def _translate(self, node: Node, where: str, polarity: int) -> Concept | None:
        """The concept of ``node`` (None: nothing of it is left), its findings reported."""
        named = len(self.namer.findings)
        try:
            translation = self.expressions.read(node, where, polarity)
        except Unreadable as problem:
            self._note("malformed class expression", str(problem))
            return None
        for finding in translation.findings:
            self.report.add(finding)
        if self.strict and (translation.findings or len(self.namer.findings) > named):
            return None  # refused already: nothing follows from it
        return translation.concept

    # -- header and declarations ------------------------------------------------------------
    def _header(self) -> URIRef:
        headers = [h for h in self.graph.subjects(RDF.type, OWL.Ontology) if isinstance(h, URIRef)]
        if len(headers) != 1:
            raise OntologyFormatError([Diagnostic(None, (
                f"{self.source}: expected one owl:Ontology with an IRI (it names the namespace "
                f"of the classes and properties), found {len(headers)}"
            ))])
        return headers[0]

    def _mark_headers(self) -> None:
        """The owl:Ontology of the file and of its imports (read already, or reported)."""
        for header in list(self.graph.subjects(RDF.type, OWL.Ontology)):
            self.used.add((header, RDF.type, OWL.Ontology))
            self._objects(header, OWL.versionIRI)
            if not self.strict:
                self._objects(header, OWL.imports)

    def _entities(self) -> set[URIRef]:
        """Every IRI that may be a class or a property, to be named before any is used."""
        found: set[URIRef] = set()
        for kind in (OWL.Class, RDFS.Class, OWL.ObjectProperty, OWL.DatatypeProperty):
            found.update(s for s in self.graph.subjects(RDF.type, kind) if isinstance(s, URIRef))
        for predicate in _ENTITY_POSITIONS:
            for subject, obj in self.graph.subject_objects(predicate):
                found.update(n for n in (subject, obj) if isinstance(n, URIRef))
        return {n for n in found if not str(n).startswith(_VOCABULARIES)}

    def _declared(self, kind: URIRef) -> list[str]:
        """Names of the entities declared as ``kind`` (cm: and owl: terms skipped)."""
        names = []
        for subject in sorted(self.graph.subjects(RDF.type, kind), key=str):
            if not isinstance(subject, URIRef):
                continue  # an anonymous class expression: read where it is used
            self.used.add((subject, RDF.type, kind))
            if subject in (OWL.Thing, OWL.Nothing) or subject in VOCABULARY_CLASSES:
                continue
            if kind == RDFS.Class and (subject, RDF.type, OWL.Class) not in self.graph:
                self._note("rdfs:Class that is no owl:Class", self._show(subject), "read as one")
            names.append(self._role(subject) if kind == OWL.ObjectProperty
                         else self._class(subject))
        return names

    # -- axioms ---------------------------------------------------------------------------
    def _equivalences(self, shapes: Shapes) -> None:
        for subject, body in sorted(self.graph.subject_objects(OWL.equivalentClass)):
            if (subject, RDF.type, RDFS.Datatype) in self.graph:
                continue  # a datatype definition, described with what is left
            self.used.add((subject, OWL.equivalentClass, body))
            if isinstance(subject, BNode) and isinstance(body, URIRef) and not self.strict:
                subject, body = body, subject  # equivalence is symmetric: name on the left
            name = self._named_class(subject, "owl:equivalentClass", body)
            if name is None:
                continue
            if isinstance(body, URIRef) and body not in (OWL.Thing, OWL.Nothing):
                shapes.named_equivalence(name, self._class(body))
                continue
            where = f"the definition of {name}"
            try:
                concept = self.expressions.read(body, where, EXACT).concept
            except Inexact:
                weakened = self._translate(body, where, POSITIVE)
                if not self.strict:
                    self._note("definition with a part outside ALC", name,
                               "weakened to an inclusion")
                if weakened is not None:
                    shapes.superclass(name, weakened)
                continue
            except Unreadable as problem:
                self._note("malformed class expression", str(problem))
                continue
            if concept is not None:
                shapes.definition(name, concept)

    def _subclasses(self, shapes: Shapes) -> None:
        for subject, superclass in sorted(self.graph.subject_objects(RDFS.subClassOf)):
            self.used.add((subject, RDFS.subClassOf, superclass))
            name = self._named_class(subject, "rdfs:subClassOf", superclass)
            if name is None:
                continue
            concept = self._translate(superclass, f"the superclass of {name}", POSITIVE)
            if concept is not None:
                shapes.superclass(name, concept)

    def _disjointness(self, shapes: Shapes) -> None:
        """owl:disjointWith, owl:AllDisjointClasses and owl:disjointUnionOf, as pairs."""
        for first, second in sorted(self.graph.subject_objects(OWL.disjointWith)):
            self.used.add((first, OWL.disjointWith, second))
            self._disjoint_pair(shapes, first, second, "owl:disjointWith")
        for node in sorted(self.graph.subjects(RDF.type, OWL.AllDisjointClasses), key=str):
            self.used.add((node, RDF.type, OWL.AllDisjointClasses))
            self._disjoint_members(shapes, node, self._members(node, OWL.members),
                                   "owl:AllDisjointClasses")
        for subject, head in sorted(self.graph.subject_objects(OWL.disjointUnionOf)):
            self.used.add((subject, OWL.disjointUnionOf, head))
            members = self._members(head, None)
            self._note("disjoint union (owl:disjointUnionOf): that the members cover the class",
                       self._show(subject))
            self._disjoint_members(shapes, subject, members, "owl:disjointUnionOf")

    def _members(self, node: Node, predicate: URIRef | None) -> list[Node]:
        try:
            head = node if predicate is None else self.expressions.one(node, predicate, "")
            self.expressions.mark(head)
            return self.expressions.items(head, "")
        except Unreadable:
            self._note("malformed class expression", f"the members of {self._show(node)}")
            return []

    def _disjoint_members(self, shapes: Shapes, node: Node, members: list[Node],
                          how: str) -> None:
        self.expressions.mark(node)
        for index, first in enumerate(members):
            for second in members[index + 1:]:
                self._disjoint_pair(shapes, first, second, how)

    def _disjoint_pair(self, shapes: Shapes, first: Node, second: Node, how: str) -> None:
        if not all(isinstance(n, URIRef) and n not in (OWL.Thing, OWL.Nothing)
                   for n in (first, second)):
            for node in (first, second):
                if isinstance(node, BNode):
                    self.expressions.mark(node)
            self._note(f"{_DISJOINT} with a class expression ({how})",
                       f"{self._show(first)} / {self._show(second)}")
            return
        names = [self._class(n) for n in (first, second) if isinstance(n, URIRef)]
        if self.strict:
            self._note(f"{_DISJOINT} ({how})", f"{names[0]} / {names[1]}")
            return
        shapes.disjoint(names[0], names[1])

    def _annotated_axioms(self, shapes: Shapes) -> None:
        """owl:Axiom nodes: intervals P(C | D) on a subclass axiom or on cm:conditionedOn;
        people's annotations on any axiom are ignored."""
        for node in sorted(self.graph.subjects(RDF.type, OWL.Axiom), key=str):
            self.used.add((node, RDF.type, OWL.Axiom))
            where = "an owl:Axiom annotation"
            try:
                source = self.expressions.one(node, OWL.annotatedSource, where)
                prop = self.expressions.one(node, OWL.annotatedProperty, where)
                target = self.expressions.one(node, OWL.annotatedTarget, where)
                interval = self._interval(node, where)
            except (Unreadable, _BadInterval) as problem:
                self.expressions.mark(node)
                self._note("malformed interval annotation", str(problem))
                continue
            self.expressions.mark(target)
            if interval is None:
                if prop == CONDITIONED_ON:
                    self._note("malformed interval annotation",
                               f"{where}: cm:conditionedOn needs cm:lower and cm:upper")
                continue  # a comment or label on an axiom
            if prop not in (RDFS.subClassOf, CONDITIONED_ON) or not isinstance(source, URIRef):
                what = ("an owl:equivalentClass axiom (a definition is deterministic)"
                        if prop == OWL.equivalentClass else f"{self._show(prop)} axioms")
                self._note(f"interval on {what}", self._show(source))
                continue
            name = self._class(source)
            given = self._translate(target, f"the owl:Axiom annotation on {name}", POSITIVE)
            if given is None:
                continue
            if prop == CONDITIONED_ON:
                shapes.conditional(name, given, interval)
            else:
                shapes.subclass_interval(name, given, interval)

    # -- intervals --------------------------------------------------------------------------
    def _intervals(self, concepts: list[str], roles: list[str], shapes: Shapes) -> list[Axiom]:
        """Priors of primitive classes and the intervals of roles (defaults when lenient)."""
        axioms: list[Axiom] = []
        for name in concepts:
            interval = self._entity_interval(name, f"class {name}")
            if interval is not None and not (self.strict or shapes.takes_prior(name)):
                self._note("prior of a class that has an inclusion or a definition", name)
                continue
            if interval is None and not self.strict and not shapes.is_described(name):
                interval = self.default_interval
                self._note("class without an interval",
                           name, f"given the prior {format_interval(interval)}")
            if interval is not None:
                axioms.append(ProbabilisticInclusion(name, Top(), interval))
        for role in roles:
            interval = self._entity_interval(role, f"object property {role}")
            if interval is None and not self.strict:
                interval = self.default_interval
                self._note("object property without an interval",
                           role, f"given {format_interval(interval)}")
            if interval is not None:
                axioms.append(RoleAssessment(role, interval))
        return axioms

    def _entity_interval(self, name: str, where: str) -> Interval | None:
        iri = self.namer.iri_of(name)
        if iri is None:
            return None
        try:
            return self._interval(iri, where)
        except _BadInterval as problem:
            self._note("malformed interval annotation", str(problem))
            return None

    def _interval(self, subject: Node, where: str) -> Interval | None:
        lowers = self._objects(subject, LOWER)
        uppers = self._objects(subject, UPPER)
        if not lowers and not uppers:
            return None
        if len(lowers) != 1 or len(uppers) != 1:
            raise _BadInterval(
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
            raise _BadInterval(f"{where}: {self._show(value)} is not a number")
        return float(str(value).strip())

    # -- the cm: vocabulary beyond intervals ---------------------------------------------------
    def _types(self) -> Iterator[TypeDeclaration | Finding]:
        for individual in sorted(self.graph.subjects(RDF.type, INDIVIDUAL_TYPE), key=str):
            self.used.add((individual, RDF.type, INDIVIDUAL_TYPE))
            self.used.add((individual, RDF.type, OWL.NamedIndividual))
            labels = self._objects(individual, RDFS.label)
            classes = self._objects(individual, TYPE_CONCEPT)
            if len(labels) != 1:
                yield Finding("malformed individual type",
                              f"{self._show(individual)}: expected one rdfs:label, found "
                              f"{len(labels)}")
                continue
            names = [self._class(c) for c in classes if isinstance(c, URIRef)]
            yield TypeDeclaration(str(labels[0]), tuple(sorted(names)))

    def _grounding(self) -> Iterator[Axiom | Finding]:
        """Grounding declarations: roots and label lists on the owl:Ontology, rules of
        negative labels on it (the default) or on a label's class."""
        root_kinds: tuple[tuple[typing.Literal["place", "object"], URIRef], ...] = (
            ("place", PLACE_ROOT), ("object", OBJECT_ROOT))
        for root_kind, prop in root_kinds:
            roots = self._classes_of(self.header, prop)
            if len(roots) > 1:
                yield Finding("malformed grounding declaration",
                              f"the ontology's {self._show(prop)}: one class, found "
                              f"{len(roots)}: {', '.join(roots)}")
            elif roots:
                yield RootDeclaration(root_kind, roots[0])
        label_kinds: tuple[tuple[typing.Literal["detector", "region"], URIRef], ...] = (
            ("detector", DETECTOR_LABEL), ("region", REGION_LABEL))
        for label_kind, prop in label_kinds:
            names = self._classes_of(self.header, prop)
            if names:
                yield LabelDeclaration(label_kind, tuple(names))
        subjects = {*self.graph.subjects(DETECTION_SETS_FALSE, None),
                    *self.graph.subjects(DETECTION_KEEPS, None)}
        for subject in sorted(subjects, key=str):
            yield self._detection_rule(subject)

    def _detection_rule(self, subject: Node) -> DetectionRule | Finding:
        label = None if subject == self.header or not isinstance(subject, URIRef) else \
            self._class(subject)
        where = "the ontology" if label is None else f"class {label}"
        values = self._objects(subject, DETECTION_SETS_FALSE)
        keeps = self._classes_of(subject, DETECTION_KEEPS)
        markers = [v for v in values if v in (OTHER_LABELS, NO_LABEL)]
        if not values:
            problem = "cm:detectionKeeps needs cm:detectionSetsFalse cm:otherLabels"
        elif markers and len(values) > 1:
            problem = ("cm:detectionSetsFalse takes classes, or cm:otherLabels alone, or "
                       "cm:noLabel alone; found "
                       + ", ".join(sorted(self._show(v) for v in values)))
        elif keeps and values != [OTHER_LABELS]:
            problem = "cm:detectionKeeps goes with cm:detectionSetsFalse cm:otherLabels only"
        elif values == [OTHER_LABELS]:
            return DetectionRule(label, None, tuple(keeps))
        elif values == [NO_LABEL]:
            return DetectionRule(label, ())
        else:
            return DetectionRule(label, tuple(self._classes_of(subject, DETECTION_SETS_FALSE)))
        return Finding("malformed grounding declaration", f"{where}: {problem}")

    def _classes_of(self, subject: Node, predicate: URIRef) -> list[str]:
        return sorted(self._class(v) for v in self._objects(subject, predicate)
                      if isinstance(v, URIRef))

    # -- what is left -----------------------------------------------------------------------
    def _leftovers(self) -> None:
        ignorable = set(HUMAN_ANNOTATIONS) | {
            p for p in self.graph.subjects(RDF.type, OWL.AnnotationProperty)
            if not str(p).startswith(VOCABULARY)
        }
        for finding in describe_leftovers(self.graph, self.used, ignorable, self._show,
                                          lenient=not self.strict):
            self.report.add(finding)


class _BadInterval(Exception):
    """cm:lower / cm:upper that are not one number each."""


def _parents_first(concepts: list[str], axioms: Sequence[Axiom]) -> list[str]:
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
    for name in parents_first(uses, uses):  # a parent on a cycle does not count
        depths[name] = 1 + max((depths[p] for p in uses.get(name, ()) if p in depths and p != name),
                               default=-1)
    return sorted(uses, key=lambda name: (depths[name], name))


def _in_concept_order(axiom: Axiom, order: dict[str, int]) -> Axiom:
    """A grounding declaration with its lists in the order of the concept declaration."""
    rank = order.__getitem__
    match axiom:
        case LabelDeclaration(kind=kind, names=names):
            return LabelDeclaration(kind, tuple(sorted(names, key=rank)))
        case DetectionRule(label=label, sets_false=sets_false, keeps=keeps):
            listed = None if sets_false is None else tuple(sorted(sets_false, key=rank))
            return DetectionRule(label, listed, tuple(sorted(keeps, key=rank)))
    return axiom


def _reading_order(axiom: Axiom, order: dict[str, int]) -> tuple[int, int, str]:
    """Sort key of imported axioms: by concept, parents first, crisp before probabilistic;
    role assessments last."""
    match axiom:
        case Definition(name=name, body=body):
            return (order[name], 0, format_concept(body))
        case Inclusion(name=name, superconcept=body):
            return (order[name], 1, format_concept(body))
        case ProbabilisticInclusion(name=name, given=given):
            return (order[name], 2, format_concept(given))
        case RoleAssessment(role=role):
            return (len(order), 3, role)
    return (len(order), 4, "")

