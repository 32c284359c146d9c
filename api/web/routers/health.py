"""``GET /health``: liveness and what the service is running with."""

from __future__ import annotations

from fastapi import APIRouter

from api.web.deps import ServicesDep
from api.web.models import Health

router = APIRouter(tags=["service"])


@router.get("/health", response_model=Health)
def health(services: ServicesDep) -> Health:
    return Health(
        status="ok",
        ontology_version=services.knowledge.current.version,
        maps=len(services.store.list_maps()),
        ontology_file_error=services.knowledge.file_error,
    )
