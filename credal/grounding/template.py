"""A compiled grounding with symbolic lifting counts, and its instances.

The structure of a lifted grounding depends only on the *shape* of the evidence classes
(labels, soft or sure, singleton or not); the class sizes only appear as edge counts and
the soft likelihoods only as evidence values. So the compiler produces a ``Template``
whose counts are products of class sizes, and ``Template.instantiate`` turns it into a
concrete ``Grounding`` for any classes of the same shape, without compiling again.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

from credal.grounding.domain import EvidenceClass
from credal.network import CredalNetwork, Evidence, Kind, Parent, Result
from ontology.errors import InternalError


@dataclass(frozen=True)
class Count:
    """A product of class sizes: each factor ``(k, offset)`` stands for |class k| + offset.

    The empty product is 1; ``(k, -1)`` is "the other members of my class".
    """

    factors: tuple[tuple[int, int], ...] = ()

    def __mul__(self, other: Count) -> Count:
        return Count(self.factors + other.factors)

    def value(self, classes: Sequence[EvidenceClass]) -> int:
        return math.prod(classes[k].size + offset for k, offset in self.factors)


ONE = Count()


@dataclass(frozen=True)
class Fixed:
    """A node value known at compile time (⊤, ⊥, absorbed evidence, a type exclusion)."""

    value: bool

    @property
    def interval(self) -> tuple[float, float]:
        return (float(self.value), float(self.value))


TRUE = Fixed(True)
FALSE = Fixed(False)


@dataclass(frozen=True)
class EdgeSpec:
    node: int
    multiplicity: Count = ONE
    fanout: Count = ONE


@dataclass(frozen=True)
class NodeSpec:
    """A network node before counts are known; ``rows`` are (lower, upper) per CPT row."""

    name: str
    kind: Kind
    parents: tuple[EdgeSpec, ...] = ()
    rows: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Grounding:
    """A grounded credal network with its evidence and the node of each place concept.

    ``queries`` maps every place concept to its node index, or to a ``Fixed`` value when
    compilation already decided it (e.g. Environment(x) observed true).
    """

    network: CredalNetwork
    evidence: Evidence
    queries: Mapping[str, int | Fixed]
    classes: tuple[EvidenceClass, ...]

    def intervals(self, result: Result) -> dict[str, tuple[float, float]]:
        """The [lower, upper] of each place concept read from an inference result."""
        return {
            concept: target.interval if isinstance(target, Fixed) else result[target]
            for concept, target in self.queries.items()
        }


@dataclass(frozen=True)
class Template:
    """Compiled nodes (parents first) with symbolic counts, for one shape of classes.

    ``soft`` maps a node index to the class whose likelihood is its soft evidence.
    """

    shape: tuple[tuple[str | None, bool, bool], ...]
    nodes: tuple[NodeSpec, ...]
    queries: Mapping[str, int | Fixed]
    hard: Mapping[int, int]
    soft: Mapping[int, int]

    def instantiate(self, classes: Sequence[EvidenceClass]) -> Grounding:
        """The grounding of these classes, which must have this template's shape.

        Only the nodes whose edges carry class sizes are rebuilt; the others are shared
        with a prototype network that was built (and validated) once.
        """
        classes = tuple(classes)
        if tuple(c.shape for c in classes) != self.shape:
            raise InternalError("evidence classes do not have the shape this template was built "
                                "for")
        prototype = self._prototype
        nodes = list(prototype.nodes)
        for index in self._counted:
            parents = tuple(
                Parent(e.node, e.multiplicity.value(classes), e.fanout.value(classes))
                for e in self.nodes[index].parents
            )
            nodes[index] = replace(nodes[index], parents=parents)
        network = CredalNetwork(nodes=nodes, _by_name=dict(prototype._by_name))
        hard: dict[int | str, int] = {node: value for node, value in self.hard.items()}
        soft: dict[int | str, tuple[float, float]] = {}
        for node, k in self.soft.items():
            likelihood = classes[k].likelihood
            assert likelihood is not None, "the shape says class k is soft"
            soft[node] = likelihood
        return Grounding(network, Evidence(hard, soft), self.queries, classes)

    @cached_property
    def _counted(self) -> tuple[int, ...]:
        """Nodes with an edge whose count depends on class sizes."""
        return tuple(
            i
            for i, spec in enumerate(self.nodes)
            if any(e.multiplicity != ONE or e.fanout != ONE for e in spec.parents)
        )

    @cached_property
    def _prototype(self) -> CredalNetwork:
        """The network with every count 1 (a valid network of the same structure)."""
        network = CredalNetwork()
        for spec in self.nodes:
            parents = [e.node for e in spec.parents]
            if spec.kind is Kind.CPT:
                network.add_cpt(spec.name, parents, *zip(*spec.rows, strict=True))
            else:
                network.add_gate(spec.name, spec.kind, parents)
        return network
