"""Request body size limits, by route, enforced before a byte over them is parsed.

A pure ASGI middleware that meters the body as the route reads it: the limit is the
route's (``api.web.routing.uploads``: the multipart upload routes take
``max_upload_bytes``, every other route ``max_body_bytes``), whatever content type the
client declares. The route is known once routing chose it, which is before anything reads
the body; a declared ``Content-Length`` over the limit is refused at the first read, a
chunked body as soon as it passes the limit, and nothing over it is ever buffered.
"""

from __future__ import annotations

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from api.service.limits import Limits
from api.web.routing import uploads


class BodySizeLimit:
    def __init__(self, app: ASGIApp, *, limits: Limits) -> None:
        self.app = app
        self.limits = limits

    def limit_for(self, scope: Scope) -> tuple[str, int]:
        """The name and value of the limit on the body of the request's route."""
        if uploads(scope.get("route")):
            return "max_upload_bytes", self.limits.max_upload_bytes
        return "max_body_bytes", self.limits.max_body_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        received = 0

        async def metered() -> Message:
            nonlocal received
            name, limit = self.limit_for(scope)
            declared = dict(scope["headers"]).get(b"content-length", b"")
            if declared.isdigit() and int(declared) > limit:
                raise _too_large(name, limit)
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    raise _too_large(name, limit)
            return message

        await self.app(scope, metered, send)


def _too_large(name: str, limit: int) -> HTTPException:
    """Raised where the route reads its body, so the error handlers answer it
    (``api.web.errors``), with ``Connection: close``: the rest of the body is not read."""
    return HTTPException(413, f"request body is larger than this route's limit of {limit} "
                              f"bytes ({name})", headers={"Connection": "close"})
