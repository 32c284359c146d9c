"""Ground an ontology for a place and its objects, compiling each evidence shape once."""

from __future__ import annotations

from credal.grounding.compiler import compile_template
from credal.grounding.cost import GroundingCost, grounding_cost
from credal.grounding.domain import EvidenceClass, Objects, evidence_classes
from credal.grounding.errors import GroundingError
from credal.grounding.options import GroundingOptions, Vocabulary
from credal.grounding.template import Grounding, Template
from ontology.model import Ontology


class Grounder:
    """Groundings of one ontology under one set of options.

    Compiling walks the ontology; instantiating only writes counts and likelihoods into
    a compiled template. Templates are kept per (shape of the evidence classes, lift,
    simplify), so a stream of places with the same kinds of objects compiles once.
    """

    def __init__(self, ontology: Ontology, options: GroundingOptions | None = None) -> None:
        self.vocabulary = Vocabulary.resolve(ontology, options or GroundingOptions())
        self._templates: dict[tuple[object, ...], Template] = {}
        self._costs: dict[tuple[object, ...], GroundingCost] = {}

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

    def cost(self, classes: tuple[EvidenceClass, ...]) -> GroundingCost:
        """Bounds of what compiling the template for classes of this shape costs
        (``credal.grounding.cost``), without compiling it."""
        shape = tuple(c.shape for c in classes)
        if shape not in self._costs:
            self._costs[shape] = grounding_cost(self.vocabulary, shape)
        return self._costs[shape]

    def template(
        self, classes: tuple[EvidenceClass, ...], *, simplify: bool = True
    ) -> Template:
        """The compiled template for classes of this shape (compiled on first use).

        ``GroundingError`` when the definitions nest deeper than the compiler can follow."""
        shape = tuple(c.shape for c in classes)
        key = (shape, simplify)
        if key not in self._templates:
            too_deep = self.cost(classes).too_deep()
            if too_deep is not None:
                raise GroundingError(too_deep)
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
