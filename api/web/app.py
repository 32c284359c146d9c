"""The FastAPI application: wiring of services, routers, limits and error handlers.

The interactive docs (``/docs``, ``/redoc``) are served from assets installed with the
``fastapi-offline`` package, so they work on a robot's network with no internet.

``create_app`` opens the store and everything it needs synchronously, so a server that
answers ``/health`` has finished loading (ontology, token, sample map), and a broken data
dir fails at start-up with a clear message rather than on the first request.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline

from api.sample import load_sample_tour
from api.service.services import Services
from api.service.settings import Settings
from api.web.body_size import BodySizeLimit
from api.web.deps import is_writer
from api.web.errors import documented_as_served, install_error_handlers
from api.web.rate_limit import RateLimit
from api.web.routers import classify, health, language, maps, ontology, page, query

log = logging.getLogger("credalmap.api")
STATIC_DIR = Path(__file__).parent / "static"


def create_app(settings: Settings | None = None) -> FastAPI:
    services = Services.open(settings or Settings())
    if services.settings.load_sample and services.store.get_map(
            services.settings.default_map) is None:
        load_sample_tour(services.maps, services.settings.default_map)
        log.info("loaded the bundled sample tour as map %r", services.settings.default_map)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        watcher = asyncio.create_task(
            services.knowledge.watch(services.settings.watch_interval)
        )
        # Replay the maps in the background: /health answers at once, and a request for
        # a map that is still replaying waits for it (the map's lock).
        warm_up = asyncio.create_task(asyncio.to_thread(services.maps.warm_up))
        try:
            yield
        finally:
            watcher.cancel()
            if not warm_up.done():
                await asyncio.wait([warm_up], timeout=5.0)
            services.maps.snapshot_behind()
            services.close()

    app = FastAPIOffline(
        title="CredalMap",
        version="0.1.0",
        summary="Credal description-logic knowledge base and topological maps for robots.",
        lifespan=lifespan,
    )
    app.state.services = services  # reached through api.web.deps only
    for router in (health.router, ontology.router, classify.router, maps.router,
                   language.router, query.router, page.router):
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    install_error_handlers(app)
    limits = services.settings.limits
    app.add_middleware(BodySizeLimit, limits=limits)
    if limits.max_requests_per_minute is not None:
        app.add_middleware(RateLimit, is_writer=is_writer,
                           per_minute=limits.max_requests_per_minute)
    app.openapi = lambda: _openapi(app)  # type: ignore[method-assign]
    return app


def _openapi(app: FastAPI) -> dict[str, Any]:
    """The schema FastAPI builds, once, completed by ``documented_as_served``."""
    if app.openapi_schema is None:
        app.openapi_schema = documented_as_served(get_openapi(
            title=app.title, version=app.version, summary=app.summary, routes=app.routes))
    return app.openapi_schema
