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

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from api.service.errors import ApiError
from api.service.settings import Settings
from api.services import Services
from api.web.limits import BodySizeLimit
from api.web.routers import classify, health, language, maps, ontology, page, query

log = logging.getLogger("credalmap.api")
STATIC_DIR = Path(__file__).parent / "static"


def create_app(settings: Settings | None = None) -> FastAPI:
    services = Services.open(settings or Settings())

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
    app.state.services = services
    app.state.write_token = services.write_token
    for router in (health.router, ontology.router, classify.router, maps.router,
                   language.router, query.router, page.router):
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    _install_error_handlers(app)
    app.add_middleware(
        BodySizeLimit,
        max_body_bytes=services.settings.max_body_bytes,
        max_upload_bytes=services.settings.max_upload_bytes,
    )
    return app


def _error(status: int, message: str, details: list[str] | None = None) -> JSONResponse:
    return JSONResponse({"error": message, "details": details or []}, status_code=status)


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def api_error(_: Request, error: ApiError) -> JSONResponse:
        return _error(error.status, error.message, error.details)

    @app.exception_handler(RequestValidationError)
    async def invalid_request(_: Request, error: RequestValidationError) -> JSONResponse:
        details = [
            f"{'.'.join(str(part) for part in e.get('loc', ()))}: {e.get('msg', 'invalid')}"
            for e in error.errors()
        ]
        return _error(422, "the request does not match the API schema", details)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_: Request, error: StarletteHTTPException) -> JSONResponse:
        return _error(error.status_code, str(error.detail))

    @app.exception_handler(Exception)
    async def bug(request: Request, error: Exception) -> JSONResponse:
        # Only true bugs get here: every bad input is refused earlier with a 4xx.
        log.exception("internal error on %s %s", request.method, request.url.path)
        return _error(500, "internal error (logged on the server)")
