"""Answering a parsed query: which evidence it conditions on, and the interval of its concept.

``P(C | objects ...)`` classifies the counts; ``P(C | region N)`` the region's objects,
with the map's posterior of C when C is a label; ``P(C | pose K)`` the same for the
region of pose K, with that pose's posterior. Maps are read in their published state
(``api.service.published``), so a query never waits for an observation being applied;
an answer comes with the stamp of that state (``api.service.cache``). The answer fields:
docs/service.md, "Queries".
"""

from __future__ import annotations

from dataclasses import dataclass

from api.service.cache import Computed, Stamp
from api.service.classifier import Evidence, counts_of
from api.service.errors import BadRequest, NotFound
from api.service.live_maps import LiveMap
from api.service.query import ObjectsCondition, Query, RegionCondition
from api.service.services import Services
from api.service.store import MapRecord
from api.service.tokens import check_map_reader
from credal.classify import Classification
from ontology.printer import format_concept
from ontology.syntax import ConceptName


@dataclass(frozen=True)
class Answer:
    """A query's interval, what it was conditioned on, and how it was computed (the
    fields of the ``GET /query`` answer)."""

    query: str
    concept: str
    lower: float
    upper: float
    map: str | None
    region: int | None
    pose: int | None
    objects: dict[str, int]
    posterior: float | None
    converged: bool
    engine: str
    ontology_version: int


def map_of(query: Query, services: Services) -> str | None:
    """The map a query reads: its ``map M`` clause, else the default map; None for
    ``objects ...``, which reads no map."""
    if isinstance(query.condition, ObjectsCondition):
        return None
    return _named_map(query, services)


def _named_map(query: Query, services: Services) -> str:
    return query.map_id or services.settings.default_map


def readable_record(map_id: str, token: str | None, services: Services) -> MapRecord:
    """The store's record of the map a query names, once the caller, who sent ``token``
    (None: no token), may read it."""
    try:
        record = services.maps.record(map_id)
        check_map_reader(map_id, record.read_token_hash, token, services.write_token)
    except NotFound as error:
        raise NotFound(f"{error.message} (the query names map {map_id!r})") from error
    return record


def answer(query: Query, services: Services) -> Computed[Answer]:
    """The answer and the map state it was read from (the caller checked access)."""
    version = services.knowledge.current.version
    condition = query.condition
    map_id: str | None = None
    live: LiveMap | None = None
    region: int | None = None
    pose: int | None = None
    posterior: float | None = None
    objects: Evidence
    if isinstance(condition, ObjectsCondition):
        objects = dict(condition.counts)
        stamp = Stamp(version, None)
    else:
        map_id = _named_map(query, services)
        live, view = services.maps.published(map_id)
        stamp = Stamp(version, view)
        if isinstance(condition, RegionCondition):
            summary = view.region(condition.region)
            distribution = summary.label_distribution
        else:
            pose = condition.pose
            summary = view.region_of_pose(pose)
            distribution = summary.label_distribution
        region = summary.id
        objects = summary.evidence
        if isinstance(query.concept, ConceptName):
            posterior = distribution.get(query.concept.name)
    (lower, upper), result = interval_of(services, query, objects, version)
    out = Answer(
        query=query.text.strip(),
        concept=format_concept(query.concept),
        lower=lower,
        upper=upper,
        map=map_id,
        region=region,
        pose=pose,
        objects=counts_of(objects),
        posterior=posterior,
        converged=result.converged,
        engine=result.engine,
        ontology_version=version,
    )
    return Computed(live, stamp, out)


def interval_of(services: Services, query: Query, objects: Evidence, version: int
                ) -> tuple[tuple[float, float], Classification]:
    """A place concept name is read off the classification; any other expression is
    grounded as a concept of its own. A bare object concept name is refused: P(Chair(x))
    of a place x is not what anyone means; ``some contains.Chair`` is."""
    concept = query.concept
    if not isinstance(concept, ConceptName):
        return services.classifier.concept_interval(objects, concept, version)
    result = services.classifier.classify(objects, version)
    if concept.name in result.intervals:
        return result.intervals[concept.name], result
    known = ", ".join(result.intervals)
    hint = (f" (for the place containing one, ask about 'some contains.{concept.name}')"
            if concept.name in services.knowledge.current.ontology.concepts else "")
    raise BadRequest(f"{concept.name!r} is not a place concept of the ontology{hint}; "
                     f"place concepts: {known}")
