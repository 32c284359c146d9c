"""A per-address request rate limit on callers without the write token (off unless set).

Reads, queries and classification are open to anyone who can reach the service; with
``Limits.max_requests_per_minute`` set, each client address gets a token bucket of that
many requests, refilled evenly over a minute, and a request over it is a 429 with
``Retry-After`` (whole seconds until the next request is allowed), before any route runs.
Every request without the write token counts, so guessing the token is throttled too; its
holder is never limited. The table of addresses is bounded: the longest idle ones are
forgotten first (a forgotten address starts with a full bucket).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from collections.abc import Callable

from starlette.requests import Request
from starlette.types import ASGIApp, Receive, Scope, Send

from api.web.errors import send_error

#: Most addresses remembered at once (a bucket is a few dozen bytes).
MAX_ADDRESSES = 10_000


class RateLimit:
    def __init__(self, app: ASGIApp, *, per_minute: int, is_writer: Callable[[Request], bool],
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.app = app
        self.capacity = float(per_minute)
        self.refill_per_second = per_minute / 60.0
        self.is_writer = is_writer
        self.clock = clock
        self.buckets: OrderedDict[str, tuple[float, float]] = OrderedDict()  # tokens, time

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or self.is_writer(Request(scope)):
            await self.app(scope, receive, send)
            return
        wait = self.take(scope["client"][0] if scope.get("client") else "unknown")
        if wait > 0:
            retry = str(math.ceil(wait))
            await send_error(send, 429, (
                f"too many requests from this address: at most {int(self.capacity)} per "
                f"minute (max_requests_per_minute); retry in {retry} s"),
                [(b"retry-after", retry.encode())])
            return
        await self.app(scope, receive, send)

    def take(self, address: str) -> float:
        """Take one request from the address's bucket: 0 if allowed, else the seconds
        until one is."""
        now = self.clock()
        tokens, then = self.buckets.pop(address, (self.capacity, now))
        tokens = min(self.capacity, tokens + (now - then) * self.refill_per_second)
        wait = 0.0 if tokens >= 1.0 else (1.0 - tokens) / self.refill_per_second
        self.buckets[address] = (tokens - 1.0 if wait == 0.0 else tokens, now)
        while len(self.buckets) > MAX_ADDRESSES:
            self.buckets.popitem(last=False)
        return wait
