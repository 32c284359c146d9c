"""``GET /health``: liveness and what the service is running with."""

from __future__ import annotations

from dataclasses import asdict

from fastapi import APIRouter, Request

from api.web.deps import ServicesDep, is_writer
from api.web.models import DamageOut, Health

router = APIRouter(tags=["service"])


@router.get("/health", response_model=Health)
def health(request: Request, services: ServicesDep) -> Health:
    """Liveness; for the holder of the write token also the damage found in the store
    (map ids included, so no one else sees it)."""
    return Health(
        status="ok",
        ontology_version=services.knowledge.current.version,
        maps=len(services.store.list_maps()),
        ontology_file_error=services.knowledge.file_error,
        damage=([DamageOut(**asdict(d)) for d in services.store.damage()]
                if is_writer(request) else None),
    )
