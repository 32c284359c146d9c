"""Query concepts grounded over a compiled place: only their own nodes are new.

A query asks for P(C(x) | e) about a concept expression C that no definition names.
Compiling the ontology anew with C as one more place concept would build again every
node the place concepts and the evidence already need. A ``QueryBase`` keeps instead
the compiler's state after them (per shape of the evidence classes) and the network of
the nodes they need; a query forks that state and asks it for C(x) alone, which adds
only the (expression, individual) pairs C reaches that are not memoised yet.

The added nodes are barren: no evidence is on them (every observed pair was compiled
with the base) and no base node is their child. So L2U's fixed point of the extended
network is the base network's on the base nodes, and the added nodes follow from it in
one forward pass: each base node they read stands in as a root whose interval is its
belief, which is the π message it sends a child whose λ is 1. Why: docs/design.md §2.12.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from credal.grounding.compiler import Shape, Value, compile_place, needed_nodes, renumbered
from credal.grounding.domain import EvidenceClass
from credal.grounding.options import Vocabulary
from credal.grounding.template import Fixed, NodeSpec, Template
from credal.network import CredalNetwork, Kind, Parent, ancestors
from ontology.errors import InternalError
from ontology.syntax import Concept

Beliefs = Callable[[int], tuple[float, float]]
"""The bounds of a base node (an index into ``QueryBase.template``) given the evidence."""


@dataclass(frozen=True)
class Extension:
    """What one query concept adds to a base: ``boundary`` lists the base nodes the new
    nodes read; the new ``nodes`` (parents first) number their parents in one sequence,
    the boundary first, then the new nodes; ``target`` is the query's node in that
    sequence, or its value when compilation decided it."""

    boundary: tuple[int, ...]
    nodes: tuple[NodeSpec, ...]
    target: int | Fixed

    def network(self, beliefs: Beliefs, classes: tuple[EvidenceClass, ...]) -> CredalNetwork:
        """The boundary as roots at their beliefs and the new nodes with the counts of
        ``classes``: its prior bounds are the new nodes' bounds given the evidence."""
        network = CredalNetwork()
        for node in self.boundary:
            lower, upper = beliefs(node)
            lower = min(max(lower, 0.0), 1.0)
            network.add_cpt(f"base {node}", (), (lower,), (max(min(upper, 1.0), lower),))
        for spec in self.nodes:
            parents = [Parent(e.node, e.multiplicity.value(classes), e.fanout.value(classes))
                       for e in spec.parents]
            if spec.kind is Kind.CPT:
                network.add_cpt(spec.name, parents, *zip(*spec.rows, strict=True))
            else:
                network.add_gate(spec.name, spec.kind, parents)
        return network


class QueryBase:
    """The grounding of a place over evidence classes of one shape, ready to extend.

    ``template`` holds every node the place concepts and the evidence need (ancestors of
    either; unlike ``Grounder.template`` it keeps parts not connected to a place
    concept, which a query may connect to), numbered parents-first."""

    def __init__(self, vocabulary: Vocabulary, shape: Shape) -> None:
        self._compiler, queries = compile_place(vocabulary, shape)
        compiler = self._compiler
        kept = sorted(needed_nodes(compiler.nodes, queries, compiler.hard, compiler.soft))
        self.template: Template = renumbered(shape, compiler.nodes, kept, queries,
                                             compiler.hard, compiler.soft)
        self._index = {old: new for new, old in enumerate(kept)}

    def extend(self, concept: Concept) -> Extension:
        """The nodes ``concept`` at the place adds (``GroundingError`` as the compiler
        raises it)."""
        compiler = self._compiler.fork()
        value: Value = compiler.value(concept, compiler.place)
        if isinstance(value, Fixed):
            return Extension((), (), value)
        index = self._index
        if value in index:
            return Extension((index[value],), (), 0)
        nodes = compiler.nodes
        added = sorted(ancestors(
            [value], lambda i: (e.node for e in nodes[i].parents if e.node not in index)))
        if any(i in compiler.hard or i in compiler.soft for i in added):
            raise InternalError("a query concept's new node is observed: every observed "
                                "pair should have been compiled with the place")
        read = sorted({e.node for i in added for e in nodes[i].parents if e.node in index})
        local = {old: j for j, old in enumerate((*read, *added))}
        specs = tuple(
            NodeSpec(nodes[i].name, nodes[i].kind,
                     tuple(replace(e, node=local[e.node]) for e in nodes[i].parents),
                     nodes[i].rows)
            for i in added
        )
        return Extension(tuple(index[i] for i in read), specs, local[value])
