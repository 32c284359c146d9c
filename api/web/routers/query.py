"""``GET /query?q=P(Office | region 3)``: the query language over HTTP.

Answers are kept (``api.service.cache``) by map, normalised query (its parsed concept and
condition, so spacing does not matter) and the map state and ontology version they were
computed from: a repeated query is answered on the event loop, with no grounding or
inference, until an observation, a description or a new ontology changes it.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated

from fastapi import APIRouter, Query, Request, Response

from api.service.answers import Answer, answer, map_of, readable_record
from api.service.cache import Computed
from api.service.errors import BadRequest
from api.service.limits import MAX_CONCEPT_DEPTH, MAX_OBJECT_COUNT, MAX_QUERY_LENGTH
from api.service.query import QuerySyntaxError, parse_query
from api.web.deps import ServicesDep, bearer_token
from api.web.errors import errors
from api.web.models import QueryOut
from api.web.routing import TokenFirstRoute

router = APIRouter(tags=["queries"], route_class=TokenFirstRoute)

QUERY_HELP = (
    "P(C | region N), P(C | pose K) or P(C | objects Label=count,...), optionally followed "
    "by 'map M' (default: the sample map). C is a concept expression of the ontology "
    f"(at most {MAX_CONCEPT_DEPTH} operators deep); counts are at most {MAX_OBJECT_COUNT}."
)


@router.get("/query", response_model=QueryOut, responses=errors(400, 404, 410, 422))
async def run_query(
    q: Annotated[str, Query(max_length=MAX_QUERY_LENGTH, description=QUERY_HELP,
                            examples=["P(Office | region 3)"])],
    request: Request,
    services: ServicesDep,
) -> Response:
    """Lower and upper probability of a concept given a region, a pose or objects.

    A region that has no poses any more (merged into another, or moved by a revision of
    the latest poses) answers 410 with ``moved_to``, the regions that hold its poses."""
    try:
        parsed = parse_query(q)
    except QuerySyntaxError as error:
        raise BadRequest(f"malformed query: {error}", details=[q, " " * (error.column - 1) + "^"]
                         ) from error
    map_id = map_of(parsed, services)
    record = (readable_record(map_id, bearer_token(request), services)
              if map_id is not None else None)
    cached: QueryOut = await services.cache.through(
        ("query", map_id, parsed.concept, parsed.condition), record,
        services.knowledge.current.version, lambda: _query_out(answer(parsed, services)),
    )
    out = cached.model_copy(update={"query": q.strip()})
    return Response(out.model_dump_json(), media_type="application/json")


def _query_out(computed: Computed[Answer]) -> Computed[QueryOut]:
    """The answer as the response model, which is what the cache keeps: a repeated query
    is answered without building it again."""
    return Computed(computed.live, computed.stamp, QueryOut(**asdict(computed.value)))
