"""Credal classification of object evidence under a given ontology version.

``credal.classify`` already keeps compiled groundings and recent results per ontology,
and grounds arbitrary concept expressions over them (``classify_concepts``); this layer
adds what the service needs on top: the ontology of a version (observations replay with
the version they were accepted under), refusals as 400s, and a lock (the credal
classifier's caches are not safe to mutate from several threads). The lock costs no
concurrency: what it guards is Python holding the interpreter lock (grounding a query's
own nodes; the compiled inference under it takes microseconds).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

from api.service.errors import BadRequest
from api.service.knowledge import KnowledgeBase
from api.service.limits import Limits
from credal.classify import (
    Classification,
    GroundingError,
    classification_cost,
    classify,
    classify_concepts,
)
from credal.grounding import GroundingCost
from credal.labels import label_intervals
from credal.objects import ObjectEvidence
from ontology.errors import OntologyError
from ontology.model import Ontology
from ontology.syntax import Concept

Evidence = Mapping[str, int] | Sequence[ObjectEvidence]
EvidenceKey = tuple[tuple[str, object], ...]

COSTS_KEPT = 4096
"""Grounding costs of object sets kept for ``Classifier.check_budget``: a robot reports
the same object sets again and again (the sample tour 29 sets in 67 stops), and the
bound of a set costs 0.1-0.3 ms of CPU each time it is computed."""


def evidence_key(objects: Evidence) -> EvidenceKey:
    """A hashable form of ``objects`` that is equal exactly when the grounding is: counts
    by label, or the detections as (label, likelihood) in a canonical order."""
    if isinstance(objects, Mapping):
        return tuple(sorted((str(k), int(v)) for k, v in objects.items()))
    return tuple(sorted(((d.label, d.likelihood) for d in objects), key=repr))


def counts_of(objects: Evidence) -> dict[str, int]:
    """Counts per label, whichever form the evidence came in."""
    if isinstance(objects, Mapping):
        return {str(k): int(v) for k, v in objects.items()}
    counts: dict[str, int] = {}
    for detection in objects:
        counts[detection.label] = counts.get(detection.label, 0) + 1
    return counts


class Classifier:
    def __init__(self, knowledge: KnowledgeBase, limits: Limits) -> None:
        self._knowledge = knowledge
        self._limits = limits
        self._lock = threading.Lock()
        #: (ontology version, ``evidence_key``) -> the grounding cost of classifying it.
        self._costs: dict[tuple[int, EvidenceKey], GroundingCost] = {}

    def _ontology(self, version: int | None) -> Ontology:
        if version is None:
            return self._knowledge.current.ontology
        return self._knowledge.ontology_of_version(version)

    def classify(self, objects: Evidence, ontology_version: int | None = None) -> Classification:
        """Intervals of the place concepts; bad labels raise ``BadRequest`` naming them,
        and so do objects over the grounding budget (before any grounding)."""
        ontology = self._ontology(ontology_version)
        with self._locked():
            self._check_budget(ontology, objects, "this classification")
            return classify(ontology, objects)

    def concept_interval(self, objects: Evidence, concept: Concept,
                         ontology_version: int | None = None
                         ) -> tuple[tuple[float, float], Classification]:
        """Bounds of P(concept(x) | objects) for any concept expression, and the run;
        ``BadRequest`` over the grounding budget, before any grounding."""
        ontology = self._ontology(ontology_version)
        asked = {"query": concept}
        try:
            with self._locked():
                self._check_budget(ontology, objects, "this query", asked)
                result = classify_concepts(ontology, objects, asked)
        except OntologyError as error:
            raise BadRequest(f"bad concept: {error}") from error
        return result.intervals["query"], result

    def label_intervals(self, objects: Evidence, ontology_version: int | None = None
                        ) -> Classification:
        """Intervals of the map labels (``credal.labels``: exclusive, Room meaning a room
        of no other kind)."""
        ontology = self._ontology(ontology_version)
        with self._locked():
            return label_intervals(ontology, objects)

    def check_budget(self, objects: Evidence, what: str) -> None:
        """``BadRequest`` if classifying ``objects`` under the current ontology (as a map
        does for a region holding them) is over the grounding budget; ``what`` names them
        in the message. The cost of an object set is kept per ontology version (a check
        of a set seen before is a look-up); unknown labels are refused every time."""
        current = self._knowledge.current
        key = (current.version, evidence_key(objects))
        with self._locked():
            cost = self._costs.get(key)
            if cost is None:
                cost = classification_cost(current.ontology, objects)
                if len(self._costs) >= COSTS_KEPT:
                    self._costs.clear()
                self._costs[key] = cost
        self._refuse_over_budget(cost, what)

    def _check_budget(self, ontology: Ontology, objects: Evidence, what: str,
                      asked: Mapping[str, Concept] | None = None) -> None:
        self._refuse_over_budget(classification_cost(ontology, objects, asked), what)

    def _refuse_over_budget(self, cost: GroundingCost, what: str) -> None:
        refusal = self._limits.grounding_refusal(cost, what)
        if refusal is not None:
            raise BadRequest(refusal)

    @contextmanager
    def _locked(self) -> Iterator[None]:
        """One classification at a time; a grounding problem is the request's (400)."""
        with self._lock:
            try:
                yield
            except GroundingError as error:
                raise BadRequest(str(error)) from error
