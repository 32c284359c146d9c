"""Classify a place from the objects seen in it: interval probabilities per place concept.

``classify`` grounds the ontology over the place and its objects, runs an engine and
reads the bounds of every place concept. A ``Classifier`` per (ontology, options) keeps
a compiled template and L2U engine per evidence shape and the results of recent calls;
the exact engine runs on the plain grounding (one individual per object) and keeps the
parts it solves for later calls. ``classify_concepts`` asks about any concept
expressions: L2U grounds each over the place's compiled grounding, only its own nodes
new (``credal.grounding.extension``); the exact engine through a cached extension of the
ontology. Why: docs/design.md §2.8-2.10, §2.12.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Generic, TypeVar

from credal.grounding import (
    EvidenceClass,
    Grounder,
    GroundingCost,
    GroundingError,
    GroundingOptions,
    Objects,
    UnknownObjectError,
)
from credal.grounding.domain import unlifted
from credal.grounding.extension import Extension
from credal.grounding.options import place_root_of
from credal.grounding.template import Fixed, Grounding
from credal.inference import L2U, InferenceError, OutOfTime
from credal.inference.elimination import Bracket, Elimination
from credal.inference.elimination.budget import now
from credal.network import CredalNetwork, Result
from ontology.model import Ontology
from ontology.syntax import And, Concept, ConceptDeclaration, ConceptName, Definition

ENGINES = ("l2u", "exact", "auto")
"""``l2u`` runs on the lifted grounding, so its cost does not grow with the number of
objects of a class. ``exact`` gives the exact bounds over the credal set
(``credal.inference.elimination``, on the plain grounding) where they are found within
its time, and an inner bracket from a search over vertices, next to L2U's interval,
where they are not. ``auto`` gives exact bounds where they are found within
``AUTO_SECONDS`` and L2U's elsewhere."""
EXACT_SECONDS = 10.0
"""The time (CPU seconds of the calling thread, ``elimination.budget``) the exact
engine has for all place concepts of one classification, inner brackets included."""
AUTO_SECONDS = 1.0
"""The time ``auto`` gives the exact engine before it takes L2U's intervals."""
EXACT_SHARE = 0.7
"""The share of the exact engine's time spent on exact bounds; an inner bracket's search
has the rest."""
SOLVED_KEPT = 100_000
"""At most this many solved parts of exact problems are kept for later calls."""
EXTENSIONS_KEPT = 4096
"""Query concepts' extensions kept per classifier (each a few dozen nodes)."""
SEARCH = "search"
"""The source of an inner bracket: a search over vertices, after exact ran out of time."""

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
    obtained (``converged``/``sweeps``/``change`` describe L2U's loop; exact is exact).

    ``engine`` is the engine asked for; ``sources`` says, per concept, which engine
    produced its interval: "l2u", "exact", or ``SEARCH`` (an inner bracket: the exact
    engine ran out of time, and the exact interval contains this one). ``l2u`` holds
    L2U's interval of every concept whose interval is a bracket, to show beside it.
    """

    intervals: dict[str, tuple[float, float]]
    engine: str
    converged: bool
    sweeps: int
    change: float
    sources: dict[str, str] = field(default_factory=dict)
    l2u: dict[str, tuple[float, float]] = field(default_factory=dict)

    def to_json(self) -> dict[str, dict[str, object]]:
        """``{"Office": {"lower": L, "upper": U}, ...}``; from an engine other than l2u
        each entry also names its ``engine``, and a bracket gives its ``width``, L2U's
        interval and a ``note``."""
        out: dict[str, dict[str, object]] = {}
        for concept, (lower, upper) in self.intervals.items():
            entry: dict[str, object] = {"lower": lower, "upper": upper}
            if self.engine != "l2u":
                entry["engine"] = self.sources[concept]
            if concept in self.l2u:
                low, high = self.l2u[concept]
                entry |= {"width": upper - lower, "l2u": {"lower": low, "upper": high},
                          "note": "exact ran out of time: an inner bracket"}
            out[concept] = entry
        return out


K = TypeVar("K")
V = TypeVar("V")


class _Recent(Generic[K, V]):
    """The ``size`` most recently used values by key, shared by threads: a missing value
    is computed outside the lock (two threads may both compute it; they get equal
    values), so one slow computation does not hold up the others' hits."""

    def __init__(self, size: int, lock: threading.Lock) -> None:
        self._size = size
        self._lock = lock
        self._items: OrderedDict[K, V] = OrderedDict()

    def get(self, key: K, compute: Callable[[], V]) -> V:
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
                return value
        value = compute()
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value


class Classifier:
    """Classification of places for one ontology under one set of grounding options."""

    def __init__(
        self,
        ontology: Ontology,
        options: GroundingOptions | None = None,
        remembered: int = 256,
    ) -> None:
        self.grounder = Grounder(ontology, options)
        self._lock = threading.Lock()  # the service classifies from several threads
        self._recent: _Recent[
            tuple[str, float | None, tuple[EvidenceClass, ...]], Classification
        ] = _Recent(remembered, self._lock)
        self._engines: dict[tuple[object, ...], L2U] = {}  # per shape of the classes
        self._solved: dict[tuple[object, ...], tuple[float, float]] = {}  # exact parts
        self._base_results: _Recent[tuple[EvidenceClass, ...], Result] = _Recent(
            remembered, self._lock)
        self._extensions: _Recent[tuple[object, ...], Extension] = _Recent(
            EXTENSIONS_KEPT, self._lock)

    def classify(
        self, objects: Objects, engine: str = "l2u", seconds: float | None = None
    ) -> Classification:
        """``seconds``: the exact engine's time (default ``EXACT_SECONDS``, or
        ``AUTO_SECONDS`` for auto)."""
        if engine not in ENGINES:
            raise InferenceError(
                f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
        classes = self.grounder.classes(objects)
        result = self._recent.get((engine, seconds, classes),
                                  lambda: self._compute(classes, engine, seconds))
        return replace(result, intervals=dict(result.intervals), sources=dict(result.sources),
                       l2u=dict(result.l2u))

    def _compute(
        self, classes: tuple[EvidenceClass, ...], engine: str, seconds: float | None
    ) -> Classification:
        loopy = self._loopy(classes)
        if engine == "l2u":
            return loopy
        if seconds is None:
            seconds = AUTO_SECONDS if engine == "auto" else EXACT_SECONDS
        exact = self._exact(classes, seconds, search=engine == "exact")
        intervals = dict(loopy.intervals)
        sources = dict.fromkeys(intervals, "l2u")
        for concept, bracket in exact.items():
            if bracket.exact or engine == "exact":
                intervals[concept] = (bracket.lower, bracket.upper)
                sources[concept] = "exact" if bracket.exact else SEARCH
        return Classification(
            intervals=intervals,
            engine=engine,
            converged=loopy.converged,
            sweeps=loopy.sweeps,
            change=loopy.change,
            sources=sources,
            l2u={c: loopy.intervals[c] for c, s in sources.items() if s == SEARCH},
        )

    def _loopy(self, classes: tuple[EvidenceClass, ...]) -> Classification:
        grounding = self.grounder.template(classes).instantiate(classes)
        result = self._l2u(classes, grounding.network).query(grounding.evidence)
        intervals = grounding.intervals(result)
        return Classification(
            intervals=intervals,
            engine=result.engine,
            converged=result.converged,
            sweeps=result.sweeps,
            change=float(result.change),
            sources=dict.fromkeys(intervals, "l2u"),
        )

    def _exact(
        self, classes: tuple[EvidenceClass, ...], seconds: float, search: bool
    ) -> dict[str, Bracket]:
        """Bounds of every place concept on the plain grounding within ``seconds`` for
        all: exact where found in ``EXACT_SHARE`` of the time, and (``search``) an
        inner bracket from the rest of the time where not."""
        plain = unlifted(classes)
        grounding: Grounding = self.grounder.template(plain).instantiate(plain)
        if len(self._solved) > SOLVED_KEPT:
            self._solved.clear()
        engine = Elimination(grounding.network, solved=self._solved)
        start = now()
        out: dict[str, Bracket] = {}
        late = []
        for concept, target in grounding.queries.items():
            if isinstance(target, Fixed):
                out[concept] = Bracket(*target.interval, exact=True)
                continue
            try:
                bounds = engine.bounds(grounding.evidence, target,
                                       start + EXACT_SHARE * seconds)
            except OutOfTime:
                late.append((concept, target))
                continue
            out[concept] = Bracket(*bounds, exact=True)
        for k, (concept, target) in enumerate(late if search else ()):
            left = start + seconds - now()
            try:
                out[concept] = engine.inner(grounding.evidence, target,
                                            max(left, 0.0) / (len(late) - k))
            except InferenceError:
                continue  # too wide even for one vertex: L2U's interval is all there is
        return out

    def concepts(self, objects: Objects, concepts: Mapping[str, Concept]) -> Classification:
        """L2U's bounds of P(concept(x) | objects) for each named concept expression: a
        place concept name read off ``classify``, any other expression grounded over the
        place's compiled grounding (``credal.grounding.extension``), only its own nodes
        new and inferred in one forward pass from the place's fixed point."""
        classes = self.grounder.classes(objects)
        vocabulary = self.grounder.vocabulary
        direct = _place_names(concepts, vocabulary.place_concepts)
        runs: list[Classification] = []
        intervals: dict[str, tuple[float, float]] = {}
        if direct:
            run = self.classify(objects)
            intervals |= {key: run.intervals[name] for key, name in direct.items()}
            runs.append(run)
        queried = {key: c for key, c in concepts.items() if key not in direct}
        if queried:
            result = self._base_result(classes)
            root = ConceptName(vocabulary.place_root)
            for key, concept in queried.items():
                extension = self._extension(classes, And((root, concept)))
                if isinstance(extension.target, Fixed):
                    intervals[key] = extension.target.interval
                    continue
                network = extension.network(result.__getitem__, classes)
                intervals[key] = L2U(network).query()[extension.target]
            runs.append(Classification({}, "l2u", result.converged, result.sweeps,
                                       float(result.change)))
        return Classification(
            intervals={key: intervals[key] for key in concepts},
            engine="l2u",
            converged=all(run.converged for run in runs),
            sweeps=max((run.sweeps for run in runs), default=0),
            change=max((run.change for run in runs), default=0.0),
            sources=dict.fromkeys(concepts, "l2u"),
        )

    def _base_result(self, classes: tuple[EvidenceClass, ...]) -> Result:
        """L2U's bounds of every node of the place's query base for these classes (kept
        for the most recent classes: a region is asked about again and again)."""
        def compute() -> Result:
            grounding = self.grounder.query_base(classes).template.instantiate(classes)
            return self._l2u(classes, grounding.network, "query base").query(
                grounding.evidence)

        return self._base_results.get(classes, compute)

    def _extension(self, classes: tuple[EvidenceClass, ...], concept: Concept) -> Extension:
        """What ``concept`` adds to the query base of this shape (kept for recent ones)."""
        return self._extensions.get((tuple(c.shape for c in classes), concept),
                                    lambda: self.grounder.extension(classes, concept))

    def _l2u(self, classes: tuple[EvidenceClass, ...], network: CredalNetwork,
             kind: str = "template") -> L2U:
        """L2U for a grounding of one ``kind`` (a template, a query base): the engine
        compiled for its shape, with its edge counts."""
        shape = (kind, tuple(c.shape for c in classes))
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
    seconds: float | None = None,
) -> Classification:
    """Interval probabilities of the place concepts for a place holding ``objects``.

    ``objects`` is counts per label (``{"Chair": 3, "Table": 1}``, sure detections) or one
    ``ObjectEvidence`` per detection (soft ones carry a likelihood ratio). An unknown label
    raises ``UnknownObjectError`` listing the known ones. ``engine`` is one of
    ``ENGINES``; ``seconds`` the exact engine's time (``Classifier.classify``).
    """
    return classifier(ontology, options or GroundingOptions()).classify(
        objects, engine, seconds
    )


def with_query_concepts(
    ontology: Ontology, concepts: Mapping[str, Concept], root: str | None = None
) -> tuple[Ontology, dict[str, str]]:
    """The ontology plus ``Q ≡ root ⊓ concept`` for each concept, under fresh names Q, and
    the fresh name of each key.

    Classification reports the concepts under the place root only; a fresh definition under
    it makes any expression one of them, and since root(x) is observed true,
    P(Q(x) | e) = P(concept(x) | e) exactly. The extension is cached per (ontology,
    concepts), so asking again reuses the same ``Ontology`` and hence its compiled
    ``Classifier``. ``root`` defaults to the ontology's place root. ``OntologyError`` if
    a concept uses names the ontology lacks.
    """
    root = root or place_root_of(ontology, GroundingOptions())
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
    any other expression is grounded over the place's compiled grounding
    (``Classifier.concepts``) for L2U, through ``with_query_concepts`` for the others."""
    options = options or GroundingOptions()
    if engine == "l2u":
        return classifier(ontology, options).concepts(objects, concepts)
    extended, read = _asking(ontology, concepts, options)
    result = classify(extended, objects, options, engine)
    return replace(result, intervals={key: result.intervals[read[key]] for key in concepts})


def _asking(ontology: Ontology, concepts: Mapping[str, Concept], options: GroundingOptions
            ) -> tuple[Ontology, dict[str, str]]:
    """The ontology whose place concepts answer ``concepts``, and the place concept that
    answers each key."""
    root = place_root_of(ontology, options)
    direct = _place_names(concepts, ontology.concepts_under(root))
    queried = {key: c for key, c in concepts.items() if key not in direct}
    extended, fresh = (with_query_concepts(ontology, queried, root)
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
    grounder = classifier(ontology, options).grounder
    vocabulary = grounder.vocabulary
    concepts = concepts or {}
    direct = _place_names(concepts, vocabulary.place_concepts)
    root = ConceptName(vocabulary.place_root)
    queries = [And((root, c)) for key, c in concepts.items() if key not in direct]
    return grounder.cost(grounder.classes(objects, lift=engine == "l2u"), queries)


def _place_names(concepts: Mapping[str, Concept], places: Collection[str]) -> dict[str, str]:
    """The keys of ``concepts`` that are plain place concept names, with the names: the
    classification answers them as they are."""
    return {key: c.name for key, c in concepts.items()
            if isinstance(c, ConceptName) and c.name in places}
