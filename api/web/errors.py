"""Errors over HTTP: the handlers that give every refusal the same JSON body
(``{"error": ..., "details": [...]}``), and the OpenAPI entries that document it.

The service's refusals (``api.service.errors``) carry their status; the project's input
errors (``InputError``) are a 400; FastAPI's validation errors and Starlette's HTTP errors
get the same body, a body that is not JSON is a 400 saying where it broke (line and
column), and a 405 lists every method of the path in ``Allow``. Anything else is a bug: a
500 whose body and log line (with the traceback) carry one short random error id, so a
report can be matched to its traceback.
"""

from __future__ import annotations

import json
import logging
import secrets
from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import Send

from api.service.errors import ApiError
from api.web.models import ErrorOut
from api.web.routing import allowed_methods
from ontology.errors import InputError

log = logging.getLogger("credalmap.api")


def errors(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for the given error statuses (all use ``ErrorOut``)."""
    return {status: {"model": ErrorOut, "description": _DESCRIPTIONS.get(status, "")}
            for status in statuses}


_DESCRIPTIONS = {
    400: "the request cannot be used: a body that is not JSON (with its line and column), "
         "an unknown label, a malformed query, a request over the grounding budget",
    401: "no bearer token, where one is needed",
    403: "a bearer token that does not grant this",
    404: "no such map (or a private one, to a caller without its token), region, pose "
         "or version",
    409: "a conflict with the map's state",
    410: "a region that has no poses any more (merged, or dissolved by a revision): "
         "'moved_to' names the regions that hold them now",
    413: "the body is over this route's size limit",
    415: "a body that should be JSON sent without 'Content-Type: application/json'",
    422: "the request does not match the schema",
    429: "over the per-address rate limit (when the server sets one); see Retry-After",
}
#: Every write: the token (checked first, before any body), then what it was sent.
WRITE_ERRORS = errors(401, 403, 413, 422)
#: Every route with a JSON body: not JSON (400), too large, not sent as JSON, not the
#: schema's.
JSON_BODY_ERRORS = errors(400, 413, 415, 422)
READ_ERRORS = errors(404, 422)
REGION_ERRORS = errors(410)
"""Reads that name a region: 410 when the region has no poses any more (``moved_to``)."""


ERROR_ID_BYTES = 6
"""Random bytes of a 500's error id: 12 hex digits, unique among any server's logs."""


def error_body(message: str, details: list[str] | None = None) -> dict[str, Any]:
    return {"error": message, "details": details or []}


def _error(status: int, message: str, details: list[str] | None = None,
           headers: dict[str, str] | None = None, **extra: object) -> JSONResponse:
    return JSONResponse(error_body(message, details) | extra, status_code=status,
                        headers=headers)


async def send_error(send: Send, status: int, message: str,
                     headers: Sequence[tuple[bytes, bytes]] = ()) -> None:
    """The same error body, sent by a pure ASGI middleware (before any route runs)."""
    payload = json.dumps(error_body(message)).encode()
    await send({
        "type": "http.response.start",
        "status": status,
        "headers": [(b"content-type", b"application/json"),
                    (b"content-length", str(len(payload)).encode()), *headers],
    })
    await send({"type": "http.response.body", "body": payload})


def json_error_message(error: RequestValidationError) -> str | None:
    """'the body is not JSON: line L, column C: why' when the body did not decode."""
    for problem in error.errors():
        if problem.get("type") != "json_invalid":
            continue
        document = error.body if isinstance(error.body, str) else ""
        position = problem["loc"][-1] if isinstance(problem["loc"][-1], int) else 0
        line = document.count("\n", 0, position) + 1
        column = position - (document.rfind("\n", 0, position) + 1) + 1
        why = problem.get("ctx", {}).get("error", "not JSON")
        return f"the body is not JSON: line {line}, column {column}: {why}"
    return None


def _undecoded_body(error: RequestValidationError) -> bool:
    """Whether a JSON body was left as bytes: the framework decodes JSON only when the
    request says it is JSON."""
    return any(tuple(e.get("loc", ())) == ("body",) and isinstance(e.get("input"), bytes)
               for e in error.errors())


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def api_error(_: Request, error: ApiError) -> JSONResponse:
        return _error(error.status, error.message, error.details, None, **error.extra)

    @app.exception_handler(InputError)
    async def input_error(_: Request, error: InputError) -> JSONResponse:
        return _error(400, str(error))

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, error: RequestValidationError) -> JSONResponse:
        not_json = json_error_message(error)
        if not_json is not None:
            return _error(400, not_json)
        if _undecoded_body(error):
            declared = request.headers.get("content-type") or "no content type"
            return _error(415, "the body must be JSON, sent with 'Content-Type: "
                               f"application/json' (this one came as {declared!r})")
        details = [
            f"{'.'.join(str(part) for part in e.get('loc', ()))}: {e.get('msg', 'invalid')}"
            for e in error.errors()
        ]
        return _error(422, "the request does not match the API schema", details)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, error: StarletteHTTPException) -> JSONResponse:
        headers = dict(error.headers or {})
        if error.status_code == 405:
            # A mounted app (static files) sees its own path and names its own methods.
            allowed = allowed_methods(app.router.routes, request.scope)
            headers["Allow"] = ", ".join(allowed) or headers.get("Allow", "")
            return _error(405, f"method {request.method} is not allowed here; allowed: "
                               f"{headers['Allow']}", headers=headers)
        if error.status_code == 404 and error.detail == "Not Found":  # no route matched
            return _error(404, f"nothing is served at {request.url.path} (every route is in "
                               "/openapi.json; a map id is lowercase letters, digits, '-' "
                               "and '_')", headers=headers)
        # A body the framework could not read says why in its cause (multipart syntax).
        cause = [str(error.__cause__)] if error.status_code == 400 and error.__cause__ else []
        return _error(error.status_code, str(error.detail), cause, headers=headers)

    @app.exception_handler(Exception)
    async def bug(request: Request, error: Exception) -> JSONResponse:
        # Only bugs get here (an InternalError, or any error that is not the project's
        # input error): every bad input is refused above with a 4xx.
        error_id = secrets.token_hex(ERROR_ID_BYTES)
        log.error("internal error on %s %s (error id %s)", request.method, request.url.path,
                  error_id, exc_info=error)
        return _error(500, f"internal error {error_id} (logged on the server)",
                      error_id=error_id)


def documented_as_served(schema: dict[str, Any]) -> dict[str, Any]:
    """The OpenAPI ``schema`` with what FastAPI cannot declare per route: every error
    response documented as JSON (FastAPI puts an extra response's model under the route's
    own media type, so a plain-text route's errors would read as text/plain), and a 429
    on every operation that needs no token (``api.web.rate_limit``)."""
    too_many = {"description": _DESCRIPTIONS[429],
                "content": {"application/json": {"schema": _ERROR_REF}}}
    for path in schema.get("paths", {}).values():
        for operation in path.values():
            responses = operation.setdefault("responses", {})
            for status, response in responses.items():
                content = response.get("content", {})
                if status[:1] in "45" and content and "application/json" not in content:
                    response["content"] = {"application/json": next(iter(content.values()))}
            if "security" not in operation:
                responses.setdefault("429", too_many)
    return schema


_ERROR_REF = {"$ref": "#/components/schemas/ErrorOut"}
