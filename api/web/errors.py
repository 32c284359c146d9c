"""Errors over HTTP: the handlers that give every refusal the same JSON body
(``{"error": ..., "details": [...]}``), and the OpenAPI entries that document it.

The service raises its own errors (``api.service.errors``, each with its status);
FastAPI's validation errors and Starlette's HTTP errors get the same body, and anything
else is a bug: a 500, logged with its traceback.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from api.service.errors import ApiError
from api.web.models import ErrorOut

log = logging.getLogger("credalmap.api")


def errors(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for the given error statuses (all use ``ErrorOut``)."""
    return {status: {"model": ErrorOut} for status in statuses}


WRITE_ERRORS = errors(401, 403, 413, 422)
READ_ERRORS = errors(401, 403, 404, 422)


def _error(status: int, message: str, details: list[str] | None = None) -> JSONResponse:
    return JSONResponse({"error": message, "details": details or []}, status_code=status)


def install_error_handlers(app: FastAPI) -> None:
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
