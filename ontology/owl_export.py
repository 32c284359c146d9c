"""Ontology -> OWL 2 RDF graph (the mapping of docs/owl-annotations.md).

Every CRALC construct has one OWL 2 rendering, chosen so that the import in
``ontology.owl_import`` can read it back losslessly and a crisp OWL tool sees only what is
crisply true: a conditional P(C | D) becomes a subclass-axiom annotation only when the
ontology really says C ⊑ D; otherwise it is an owl:Axiom node with no main triple.
"""

from __future__ import annotations

import itertools
from decimal import Decimal

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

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
    TYPE_INDIVIDUAL_PREFIX,
    UPPER,
    VOCABULARY,
    VOCABULARY_CLASSES,
    namespace_of,
    ontology_iri,
)
from ontology.syntax import (
    And,
    Bottom,
    Concept,
    ConceptName,
    Definition,
    DetectionRule,
    Exists,
    Forall,
    Inclusion,
    Interval,
    LabelDeclaration,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    RootDeclaration,
    Top,
    TypeDeclaration,
)


def to_graph(ontology: Ontology, stem: str = "ontology") -> Graph:
    """The OWL 2 RDF graph of ``ontology``; ``stem`` names the default IRI when it has none."""
    return _GraphWriter(ontology_iri(ontology.iri, stem)).write(ontology)


def interval_literal(value: float) -> Literal:
    """An xsd:decimal whose digits are those of ``repr``: the shortest that parse back to the
    same float. Not xsd:double: rdflib's Turtle writer prints doubles with 7 digits."""
    return Literal(format(Decimal(repr(float(value))), "f"), datatype=XSD.decimal)


class _GraphWriter:
    """Builds one graph.

    Every class expression is a fresh blank-node tree, even the annotated target of a
    subclass axiom (a copy of the superclass, as owlready2 writes it too): rdflib's Turtle
    writer loses list cells of blank nodes that are referenced twice.
    """

    def __init__(self, iri: str) -> None:
        self.iri = URIRef(iri)
        self.namespace = namespace_of(iri)
        self.graph = Graph()
        self.blank_numbers = itertools.count(1)
        self.graph.bind("owl", OWL)
        self.graph.bind("cm", VOCABULARY)
        self.graph.bind("", self.namespace)

    def write(self, ontology: Ontology) -> Graph:
        self.graph.add((self.iri, RDF.type, OWL.Ontology))
        self._declare_vocabulary()
        for name in ontology.concepts:
            self.graph.add((self.name(name), RDF.type, OWL.Class))
        for role in ontology.roles:
            self.graph.add((self.name(role), RDF.type, OWL.ObjectProperty))
        for declaration in ontology.types.values():
            self._type(declaration)
        for axiom in ontology.axioms:
            match axiom:
                case Inclusion(name=name, superconcept=superconcept):
                    self.graph.add((self.name(name), RDFS.subClassOf, self.concept(superconcept)))
                case Definition(name=name, body=body):
                    self.graph.add((self.name(name), OWL.equivalentClass, self.concept(body)))
                case ProbabilisticInclusion():
                    inclusion = ontology.inclusions.get(axiom.name)
                    crisp = inclusion is not None and inclusion.superconcept == axiom.given
                    self._probabilistic_inclusion(axiom, crisp)
                case RoleAssessment(role=role, interval=interval):
                    self._interval(self.name(role), interval)
                case RootDeclaration(kind=kind, name=name):
                    root = PLACE_ROOT if kind == "place" else OBJECT_ROOT
                    self.graph.add((self.iri, root, self.name(name)))
                case LabelDeclaration(kind=kind, names=names):
                    label = DETECTOR_LABEL if kind == "detector" else REGION_LABEL
                    for name in names:
                        self.graph.add((self.iri, label, self.name(name)))
                case DetectionRule():
                    self._detection_rule(axiom)
        return self.graph

    def _detection_rule(self, rule: DetectionRule) -> None:
        """On the ontology (the default rule) or on the label's class (its own rule)."""
        subject = self.iri if rule.label is None else self.name(rule.label)
        if rule.sets_false is None:
            self.graph.add((subject, DETECTION_SETS_FALSE, OTHER_LABELS))
            for name in rule.keeps:
                self.graph.add((subject, DETECTION_KEEPS, self.name(name)))
        elif not rule.sets_false:
            self.graph.add((subject, DETECTION_SETS_FALSE, NO_LABEL))
        for name in rule.sets_false or ():
            self.graph.add((subject, DETECTION_SETS_FALSE, self.name(name)))

    def name(self, local: str) -> URIRef:
        return URIRef(self.namespace + local)

    def concept(self, concept: Concept) -> Node:
        """The node of a class expression (a fresh blank-node tree for anything not named)."""
        match concept:
            case ConceptName(name=name):
                return self.name(name)
            case Top():
                return OWL.Thing
            case Bottom():
                return OWL.Nothing
            case And(operands=operands):
                return self._boolean(OWL.intersectionOf, operands)
            case Or(operands=operands):
                return self._boolean(OWL.unionOf, operands)
            case Not(operand=operand):
                node = self._anonymous(OWL.Class)
                self.graph.add((node, OWL.complementOf, self.concept(operand)))
                return node
            case Exists(role=role, filler=filler):
                return self._restriction(OWL.someValuesFrom, role, filler)
            case Forall(role=role, filler=filler):
                return self._restriction(OWL.allValuesFrom, role, filler)
        raise TypeError(f"not a CRALC concept: {concept!r}")

    def _boolean(self, constructor: URIRef, operands: tuple[Concept, ...]) -> BNode:
        node = self._anonymous(OWL.Class)
        self.graph.add((node, constructor, self._list([self.concept(op) for op in operands])))
        return node

    def _list(self, items: list[Node]) -> Node:
        """An RDF list (rdf:first / rdf:rest cells ending in rdf:nil), order kept."""
        head: Node = RDF.nil
        for item in reversed(items):
            cell = self._blank()
            self.graph.add((cell, RDF.first, item))
            self.graph.add((cell, RDF.rest, head))
            head = cell
        return head

    def _restriction(self, constructor: URIRef, role: str, filler: Concept) -> BNode:
        node = self._anonymous(OWL.Restriction)
        self.graph.add((node, OWL.onProperty, self.name(role)))
        self.graph.add((node, constructor, self.concept(filler)))
        return node

    def _anonymous(self, kind: URIRef) -> BNode:
        node = self._blank()
        self.graph.add((node, RDF.type, kind))
        return node

    def _blank(self) -> BNode:
        """Blank nodes numbered in creation order, so one ontology always gives one file."""
        return BNode(f"n{next(self.blank_numbers)}")

    def _declare_vocabulary(self) -> None:
        """Declare the cm: terms so that OWL tools read them as annotations, not as errors."""
        for prop in ANNOTATION_PROPERTIES:
            self.graph.add((prop, RDF.type, OWL.AnnotationProperty))
        for cls in VOCABULARY_CLASSES:
            self.graph.add((cls, RDF.type, OWL.Class))

    def _type(self, declaration: TypeDeclaration) -> None:
        individual = self.name(TYPE_INDIVIDUAL_PREFIX + declaration.name)
        self.graph.add((individual, RDF.type, OWL.NamedIndividual))
        self.graph.add((individual, RDF.type, INDIVIDUAL_TYPE))
        self.graph.add((individual, RDFS.label, Literal(declaration.name)))
        for concept in declaration.concepts:
            self.graph.add((individual, TYPE_CONCEPT, self.name(concept)))

    def _probabilistic_inclusion(self, axiom: ProbabilisticInclusion, crisp: bool) -> None:
        """A prior annotates its class; P(C | D) annotates the axiom C rdfs:subClassOf D when
        the ontology has it (``crisp``), else an owl:Axiom node of cm:conditionedOn."""
        if axiom.is_prior:
            self._interval(self.name(axiom.name), axiom.interval)
            return
        node = self._anonymous(OWL.Axiom)
        self.graph.add((node, OWL.annotatedSource, self.name(axiom.name)))
        self.graph.add((node, OWL.annotatedProperty, RDFS.subClassOf if crisp else CONDITIONED_ON))
        self.graph.add((node, OWL.annotatedTarget, self.concept(axiom.given)))
        self._interval(node, axiom.interval)

    def _interval(self, subject: Node, interval: Interval) -> None:
        self.graph.add((subject, LOWER, interval_literal(interval.lower)))
        self.graph.add((subject, UPPER, interval_literal(interval.upper)))
