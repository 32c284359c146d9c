"""Compile an ontology over a place and its evidence classes into a ``Template``.

Individuals are the place ``x`` and one representative ``o<k>`` per evidence class;
nodes are built on demand and memoised by (concept expression, individual), lifted
edges carry multiplicities and fanouts, and ``simplify=True`` folds what compilation
already knows into constants. The nodes, lifting and simplification: docs/design.md
§2.2, §2.6, §2.7.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

from credal.grounding.errors import GroundingError
from credal.grounding.options import Vocabulary
from credal.grounding.rules import FREE, CptRule, Row, cpt_rule
from credal.grounding.template import (
    FALSE,
    ONE,
    TRUE,
    Count,
    EdgeSpec,
    Fixed,
    NodeSpec,
    Template,
)
from credal.network import Kind, ancestors
from ontology.errors import InternalError
from ontology.printer import format_concept
from ontology.syntax import (
    And,
    Bottom,
    Concept,
    ConceptName,
    Exists,
    Forall,
    Not,
    Or,
    Top,
)

Value = int | Fixed
Shape = tuple[tuple[str | None, bool, bool], ...]


@dataclass(frozen=True)
class Individual:
    """The place (``cls`` None) or the representative of evidence class ``cls``."""

    name: str
    cls: int | None
    allowed: frozenset[str] | None

    @property
    def copies(self) -> Count:
        return ONE if self.cls is None else Count(((self.cls, 0),))


@dataclass(frozen=True)
class Successor:
    """A successor b of a in a role pair: how many such b each copy of a has
    (``multiplicity``) and how many copies of a each copy of b serves (``fanout``)."""

    name: str
    individual: Individual
    multiplicity: Count
    fanout: Count


@dataclass(frozen=True)
class Term:
    """A gate input: a node (or constant) with the lifting counts of its edge."""

    value: Value
    multiplicity: Count = ONE
    fanout: Count = ONE


def _node_of(term: Term) -> int:
    """The node of a gate input left after folding: every constant is absorbing or neutral."""
    if isinstance(term.value, Fixed):
        raise InternalError(f"the constant {term.value} was left among a gate's inputs")
    return term.value


def compile_template(vocabulary: Vocabulary, shape: Shape, simplify: bool) -> Template:
    """The template of a place whose objects form evidence classes of this ``shape``."""
    return _Compiler(vocabulary, shape, simplify).template()


def compile_place(vocabulary: Vocabulary, shape: Shape) -> tuple[_Compiler, dict[str, Value]]:
    """The compiler (simplifying) after the place concepts and the evidence of this
    ``shape``, unpruned, to be forked for query concepts; the place concepts' values."""
    compiler = _Compiler(vocabulary, shape, True)
    return compiler, compiler.compile_place()


class _Compiler:
    def __init__(self, vocabulary: Vocabulary, shape: Shape, simplify: bool) -> None:
        self.ontology = vocabulary.ontology
        self.options = vocabulary.options
        self.vocabulary = vocabulary
        self.shape = shape
        self.simplify = simplify
        self.place = Individual("x", None, vocabulary.place_allowed)
        self.objects = [
            Individual(f"o{k + 1}", k, vocabulary.object_allowed) for k in range(len(shape))
        ]
        self.nodes: list[NodeSpec] = []
        self.values: dict[tuple[Concept, str], Value] = {}
        self.roles: dict[tuple[str, str, str], Value] = {}
        self.negated_roles: dict[Value, Term] = {}
        self.rules: dict[str, CptRule] = {}
        self.in_progress: list[tuple[Concept, str]] = []
        self.hard: dict[int, int] = {}
        self.soft: dict[int, int] = {}
        self.observed_hard, self.observed_soft = self._observations()

    # -- evidence ------------------------------------------------------------
    def _observations(self) -> tuple[dict[tuple[str, str], int], dict[tuple[str, str], int]]:
        """Hard values and soft-evidence classes per (concept name, individual name)."""
        hard: dict[tuple[str, str], int] = {}
        soft: dict[tuple[str, str], int] = {}
        if self.options.observe_place_root:
            hard[(self.vocabulary.place_root, self.place.name)] = 1
        for k, (label, is_soft, _) in enumerate(self.shape):
            individual = self.objects[k].name
            if label is None:
                continue
            for other in self.vocabulary.sets_false(label):
                hard[(other, individual)] = 0
            if is_soft:
                soft[(label, individual)] = k
            else:
                hard[(label, individual)] = 1
        return hard, soft

    def _observe(self, name: str, individual: Individual, value: Value) -> Value:
        """Attach the evidence on name(individual) to its node; with simplification the
        consumers see the observed constant instead of the node."""
        key = (name, individual.name)
        if key in self.observed_hard:
            observed = self.observed_hard[key]
            if isinstance(value, Fixed):
                if value.value != bool(observed):
                    raise GroundingError(
                        f"evidence {name}({individual.name})={observed} is impossible: "
                        f"the ontology makes {name}({individual.name}) always {int(value.value)}"
                    )
                return value
            self._attach(self.hard, value, observed, key)
            return Fixed(bool(observed)) if self.simplify else value
        if key in self.observed_soft and not isinstance(value, Fixed):
            self._attach(self.soft, value, self.observed_soft[key], key)
        return value

    def _attach(self, table: dict[int, int], node: int, item: int, key: tuple[str, str]) -> None:
        if node in self.hard or node in self.soft:
            raise GroundingError(
                f"node {self.nodes[node].name!r} is observed twice (again as {key[0]}({key[1]}))"
            )
        table[node] = item

    # -- entry points ----------------------------------------------------------
    def template(self) -> Template:
        return _pruned(self.shape, self.nodes, self.compile_place(), self.hard, self.soft)

    def compile_place(self) -> dict[str, Value]:
        """Every place concept at the place and every observed pair: the value of each
        place concept (the nodes are in ``nodes``, unpruned)."""
        queries = {
            concept: self.value(ConceptName(concept), self.place)
            for concept in self.vocabulary.place_concepts
        }
        by_name = {i.name: i for i in (self.place, *self.objects)}
        for name, individual in [*self.observed_hard, *self.observed_soft]:
            self.value(ConceptName(name), by_name[individual])
        return queries

    def fork(self) -> _Compiler:
        """A compiler that goes on from this one's nodes and memo without changing them
        (copies of the containers: a few microseconds per thousand nodes)."""
        other = copy.copy(self)
        other.nodes = list(self.nodes)
        other.values = dict(self.values)
        other.roles = dict(self.roles)
        other.negated_roles = dict(self.negated_roles)
        other.rules = dict(self.rules)
        other.in_progress = []
        other.hard = dict(self.hard)
        other.soft = dict(self.soft)
        return other

    # -- concepts --------------------------------------------------------------
    def value(self, concept: Concept, individual: Individual) -> Value:
        key = (concept, individual.name)
        if key in self.values:
            return self.values[key]
        if key in self.in_progress:
            cycle = [format_concept(c) for c, _ in self.in_progress[self.in_progress.index(key):]]
            raise GroundingError(f"cyclic concept definitions: {' -> '.join(cycle)}")
        self.in_progress.append(key)
        result = self._compile(concept, individual)
        self.in_progress.pop()
        self.values[key] = result
        return result

    def _compile(self, concept: Concept, individual: Individual) -> Value:
        name = _node_name(concept, individual.name)
        match concept:
            case Top():
                return self._constant(True, name)
            case Bottom():
                return self._constant(False, name)
            case ConceptName(name=concept_name):
                return self._observe(
                    concept_name, individual, self._named(concept_name, individual, name)
                )
            case And(operands=operands) | Or(operands=operands):
                kind = Kind.AND if isinstance(concept, And) else Kind.OR
                terms = [Term(self.value(op, individual)) for op in operands]
                return self._gate(kind, terms, name).value
            case Not(operand=operand):
                return self._gate(Kind.NOT, [Term(self.value(operand, individual))], name).value
            case Exists() | Forall():
                return self._restriction(concept, individual, name)
        raise TypeError(f"not a concept expression: {concept!r}")

    def _named(self, concept_name: str, individual: Individual, name: str) -> Value:
        if individual.allowed is not None and concept_name not in individual.allowed:
            return self._constant(False, name)
        definition = self.ontology.definitions.get(concept_name)
        if definition is not None:
            value = self.value(definition.body, individual)
            body_name = _node_name(definition.body, individual.name)
            if isinstance(value, int) and self.nodes[value].name == body_name:
                self.nodes[value] = replace(self.nodes[value], name=name)  # readable: Room(x)
            return value
        if concept_name not in self.rules:
            self.rules[concept_name] = cpt_rule(self.ontology, concept_name)
        rule = self.rules[concept_name]
        if rule.given is None:
            return self._root(name, rule.when_true)
        parent = self.value(rule.given, individual)
        if isinstance(parent, Fixed):
            return self._root(name, rule.when_true if parent.value else rule.when_false)
        return self._add(NodeSpec(name, Kind.CPT, (EdgeSpec(parent),), (rule.when_false,
                                                                          rule.when_true)))

    def _restriction(self, concept: Exists | Forall, individual: Individual, name: str) -> Value:
        """(∃r.C)(a) = OR_b AND(r(a,b), C(b)); (∀r.C)(a) = AND_b OR(¬r(a,b), C(b))."""
        exists = isinstance(concept, Exists)
        terms = []
        for successor in self._successors(individual):
            role = self._role(concept.role, individual, successor)
            filler = self.value(concept.filler, successor.individual)
            role_text = f"{concept.role}({individual.name},{successor.name})"
            filler_text = _node_name(concept.filler, successor.name)
            filler_term = Term(filler, ONE, successor.fanout)
            if exists:
                pair = self._gate(
                    Kind.AND, [Term(role), filler_term], f"[{role_text} and {filler_text}]", True
                )
            else:
                negated = self._negated_role(role, role_text)
                pair = self._gate(
                    Kind.OR, [negated, filler_term], f"[not {role_text} or {filler_text}]", True
                )
            terms.append(Term(pair.value, pair.multiplicity * successor.multiplicity,
                              pair.fanout))
        return self._gate(Kind.OR if exists else Kind.AND, terms, name).value

    def _negated_role(self, role: Value, role_text: str) -> Term:
        """not r(a, b), one node for every ``only r.`` at a: two restrictions on the same
        role share it (they would otherwise make two nodes of one name)."""
        if role not in self.negated_roles:
            self.negated_roles[role] = self._gate(Kind.NOT, [Term(role)], f"[not {role_text}]")
        return self.negated_roles[role]

    def _successors(self, individual: Individual) -> list[Successor]:
        out = []
        for other in (self.place, *self.objects):
            if other is not individual:
                out.append(Successor(other.name, other, other.copies, individual.copies))
                continue
            if self.options.self_pairs:
                out.append(Successor(other.name, other, ONE, ONE))
            if other.cls is not None and self.shape[other.cls][2]:
                others = Count(((other.cls, -1),))
                out.append(Successor(other.name + "'", other, others, others))
        return out

    def _role(self, role: str, individual: Individual, successor: Successor) -> Value:
        key = (role, individual.name, successor.name)
        if key not in self.roles:
            interval = self.ontology.role_intervals.get(role)
            row = (float(interval.lower), float(interval.upper)) if interval else FREE
            observed = (
                self.options.observe_contains
                and role == self.options.contains_role
                and individual is self.place
                and successor.individual is not self.place
            )
            if observed and self.simplify:
                self.roles[key] = TRUE
            else:
                node = self._add(NodeSpec(f"{role}({individual.name},{successor.name})",
                                          Kind.CPT, (), (row,)))
                if observed:
                    self.hard[node] = 1
                self.roles[key] = node
        return self.roles[key]

    # -- nodes -----------------------------------------------------------------
    def _constant(self, value: bool, name: str) -> Value:
        return Fixed(value) if self.simplify else self._root(name, (float(value),) * 2)

    def _root(self, name: str, row: Row) -> Value:
        if self.simplify and row in ((0.0, 0.0), (1.0, 1.0)):
            return Fixed(row[0] == 1.0)
        return self._add(NodeSpec(name, Kind.CPT, (), (row,)))

    def _gate(self, kind: Kind, terms: Sequence[Term], name: str, pair: bool = False) -> Term:
        """A gate over ``terms`` with constants folded away. A gate left with one input
        is that input: with its counts inside a role pair (the caller multiplies them
        in), only when they are 1 at the level of individuals."""
        if kind is Kind.NOT:
            (term,) = terms
            if isinstance(term.value, Fixed):
                return Term(Fixed(not term.value.value))
            return Term(self._add(NodeSpec(name, kind, (EdgeSpec(term.value),))))
        absorbing, neutral = (FALSE, TRUE) if kind is Kind.AND else (TRUE, FALSE)
        if any(t.value == absorbing for t in terms):
            return Term(absorbing)
        inputs = list(dict.fromkeys(t for t in terms if t.value != neutral))
        if not inputs:
            return Term(self._constant(neutral.value, name))
        if len(inputs) == 1:
            (term,) = inputs
            if term.multiplicity == ONE and (pair or term.fanout == ONE):
                return term
        edges = tuple(EdgeSpec(_node_of(t), t.multiplicity, t.fanout) for t in inputs)
        return Term(self._add(NodeSpec(name, kind, edges)))

    def _add(self, spec: NodeSpec) -> int:
        self.nodes.append(spec)
        return len(self.nodes) - 1


def _node_name(concept: Concept, individual: str) -> str:
    if isinstance(concept, ConceptName):
        return f"{concept.name}({individual})"
    return f"[{format_concept(concept)}]({individual})"


def _pruned(
    shape: Shape,
    nodes: Sequence[NodeSpec],
    queries: dict[str, Value],
    hard: dict[int, int],
    soft: dict[int, int],
) -> Template:
    """Keep the ancestors of query and evidence nodes that are connected to a query node
    (the rest is barren or independent of every query), renumbered parents-first."""
    query_nodes = [q for q in queries.values() if not isinstance(q, Fixed)]
    needed = needed_nodes(nodes, queries, hard, soft)
    component = _components(nodes, needed)
    wanted = {component[q] for q in query_nodes}
    kept = [i for i in sorted(needed) if component[i] in wanted]
    return renumbered(shape, nodes, kept, queries, hard, soft)


def needed_nodes(nodes: Sequence[NodeSpec], queries: Mapping[str, Value],
                 hard: Mapping[int, int], soft: Mapping[int, int]) -> set[int]:
    """The query and evidence nodes and their ancestors: every other node is barren."""
    query_nodes = [q for q in queries.values() if not isinstance(q, Fixed)]
    return ancestors([*query_nodes, *hard, *soft], lambda i: (e.node for e in nodes[i].parents))


def renumbered(
    shape: Shape,
    nodes: Sequence[NodeSpec],
    kept: Sequence[int],
    queries: Mapping[str, Value],
    hard: Mapping[int, int],
    soft: Mapping[int, int],
) -> Template:
    """The template of the nodes ``kept`` (sorted, closed under parents), numbered in
    that order; evidence on the others is dropped."""
    index = {old: new for new, old in enumerate(kept)}
    specs = tuple(
        NodeSpec(
            nodes[i].name,
            nodes[i].kind,
            tuple(EdgeSpec(index[e.node], e.multiplicity, e.fanout) for e in nodes[i].parents),
            nodes[i].rows,
        )
        for i in kept
    )
    return Template(
        shape=shape,
        nodes=specs,
        queries=MappingProxyType(
            {c: q if isinstance(q, Fixed) else index[q] for c, q in queries.items()}
        ),
        hard=MappingProxyType({index[i]: v for i, v in hard.items() if i in index}),
        soft=MappingProxyType({index[i]: k for i, k in soft.items() if i in index}),
    )


def _components(nodes: Sequence[NodeSpec], members: set[int]) -> dict[int, int]:
    """Connected components (edges taken undirected) of the sub-network on ``members``."""
    root = {i: i for i in members}

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for i in members:
        for edge in nodes[i].parents:
            root[find(edge.node)] = find(i)
    return {i: find(i) for i in members}
