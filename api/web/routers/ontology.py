"""``/ontology``: read, replace (validated, checked against the stored maps, versioned),
list versions of the ontology and restore one."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Annotated

from fastapi import APIRouter, Depends, Path, Query, Request
from fastapi.responses import PlainTextResponse
from starlette.concurrency import run_in_threadpool

from api.service.errors import BadRequest, NotFound
from api.service.knowledge import CurrentOntology
from api.service.services import Services
from api.service.store import OntologyVersion
from api.web.deps import ServicesDep, require_writer
from api.web.errors import WRITE_ERRORS, errors
from api.web.models import OntologyVersionOut
from api.web.routing import TokenFirstRoute
from ontology.errors import OntologyError

router = APIRouter(prefix="/ontology", tags=["ontology"], route_class=TokenFirstRoute)
TEXT = {"text/plain": {"schema": {"type": "string"}}}


def _version_out(services: Services, v: OntologyVersion | CurrentOntology) -> OntologyVersionOut:
    return OntologyVersionOut(
        version=v.version, source=v.source, created=v.created,
        current=v.version == services.knowledge.current.version,
    )


@router.get("", response_class=PlainTextResponse, responses={200: {"content": TEXT}})
def get_ontology(services: ServicesDep) -> PlainTextResponse:
    """The ontology in force, in the CRALC text format."""
    current = services.knowledge.current
    return PlainTextResponse(current.text, headers={"X-Ontology-Version": str(current.version)})


Force = Annotated[bool, Query(description="put it in force even if stored maps use "
                                         "concepts it lacks (those maps answer 409 "
                                         "until an ontology fits them again)")]


@router.put(
    "",
    response_model=OntologyVersionOut,
    dependencies=[Depends(require_writer)],
    responses={**errors(400, 409), **WRITE_ERRORS},
    openapi_extra={"requestBody": {"required": True, "content": TEXT}},
)
async def put_ontology(request: Request, services: ServicesDep,
                       force: Force = False) -> OntologyVersionOut:
    """Replace the ontology. It is validated first; a bad one is refused with every
    ``line:col`` problem listed in ``details``, and the old one stays in force. One that
    lacks concepts stored maps use is refused with 409, each map and what it uses in
    ``details``, unless ``force``."""
    body = await request.body()
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as error:
        raise BadRequest(f"the ontology is not UTF-8 text (byte {error.start})") from error
    return await _put_in_force(services, services.knowledge.replace, text, "request",
                               force=force)


@router.post(
    "/versions/{version}/restore",
    response_model=OntologyVersionOut,
    dependencies=[Depends(require_writer)],
    responses={**errors(400, 404, 409, 422), **WRITE_ERRORS},
)
async def restore_version(version: Annotated[int, Path(ge=1, le=2**62)],
                          services: ServicesDep, force: Force = False) -> OntologyVersionOut:
    """Make an earlier version current (stored as a new version, source
    ``restore``), checked against the stored maps as ``PUT`` checks."""
    if services.store.ontology_version(version) is None:
        raise NotFound(f"there is no ontology version {version}")
    return await _put_in_force(services, services.knowledge.restore, version, force=force)


async def _put_in_force(services: Services, swap: Callable[..., CurrentOntology],
                        *args: object, force: bool) -> OntologyVersionOut:
    """Run ``swap`` off the event loop; an invalid ontology is a 400 with every problem
    (a misfit is ``MapsMisfitError``, a 409, raised as it is)."""
    try:
        current = await run_in_threadpool(functools.partial(swap, *args, force=force))
    except OntologyError as error:
        raise BadRequest(
            "the ontology was refused; the previous version stays in force",
            details=[str(d) for d in error.diagnostics],
        ) from error
    return _version_out(services, current)


@router.get("/versions", response_model=list[OntologyVersionOut])
def list_versions(services: ServicesDep) -> list[OntologyVersionOut]:
    """Every version ever accepted, oldest first."""
    return [_version_out(services, v) for v in services.store.ontology_versions()]


@router.get(
    "/versions/{version}",
    response_class=PlainTextResponse,
    responses={200: {"content": TEXT}, **errors(404, 422)},
)
def get_version(
    version: Annotated[int, Path(ge=1, le=2**62)], services: ServicesDep
) -> PlainTextResponse:
    """The text of one past version (to compare or to put back)."""
    stored = services.store.ontology_version(version)
    if stored is None:
        raise NotFound(f"there is no ontology version {version}")
    return PlainTextResponse(stored.text)
