"""``GET /health``: liveness and what the service is running with."""

from __future__ import annotations

from dataclasses import asdict

from fastapi import APIRouter, Request

from api.service.ontology_fit import Misfit
from api.web.deps import ServicesDep, is_writer
from api.web.models import DamageOut, Health, MisfitOut
from api.web.routing import TokenFirstRoute

router = APIRouter(tags=["service"], route_class=TokenFirstRoute)


@router.get("/health", response_model=Health)
def health(request: Request, services: ServicesDep) -> Health:
    """The maps counted are those the caller can list: private ones only for the holder
    of the write token (``GET /maps``); which maps the ontology does not fit, and the
    damage found in the store, are told to that holder only (they name maps)."""
    writer = is_writer(request)
    knowledge = services.knowledge
    return Health(
        status="ok",
        ontology_version=knowledge.current.version,
        maps=sum(1 for r in services.store.list_maps() if writer or not r.private),
        ontology_file_error=knowledge.file_error,
        maps_not_fitting=_listed(knowledge.misfits) if writer else None,
        ontology_file_misfits=_listed(knowledge.file_misfits) if writer else None,
        damage=([DamageOut(**asdict(d)) for d in services.store.damage()]
                if writer else None),
    )


def _listed(misfits: tuple[Misfit, ...]) -> list[MisfitOut]:
    return [MisfitOut(map=m.map_id, missing=list(m.missing)) for m in misfits]
