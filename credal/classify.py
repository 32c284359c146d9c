"""Classify a place from the objects seen in it: interval probabilities per place concept.

``classify`` grounds the ontology over the place and its objects, runs an engine and
reads the bounds of every place concept. A ``Classifier`` per (ontology, options) keeps
a compiled template and L2U engine per evidence shape and the results of recent calls;
``classify_concepts`` asks about any concept expressions through a cached extension of
the ontology. Why: docs/design.md §2.8-2.9.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache

from credal.grounding import (
    EvidenceClass,
    Grounder,
    GroundingCost,
    GroundingError,
    GroundingOptions,
    Objects,
    UnknownObjectError,
)
from credal.inference import L2U, Exact, InferenceError
from credal.network import CredalNetwork
from ontology.model import Ontology
from ontology.syntax import And, Concept, ConceptDeclaration, ConceptName, Definition

ENGINES = ("l2u", "exact")
"""``l2u`` runs on the lifted grounding, so its cost does not grow with the number of
objects of a class; ``exact`` needs the plain grounding and only fits small networks."""

__all__ = [
    "ENGINES",
    "Classification",
    "Classifier",
    "GroundingError",
    "GroundingOptions",
    "UnknownObjectError",
    "classification_cost",
    "classify",
    "classify_concepts",
    "with_query_concepts",
]


@dataclass(frozen=True)
class Classification:
    """Bounds of P(C(x) | detected objects) for every place concept C, and how they were
    obtained (``converged``/``sweeps``/``change`` describe L2U's loop; exact is exact)."""

    intervals: dict[str, tuple[float, float]]
    engine: str
    converged: bool
    sweeps: int
    change: float

    def to_json(self) -> dict[str, dict[str, float]]:
        """``{"Office": {"lower": L, "upper": U}, ...}``."""
        return {c: {"lower": lo, "upper": hi} for c, (lo, hi) in self.intervals.items()}


class Classifier:
    """Classification of places for one ontology under one set of grounding options."""

    def __init__(
        self,
        ontology: Ontology,
        options: GroundingOptions | None = None,
        remembered: int = 256,
    ) -> None:
        self.grounder = Grounder(ontology, options)
        self._remembered = remembered
        self._lock = threading.Lock()  # the service classifies from several threads
        self._recent: OrderedDict[tuple[str, tuple[EvidenceClass, ...]], Classification] = (
            OrderedDict()
        )
        self._engines: dict[tuple[object, ...], L2U] = {}  # per shape of the classes

    def classify(self, objects: Objects, engine: str = "l2u") -> Classification:
        if engine not in ENGINES:
            raise InferenceError(
                f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
        classes = self.grounder.classes(objects, lift=engine == "l2u")
        key = (engine, classes)
        with self._lock:
            result = self._recent.get(key)
            if result is not None:
                self._recent.move_to_end(key)
        if result is None:
            result = self._compute(classes, engine)
            with self._lock:
                self._recent[key] = result
                while len(self._recent) > self._remembered:
                    self._recent.popitem(last=False)
        return replace(result, intervals=dict(result.intervals))

    def _compute(self, classes: tuple[EvidenceClass, ...], engine: str) -> Classification:
        grounding = self.grounder.template(classes).instantiate(classes)
        if engine == "l2u":
            runner: L2U | Exact = self._l2u(classes, grounding.network)
        else:
            runner = Exact(grounding.network)
        result = runner.query(grounding.evidence)
        return Classification(
            intervals=grounding.intervals(result),
            engine=result.engine,
            converged=result.converged,
            sweeps=result.sweeps,
            change=float(result.change),
        )

    def _l2u(self, classes: tuple[EvidenceClass, ...], network: CredalNetwork) -> L2U:
        """L2U for a grounding: the engine compiled for its shape, with its edge counts."""
        shape = tuple(c.shape for c in classes)
        with self._lock:
            compiled = self._engines.get(shape)
        if compiled is None:
            compiled = L2U(network)
            with self._lock:
                self._engines.setdefault(shape, compiled)
            return compiled
        return compiled.with_counts(network)


@lru_cache(maxsize=8)
def classifier(ontology: Ontology, options: GroundingOptions | None = None) -> Classifier:
    """The shared ``Classifier`` of an ontology (ontologies compare by meaning)."""
    return Classifier(ontology, options)


def classify(
    ontology: Ontology,
    objects: Objects,
    options: GroundingOptions | None = None,
    engine: str = "l2u",
) -> Classification:
    """Interval probabilities of the place concepts for a place holding ``objects``.

    ``objects`` is counts per label (``{"Chair": 3, "Table": 1}``, sure detections) or one
    ``ObjectEvidence`` per detection (soft ones carry a likelihood ratio). An unknown label
    raises ``UnknownObjectError`` listing the known ones.
    """
    return classifier(ontology, options or GroundingOptions()).classify(objects, engine)


def with_query_concepts(
    ontology: Ontology, concepts: Mapping[str, Concept], root: str = GroundingOptions.place_root
) -> tuple[Ontology, dict[str, str]]:
    """The ontology plus ``Q ≡ root ⊓ concept`` for each concept, under fresh names Q, and
    the fresh name of each key.

    Classification reports the concepts under the place root only; a fresh definition under
    it makes any expression one of them, and since root(x) is observed true,
    P(Q(x) | e) = P(concept(x) | e) exactly. The extension is cached per (ontology,
    concepts), so asking again reuses the same ``Ontology`` and hence its compiled
    ``Classifier``. ``OntologyError`` if a concept uses names the ontology lacks.
    """
    extended, names = _extended(ontology, tuple(concepts.items()), root)
    return extended, dict(names)


@lru_cache(maxsize=64)
def _extended(
    ontology: Ontology, concepts: tuple[tuple[str, Concept], ...], root: str
) -> tuple[Ontology, dict[str, str]]:
    taken = set(ontology.concepts)
    names: dict[str, str] = {}
    axioms = []
    for key, concept in concepts:
        name = f"Query_{key}"
        while name in taken:
            name += "_"
        taken.add(name)
        names[key] = name
        axioms += [ConceptDeclaration((name,)), Definition(name, And((ConceptName(root),
                                                                       concept)))]
    return Ontology.of((*ontology.axioms, *axioms), ontology.iri), names


def classify_concepts(
    ontology: Ontology,
    objects: Objects,
    concepts: Mapping[str, Concept],
    options: GroundingOptions | None = None,
    engine: str = "l2u",
) -> Classification:
    """Bounds of P(concept(x) | objects) for each named concept expression, keyed by the
    given names. A plain place concept name is read off the ontology's own classification;
    any other expression goes through ``with_query_concepts``."""
    options = options or GroundingOptions()
    extended, read = _asking(ontology, concepts, options)
    result = classify(extended, objects, options, engine)
    return replace(result, intervals={key: result.intervals[read[key]] for key in concepts})


def _asking(ontology: Ontology, concepts: Mapping[str, Concept], options: GroundingOptions
            ) -> tuple[Ontology, dict[str, str]]:
    """The ontology whose place concepts answer ``concepts``, and the place concept that
    answers each key."""
    places = set(ontology.concepts_under(options.place_root))
    direct = {key: c.name for key, c in concepts.items()
              if isinstance(c, ConceptName) and c.name in places}
    queried = {key: c for key, c in concepts.items() if key not in direct}
    extended, fresh = (with_query_concepts(ontology, queried, options.place_root)
                       if queried else (ontology, {}))
    return extended, direct | fresh


def classification_cost(
    ontology: Ontology,
    objects: Objects,
    concepts: Mapping[str, Concept] | None = None,
    options: GroundingOptions | None = None,
    engine: str = "l2u",
) -> GroundingCost:
    """Bounds of what ``classify`` (``classify_concepts`` when ``concepts`` are given)
    compiles for ``objects`` (``credal.grounding.cost``), known before compiling anything;
    checks the labels as classification does."""
    options = options or GroundingOptions()
    target = _asking(ontology, concepts, options)[0] if concepts else ontology
    grounder = classifier(target, options).grounder
    return grounder.cost(grounder.classes(objects, lift=engine == "l2u"))
