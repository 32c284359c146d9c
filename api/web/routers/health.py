"""``GET /health``: liveness and what the service is running with."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends

from api.services import Services, get_services
from api.web.models import Health

router = APIRouter(tags=["service"])


@router.get("/health", response_model=Health)
def health(services: Annotated[Services, Depends(get_services)]) -> Health:
    return Health(
        status="ok",
        ontology_version=services.knowledge.current.version,
        maps=len(services.store.list_maps()),
        ontology_file_error=services.knowledge.file_error,
    )
