"""The dependencies of the routers: the service container, the caller's bearer token,
map ids and readable maps. The one place a request reaches the ``Services``.

``get_services`` is a coroutine so that FastAPI resolves it on the event loop: an
answer served from the cache (``api.service.cache``) never needs a worker thread.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Request, Security
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from api.service.errors import Forbidden, Unauthorized
from api.service.live_maps import LiveMap
from api.service.query import MAP_ID_PATTERN
from api.service.services import Services
from api.service.tokens import check_map_reader, grants_write


def _services(request: Request) -> Services:
    return request.app.state.services


async def get_services(request: Request) -> Services:
    """The services of the app serving this request."""
    return _services(request)


ServicesDep = Annotated[Services, Depends(get_services)]
MapId = Annotated[
    str, Path(pattern=MAP_ID_PATTERN, description="lowercase letters, digits, '-', '_'")
]


def bearer_token(request: Request) -> str | None:
    """The token of an ``Authorization: Bearer <token>`` header, if any."""
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        return None
    return token.strip()


def is_writer(request: Request) -> bool:
    """Whether the caller sent the write token."""
    return grants_write(bearer_token(request), _services(request).write_token)


#: The bearer scheme in the OpenAPI schema: the write routes declare it, so the
#: interactive docs' Authorize button sends the token to them.
BEARER = HTTPBearer(
    scheme_name="bearer", auto_error=False,
    description="the service's write token; or, to read a private map, its read token",
)
Bearer = Annotated[HTTPAuthorizationCredentials | None, Security(BEARER)]


async def require_writer(request: Request, _: Bearer = None) -> None:
    """Dependency of every write (``check_writer``); a coroutine, so that FastAPI runs it
    on the event loop rather than sending each write through a worker thread once more
    for a comparison of two strings."""
    check_writer(request)


def check_writer(request: Request) -> None:
    """401 without a token, 403 with a wrong one. Routes check it before reading their
    body (``api.web.routing.TokenFirstRoute``)."""
    if bearer_token(request) is None:
        raise Unauthorized("this request changes data: send 'Authorization: Bearer <token>'")
    if not is_writer(request):
        raise Forbidden("the bearer token is not the service's write token")


def require_map_reader(request: Request, map_id: str, read_token_digest: str | None) -> None:
    """A private map is readable with its own read token or the write token; to anyone
    else it is a 404, as a map that does not exist."""
    check_map_reader(map_id, read_token_digest, bearer_token(request),
                     _services(request).write_token)


def readable_map(map_id: MapId, request: Request, services: ServicesDep) -> LiveMap:
    """Dependency: the live map, after checking the caller may read it."""
    record = services.maps.record(map_id)
    require_map_reader(request, map_id, record.read_token_hash)
    return services.maps.get(map_id)


ReadableMap = Annotated[LiveMap, Depends(readable_map)]
