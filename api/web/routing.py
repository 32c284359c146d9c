"""What the web layer needs to know about a request's route before the route runs.

Every router uses ``TokenFirstRoute``: a route that writes checks the caller's token
before its body is read, so an unauthenticated write is a 401 whatever its body (a
malformed one included). Map ids in paths are matched as slugs (``MapIdConvertor``).
The body limit is the route's (``uploads``: a multipart upload
route, or not), never the client's content type. A 405 lists every method the path
takes, from every route on it (``allowed_methods``).
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine, Sequence
from typing import Any

from fastapi import params
from fastapi.routing import APIRoute
from starlette.convertors import Convertor, register_url_convertor
from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import BaseRoute, Match
from starlette.types import Scope

from api.service.query import MAP_ID_PATTERN
from api.web.deps import check_writer, require_writer


class MapIdConvertor(Convertor[str]):
    """``{map_id:map_id}`` in a route matches only a map id (a slug), so routing and the
    contract agree: ``/maps/lab.png`` is the picture of map ``lab`` and nothing else,
    and a path that holds no map id is no route at all (404)."""

    regex = MAP_ID_PATTERN.removeprefix("^").removesuffix("$")

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return value


register_url_convertor("map_id", MapIdConvertor())

#: The methods a 405's ``Allow`` header can name.
METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def allowed_methods(routes: Sequence[BaseRoute], scope: Scope) -> list[str]:
    """Every method some route takes on this request's path (routes may be included
    routers, so each method is tried on all of them)."""
    return [method for method in METHODS
            if any(route.matches({**scope, "method": method})[0] is Match.FULL
                   for route in routes)]


def writes(route: BaseRoute | None) -> bool:
    """Whether the route changes data, so needs the write token."""
    return isinstance(route, APIRoute) and any(
        d.dependency is require_writer for d in route.dependencies)


def uploads(route: BaseRoute | None) -> bool:
    """Whether the route's body is a multipart form with files (images, templates)."""
    body = route.body_field if isinstance(route, APIRoute) else None
    return body is not None and isinstance(body.field_info, params.Form)


class TokenFirstRoute(APIRoute):
    """An ``APIRoute`` that, when it writes, refuses a caller without the write token
    before reading the body: a stranger's request costs no parsing and learns nothing
    about what a valid body looks like."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()
        if not writes(self):
            return handler

        async def token_first(request: Request) -> Response:
            check_writer(request)
            return await handler(request)

        return token_first
