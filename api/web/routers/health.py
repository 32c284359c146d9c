"""``GET /health``: liveness and what the service is running with."""

from __future__ import annotations

from fastapi import APIRouter, Request

from api.web.deps import ServicesDep, is_writer
from api.web.models import Health
from api.web.routing import TokenFirstRoute

router = APIRouter(tags=["service"], route_class=TokenFirstRoute)


@router.get("/health", response_model=Health)
def health(request: Request, services: ServicesDep) -> Health:
    """The maps counted are those the caller can list: private ones only for the holder
    of the write token (``GET /maps``)."""
    writer = is_writer(request)
    return Health(
        status="ok",
        ontology_version=services.knowledge.current.version,
        maps=sum(1 for r in services.store.list_maps() if writer or not r.private),
        ontology_file_error=services.knowledge.file_error,
    )
