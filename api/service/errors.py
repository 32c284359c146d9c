"""The service's errors: its root, and the refusals it answers with a 4xx, each saying what
was wrong and where.

Routers raise ``ApiError`` instead of ``HTTPException`` so that every refusal has the same
JSON shape, ``{"error": ..., "details": [...]}``, and the OpenAPI schema can document it once.
"""

from __future__ import annotations

from ontology.errors import CredalMapError


class ServiceError(CredalMapError):
    """Raised by the service (``api.service``)."""


class ApiError(ServiceError):
    """A request the service refuses; ``status`` is the HTTP status to answer with."""

    status: int = 400

    def __init__(self, message: str, *, details: list[str] | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.details = list(details or [])

    @property
    def extra(self) -> dict[str, object]:
        """Fields the body carries besides ``error`` and ``details``."""
        return {}


class BadRequest(ApiError):
    status = 400


class Unauthorized(ApiError):
    status = 401


class Forbidden(ApiError):
    status = 403


class NotFound(ApiError):
    status = 404


class Conflict(ApiError):
    status = 409


class Gone(ApiError):
    """A region id without poses: ``moved_to`` names the regions that hold
    them now, so a client can ask again there."""

    status = 410

    def __init__(self, message: str, moved_to: list[int]) -> None:
        super().__init__(message)
        self.moved_to = list(moved_to)

    @property
    def extra(self) -> dict[str, object]:
        return {"moved_to": self.moved_to}


class PayloadTooLarge(ApiError):
    status = 413


def no_such_map(map_id: str) -> NotFound:
    """The refusal for a map id that names no map the caller may read: the same for a
    map that does not exist and a private one read without its token, so that the
    answer does not tell them apart."""
    return NotFound(f"there is no map {map_id!r}")
