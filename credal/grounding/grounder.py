"""Ground an ontology for a place and its objects, compiling each evidence shape once."""

from __future__ import annotations

from collections.abc import Sequence

from credal.grounding.compiler import compile_template
from credal.grounding.cost import GroundingBound, GroundingCost
from credal.grounding.domain import EvidenceClass, Objects, evidence_classes
from credal.grounding.errors import GroundingError
from credal.grounding.extension import Extension, QueryBase
from credal.grounding.options import GroundingOptions, Vocabulary
from credal.grounding.template import Grounding, Template
from ontology.model import Ontology
from ontology.syntax import Concept

BASES_KEPT = 256
"""Query bases kept per grounder: each holds a compiler's whole state, and a client can
ask about as many shapes of evidence as it likes (``objects`` queries)."""


class Grounder:
    """Groundings of one ontology under one set of options.

    Compiling walks the ontology; instantiating only writes counts and likelihoods into
    a compiled template. Templates are kept per (shape of the evidence classes, lift,
    simplify), so a stream of places with the same kinds of objects compiles once.
    """

    def __init__(self, ontology: Ontology, options: GroundingOptions | None = None) -> None:
        self.vocabulary = Vocabulary.resolve(ontology, options or GroundingOptions())
        self._templates: dict[tuple[object, ...], Template] = {}
        self._bounds: dict[tuple[object, ...], GroundingBound] = {}
        self._bases: dict[tuple[object, ...], QueryBase] = {}

    @property
    def ontology(self) -> Ontology:
        return self.vocabulary.ontology

    @property
    def options(self) -> GroundingOptions:
        return self.vocabulary.options

    def classes(self, objects: Objects, *, lift: bool = True) -> tuple[EvidenceClass, ...]:
        """The evidence classes of ``objects`` (checked against the label set)."""
        return evidence_classes(
            objects, self.vocabulary.labels, self.options.anonymous_objects, lift
        )

    def cost(self, classes: tuple[EvidenceClass, ...], queries: Sequence[Concept] = ()
             ) -> GroundingCost:
        """Bounds of what compiling the template for classes of this shape costs
        (``credal.grounding.cost``), with ``queries`` compiled at the place too
        (``extension``), without compiling anything."""
        shape = tuple(c.shape for c in classes)
        bound = self._bounds.get(shape)
        if bound is None:
            bound = self._bounds.setdefault(shape, GroundingBound(self.vocabulary, shape))
        return bound.with_queries(queries) if queries else bound.cost

    def query_base(self, classes: tuple[EvidenceClass, ...]) -> QueryBase:
        """The place's grounding for classes of this shape, for query concepts to extend
        (compiled on first use; ``GroundingError`` when too deep, as ``template``)."""
        shape = tuple(c.shape for c in classes)
        base = self._bases.get(shape)
        if base is None:
            self._refuse_too_deep(self.cost(classes))
            base = self._bases.setdefault(shape, QueryBase(self.vocabulary, shape))
            if len(self._bases) > BASES_KEPT:  # the oldest first: requests choose shapes
                self._bases.pop(next(iter(self._bases)), None)
        return base

    def extension(self, classes: tuple[EvidenceClass, ...], concept: Concept) -> Extension:
        """The nodes ``concept`` at the place adds to ``query_base(classes)``;
        ``GroundingError`` when the compiler could not follow it."""
        base = self.query_base(classes)
        self._refuse_too_deep(self.cost(classes, (concept,)))
        return base.extend(concept)

    @staticmethod
    def _refuse_too_deep(cost: GroundingCost) -> None:
        too_deep = cost.too_deep()
        if too_deep is not None:
            raise GroundingError(too_deep)

    def template(
        self, classes: tuple[EvidenceClass, ...], *, simplify: bool = True
    ) -> Template:
        """The compiled template for classes of this shape (compiled on first use).

        ``GroundingError`` when the definitions nest deeper than the compiler can follow."""
        shape = tuple(c.shape for c in classes)
        key = (shape, simplify)
        if key not in self._templates:
            self._refuse_too_deep(self.cost(classes))
            self._templates[key] = compile_template(self.vocabulary, shape, simplify)
        return self._templates[key]

    def ground(self, objects: Objects, *, lift: bool = True, simplify: bool = True) -> Grounding:
        """See ``ground``."""
        classes = self.classes(objects, lift=lift)
        return self.template(classes, simplify=simplify).instantiate(classes)


def ground(
    ontology: Ontology,
    objects: Objects,
    options: GroundingOptions | None = None,
    *,
    lift: bool = True,
    simplify: bool = True,
) -> Grounding:
    """The credal network of place x holding ``objects``, with its evidence and queries.

    ``lift=False`` gives every object its own nodes (the plain network, for the exact
    engine and for checking the lifted one); ``simplify=False`` keeps constants and
    observed nodes as nodes, as docs/design.md §2.2 writes the grounding.
    """
    return Grounder(ontology, options).ground(objects, lift=lift, simplify=simplify)
