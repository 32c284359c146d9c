"""Bearer tokens: one write token for the service, optional read tokens per private map.

The write token comes from ``$CREDALMAP_TOKEN``, else the token file (default
``<data dir>/write-token``), generated with mode 0600 on first start; map read tokens
are stored only as SHA-256 digests. This module decides what a token grants; how it
arrives is ``api.web.deps``'s business (docs/design.md §8.7).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from pathlib import Path

from api.service.errors import ServiceError, no_such_map
from api.service.settings import Settings

TOKEN_BYTES = 32


class TokenFileError(ServiceError, OSError):
    """The token file exists but cannot be used (unreadable, empty, too open)."""


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def digest(token: str) -> str:
    """What the store keeps instead of a read token."""
    return hashlib.sha256(token.encode()).hexdigest()


def load_or_create_write_token(settings: Settings) -> tuple[str, bool]:
    """The service's write token and whether it was just generated (to print it once)."""
    if settings.token:
        return settings.token, False
    path = settings.write_token_path
    if path.exists():
        return _read_token_file(path), False
    token = new_token()
    path.parent.mkdir(parents=True, exist_ok=True)
    # O_EXCL: two servers starting at once on one data dir cannot overwrite each other.
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(token + "\n")
    return token, True


def _read_token_file(path: Path) -> str:
    if path.stat().st_mode & 0o077:
        raise TokenFileError(f"{path}: token file is readable by others; chmod 600 it")
    token = path.read_text().strip()
    if not token:
        raise TokenFileError(f"{path}: token file is empty")
    return token


def grants_write(token: str | None, write_token: str) -> bool:
    """Whether the caller's ``token`` (None: the caller sent none) is the write token."""
    return token is not None and hmac.compare_digest(token.encode(), write_token.encode())


def check_map_reader(map_id: str, read_token_digest: str | None, token: str | None,
                     write_token: str) -> None:
    """A private map is readable with its own read token or the write token; to anyone
    else it is absent: the ``NotFound`` of an unknown map, word for word."""
    if read_token_digest is None or grants_write(token, write_token):
        return
    if token is None or not hmac.compare_digest(digest(token), read_token_digest):
        raise no_such_map(map_id)
