"""OWL 2 class expressions -> ALC concepts, exactly or, outside ALC, by sound weakening.

An OWL class expression in a superclass may say more than ALC can (``min 3 hasTopping``,
``hasValue Italy``, a data restriction). Dropping the whole axiom would lose its ALC part
too; replacing the construct by something it implies keeps what can be kept and stays
true: in a *positive* position (a superclass, under an even number of complements) the
construct may be replaced by anything it implies, in a *negative* one by anything that
implies it. So ``min n r.C`` (n >= 2) becomes ``some r.C`` where positive, and a construct
with no ALC consequence becomes ``top`` where positive and ``bottom`` where negative, which
the connectives around it then absorb (``A and top`` is ``A``, ``some r.bottom`` is
``bottom``, ...). Exact translations stay exact: ``min 1 r.C`` is ``some r.C``, ``max 0
r.C`` is ``only r.not C``. A definition must be exact; when it is not, the caller weakens
it to an inclusion (``ontology.owl_import``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

from ontology.errors import Diagnostic, OntologyError
from ontology.owl_report import Finding
from ontology.syntax import And, Bottom, Concept, ConceptName, Exists, Forall, Not, Or, Top

Triple = tuple[Node, Node, Node]

#: Where a class expression stands: positive (may be weakened), negative (may be
#: strengthened) or exact (a definition: may not change).
POSITIVE, NEGATIVE, EXACT = 1, -1, 0

_MIN: set[Node] = {OWL.minCardinality, OWL.minQualifiedCardinality}
_MAX: set[Node] = {OWL.maxCardinality, OWL.maxQualifiedCardinality}
_EXACTLY: set[Node] = {OWL.cardinality, OWL.qualifiedCardinality}
_CARDINALITIES = _MIN | _MAX | _EXACTLY
_CONSTRUCTORS = (OWL.intersectionOf, OWL.unionOf, OWL.complementOf, OWL.someValuesFrom,
                 OWL.allValuesFrom)
_OUTSIDE_ALC = {
    OWL.hasValue: "owl:hasValue restriction (individuals)",
    OWL.hasSelf: "owl:hasSelf restriction",
    OWL.oneOf: "enumeration of individuals (owl:oneOf)",
    OWL.onProperties: "n-ary data restriction (owl:onProperties)",
}


class _ExpressionError(OntologyError):
    """A class expression the import cannot take as it is; one message, no position."""

    def __init__(self, message: str) -> None:
        super().__init__([Diagnostic(None, message)])


class Inexact(_ExpressionError):
    """An exact translation was asked for and the expression is outside ALC (the reader
    then weakens the definition to an inclusion)."""


class Unreadable(_ExpressionError):
    """Not a class expression at all (a malformed list, a literal, a cycle of nodes)."""


@dataclass
class Translation:
    """A concept (None: dropped, i.e. top where positive, bottom where negative) and what
    was given up or changed to get it."""

    concept: Concept | None
    findings: list[Finding] = field(default_factory=list)


class ExpressionReader:
    """Reads the class expressions of one graph.

    ``class_name`` and ``role_name`` name a class or property IRI; ``is_data_property``
    tells a data property (restrictions on it have no ALC meaning); every triple read is
    added to ``used``.
    """

    def __init__(self, graph: Graph, class_name: Callable[[URIRef], str],
                 role_name: Callable[[URIRef], str],
                 is_data_property: Callable[[URIRef], bool], used: set[Triple]) -> None:
        self.graph = graph
        self.class_name = class_name
        self.role_name = role_name
        self.is_data_property = is_data_property
        self.used = used

    def read(self, node: Node, where: str, polarity: int) -> Translation:
        """The concept of ``node`` at ``polarity`` (Inexact if EXACT cannot be met)."""
        findings: list[Finding] = []
        concept = _Walk(self, where, polarity, findings).concept(node, polarity, ())
        return Translation(concept, findings)

    def objects(self, node: Node, predicate: URIRef) -> list[Node]:
        found = list(self.graph.objects(node, predicate))
        self.used.update((node, predicate, o) for o in found)
        return found

    def one(self, node: Node, predicate: URIRef, where: str) -> Node:
        found = self.objects(node, predicate)
        if len(found) != 1:
            raise Unreadable(f"{where}: expected exactly one {_show(predicate)}, "
                             f"found {len(found)}")
        return found[0]

    def items(self, head: Node, where: str) -> list[Node]:
        """The members of an RDF list, in order."""
        items: list[Node] = []
        seen: set[Node] = set()
        while head != RDF.nil:
            if head in seen or not isinstance(head, BNode):
                raise Unreadable(f"{where}: malformed RDF list")
            seen.add(head)
            items.append(self.one(head, RDF.first, where))
            head = self.one(head, RDF.rest, where)
        return items

    def mark(self, node: Node) -> None:
        """Mark every triple of the blank-node tree under ``node`` read."""
        stack = [node]
        while stack:
            for triple in self.graph.triples((stack.pop(), None, None)):
                if triple not in self.used:
                    self.used.add(triple)
                    if isinstance(triple[2], BNode):
                        stack.append(triple[2])


@dataclass
class _Walk:
    reader: ExpressionReader
    where: str
    polarity: int
    findings: list[Finding]

    def outside(self, kind: str, polarity: int, change: str | None = None) -> None:
        """A construct outside ALC: give it up (or change it) where ``polarity`` allows."""
        if polarity == EXACT:
            raise Inexact(kind)
        self.findings.append(Finding(kind, self.where, change))

    def concept(self, node: Node, polarity: int, path: tuple[Node, ...]) -> Concept | None:
        if node == OWL.Thing:
            return Top()
        if node == OWL.Nothing:
            return Bottom()
        if isinstance(node, URIRef):
            if node.startswith(str(XSD)) or node == RDFS.Literal:
                self.outside("datatype where a class is expected", polarity)
                return None
            return ConceptName(self.reader.class_name(node))
        if not isinstance(node, BNode):
            raise Unreadable(f"{self.where}: {node.n3()} is not a class")
        if node in path:
            raise Unreadable(f"{self.where}: a class expression contains itself")
        path = (*path, node)
        self.reader.mark(node)
        predicates = set(self.reader.graph.predicates(node, None))
        for predicate, kind in _OUTSIDE_ALC.items():
            if predicate in predicates:
                self.outside(kind, polarity)
                return None
        if predicates & _CARDINALITIES:
            return self.cardinality(node, predicates & _CARDINALITIES, polarity, path)
        constructors = [p for p in _CONSTRUCTORS if p in predicates]
        if len(constructors) != 1:
            if RDFS.Datatype in self.reader.graph.objects(node, RDF.type):
                self.outside("datatype where a class is expected", polarity)
                return None
            found = ", ".join(_show(p) for p in constructors) or "none"
            raise Unreadable(
                f"{self.where}: an anonymous class needs exactly one of owl:intersectionOf, "
                f"owl:unionOf, owl:complementOf, owl:someValuesFrom, owl:allValuesFrom "
                f"(found {found})")
        constructor = constructors[0]
        argument = self.reader.one(node, constructor, self.where)
        if constructor in (OWL.intersectionOf, OWL.unionOf):
            items = self.reader.items(argument, self.where)
            if len(items) < 2:
                raise Unreadable(f"{self.where}: {_show(constructor)} needs at least 2 classes")
            operands = [self.concept(item, polarity, path) for item in items]
            return _connective(constructor == OWL.intersectionOf, operands, polarity)
        if constructor == OWL.complementOf:
            inner = self.concept(argument, -polarity, path)
            return None if inner is None else Not(inner)
        role = self.role(node, polarity)
        if role is None:
            return None
        filler = self.concept(argument, polarity, path)
        return _restriction(constructor == OWL.someValuesFrom, role, filler, polarity)

    def role(self, node: Node, polarity: int) -> str | None:
        """The role a restriction is on, or None (after a finding) when it is no ALC role."""
        prop = self.reader.one(node, OWL.onProperty, self.where)
        if isinstance(prop, BNode):
            self.outside("restriction on an inverse property (owl:inverseOf)", polarity)
            return None
        if not isinstance(prop, URIRef) or self.reader.is_data_property(prop) or any(
            isinstance(o, Literal) or (isinstance(o, URIRef) and o.startswith(str(XSD)))
            for p in (OWL.someValuesFrom, OWL.allValuesFrom, OWL.onDataRange)
            for o in self.reader.graph.objects(node, p)
        ):
            self.outside("restriction on a data property", polarity)
            return None
        return self.reader.role_name(prop)

    def cardinality(self, node: Node, found: set[Node], polarity: int,
                    path: tuple[Node, ...]) -> Concept | None:
        """``min/max/exactly n r.C``: exact for min 1 (some) and max 0 / exactly 0 (only
        not); min n and exactly n (n >= 1) weakened to ``some`` where positive; dropped
        otherwise."""
        predicate = URIRef(str(min(found, key=str)))
        kind = f"cardinality restriction ({_show(predicate)})"
        number = self.reader.one(node, predicate, self.where)
        role = self.role(node, polarity)
        if role is None:
            return None
        qualifiers = self.reader.objects(node, OWL.onClass)
        filler = self.concept(qualifiers[0], polarity, path) if qualifiers else Top()
        if filler is None:
            self.outside(kind, polarity)
            return None
        try:
            count = int(str(number))
        except ValueError:
            raise Unreadable(f"{self.where}: {_show(predicate)} {number.n3()} is not a "
                             "number") from None
        if predicate in _MIN and count == 0:
            return Top()
        if (predicate in _MIN and count == 1) or count == 0:
            return Exists(role, filler) if count else Forall(role, _negation(filler))
        if predicate in _MAX or polarity != POSITIVE:
            self.outside(kind, polarity)
            return None
        self.outside(kind, polarity, "weakened to `some` (at least one)")
        return Exists(role, filler)


def _negation(concept: Concept) -> Concept:
    return Bottom() if isinstance(concept, Top) else Not(concept)


def _connective(conjunction: bool, operands: list[Concept | None],
                polarity: int) -> Concept | None:
    """And/Or of ``operands``, a dropped one being top where positive, bottom where
    negative: absorbed by one connective, absorbing the other."""
    kept = [op for op in operands if op is not None]
    absorbed = conjunction == (polarity == POSITIVE)
    if len(kept) < len(operands) and not absorbed:
        return None
    if not kept:
        return None
    if len(kept) == 1:
        return kept[0]
    return And(tuple(kept)) if conjunction else Or(tuple(kept))


def _restriction(existential: bool, role: str, filler: Concept | None,
                 polarity: int) -> Concept | None:
    if filler is not None:
        return Exists(role, filler) if existential else Forall(role, filler)
    # A dropped filler: top where positive, bottom where negative.
    if existential:
        return Exists(role, Top()) if polarity == POSITIVE else None
    return None if polarity == POSITIVE else Forall(role, Bottom())


_PREFIXES = {str(OWL): "owl:", str(RDF): "rdf:", str(RDFS): "rdfs:", str(XSD): "xsd:"}


def _show(node: Node) -> str:
    for namespace, prefix in _PREFIXES.items():
        if isinstance(node, URIRef) and node.startswith(namespace):
            return prefix + node[len(namespace):]
    return node.n3()
