"""What every router shares: the error responses documented in the OpenAPI schema."""

from __future__ import annotations

from typing import Any

from api.web.models import ErrorOut


def errors(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries for the given error statuses (all use ``ErrorOut``)."""
    return {status: {"model": ErrorOut} for status in statuses}


WRITE_ERRORS = errors(401, 403, 413, 422)
