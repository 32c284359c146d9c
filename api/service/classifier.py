"""Credal classification of object evidence under a given ontology version.

``credal.classify`` already keeps compiled groundings and recent results per ontology,
and grounds arbitrary concept expressions as fresh definitions (``classify_concepts``);
this layer adds what the service needs on top: the ontology of a version (observations
replay with the version they were accepted under), refusals as 400s, and a lock (the
credal classifier's caches are not safe to mutate from several threads).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence

from api.service.errors import BadRequest
from api.service.knowledge import KnowledgeBase
from credal.classify import Classification, GroundingError, classify, classify_concepts
from credal.labels import label_intervals
from credal.objects import ObjectEvidence
from ontology.errors import OntologyError
from ontology.model import Ontology
from ontology.syntax import Concept

Evidence = Mapping[str, int] | Sequence[ObjectEvidence]


def counts_of(objects: Evidence) -> dict[str, int]:
    """Counts per label, whichever form the evidence came in."""
    if isinstance(objects, Mapping):
        return {str(k): int(v) for k, v in objects.items()}
    counts: dict[str, int] = {}
    for detection in objects:
        counts[detection.label] = counts.get(detection.label, 0) + 1
    return counts


class Classifier:
    def __init__(self, knowledge: KnowledgeBase) -> None:
        self._knowledge = knowledge
        self._lock = threading.Lock()

    def _ontology(self, version: int | None) -> Ontology:
        if version is None:
            return self._knowledge.current.ontology
        return self._knowledge.ontology_of_version(version)

    def classify(self, objects: Evidence, ontology_version: int | None = None) -> Classification:
        """Intervals of the place concepts; bad labels raise ``BadRequest`` naming them."""
        return self._run(self._ontology(ontology_version), objects)

    def concept_interval(self, objects: Evidence, concept: Concept,
                         ontology_version: int | None = None
                         ) -> tuple[tuple[float, float], Classification]:
        """Bounds of P(concept(x) | objects) for any concept expression, and the run."""
        ontology = self._ontology(ontology_version)
        try:
            result = self._locked(classify_concepts, ontology, objects, {"query": concept})
        except OntologyError as error:
            raise BadRequest(f"bad concept: {error}") from error
        return result.intervals["query"], result

    def label_intervals(self, objects: Evidence, ontology_version: int | None = None
                        ) -> Classification:
        """Intervals of the map labels (``credal.labels``: exclusive, Room meaning a room
        of no other kind)."""
        return self._locked(label_intervals, self._ontology(ontology_version), objects)

    def _run(self, ontology: Ontology, objects: Evidence) -> Classification:
        return self._locked(classify, ontology, objects)

    def _locked(self, run: Callable[..., Classification], ontology: Ontology,
                objects: Evidence, *args: object) -> Classification:
        with self._lock:
            try:
                return run(ontology, objects, *args)
            except GroundingError as error:
                raise BadRequest(str(error)) from error
