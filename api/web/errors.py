"""Errors over HTTP: the handlers that give every refusal the same JSON body
(``{"error": ..., "details": [...]}``), and the OpenAPI entries that document it.

The service's refusals (``api.service.errors``) carry their status; the project's input
errors (``InputError``) are a 400; FastAPI's validation errors and Starlette's HTTP errors
get the same body. Anything else is a bug: a 500 whose body and log line (with the
traceback) carry one short random error id, so a report can be matched to its traceback.
"""

from __future__ import annotations

import logging
import secrets
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from api.service.errors import ApiError
from api.web.models import ErrorOut
from ontology.errors import InputError

log = logging.getLogger("credalmap.api")


def errors(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for the given error statuses (all use ``ErrorOut``)."""
    return {status: {"model": ErrorOut} for status in statuses}


WRITE_ERRORS = errors(401, 403, 413, 422)
READ_ERRORS = errors(401, 403, 404, 422)
REGION_ERRORS = errors(410)
"""Reads that name a region: 410 when the region has no poses any more (``moved_to``)."""


ERROR_ID_BYTES = 6
"""Random bytes of a 500's error id: 12 hex digits, unique among any server's logs."""


def _error(status: int, message: str, details: list[str] | None = None,
           **extra: object) -> JSONResponse:
    return JSONResponse({"error": message, "details": details or [], **extra},
                        status_code=status)


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def api_error(_: Request, error: ApiError) -> JSONResponse:
        return _error(error.status, error.message, error.details, **error.extra)

    @app.exception_handler(InputError)
    async def input_error(_: Request, error: InputError) -> JSONResponse:
        return _error(400, str(error))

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
        # Only bugs get here (an InternalError, or any error that is not the project's
        # input error): every bad input is refused above with a 4xx.
        error_id = secrets.token_hex(ERROR_ID_BYTES)
        log.error("internal error on %s %s (error id %s)", request.method, request.url.path,
                  error_id, exc_info=error)
        return _error(500, f"internal error {error_id} (logged on the server)",
                      error_id=error_id)
