"""The FastAPI application: wiring of services, routers, limits and error handlers.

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

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from api.sample import load_sample_tour
from api.service.services import Services
from api.service.settings import Settings
from api.web.errors import install_error_handlers
from api.web.limits import BodySizeLimit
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
            services.close()

    app = FastAPI(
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
    app.add_middleware(
        BodySizeLimit,
        max_body_bytes=services.settings.max_body_bytes,
        max_upload_bytes=services.settings.max_upload_bytes,
    )
    return app
