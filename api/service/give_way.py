"""The event loop makes room on the interpreter lock for work done in worker threads.

CPython hands its interpreter lock to a waiting thread when the holder has kept it for a
whole switch interval (5 ms) without letting go. The event loop lets go at every socket
call, far more often than that, and takes the lock back before the woken worker runs,
so the worker's wait starts over each time: under a load of cached reads (answered on
the loop) a worker applying an observation waits for the lock again and again, and one
observation takes hundreds of milliseconds instead of ten; so does a cache miss computed
for the readers after each observation. So while such work runs (``working``), the loop
pauses between its iterations: it waits, without the lock, until the work is done or a
slice has passed, serves what is ready, and pauses again; and the interpreter's switch
interval is shortened meanwhile, so that two workers (an observation and the miss the
readers wait for) pass the lock to each other within half a millisecond. A reader waits
at most a slice more; the work gets most of the lock while it runs, the loop all of it
otherwise. Why: docs/design.md §8.10.
"""

from __future__ import annotations

import asyncio
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress

SLICE_S = 0.004
"""How long the loop waits for the work at a time before it serves its readers."""
SWITCH_INTERVAL_S = 0.0005
"""The interpreter's switch interval while work runs: the longest a thread that wants the
lock waits for another that holds it (the miss a reader waits for, beside an observation
being applied) is this, not the default 5 ms."""


class GiveWay:
    """Counts the work under way in worker threads (``working``) and pauses the loop it
    is attached to while there is any. Thread-safe."""

    def __init__(self, slice_s: float = SLICE_S) -> None:
        self._slice = slice_s
        self._loop: asyncio.AbstractEventLoop | None = None
        self._lock = threading.Lock()
        self._works = 0
        self._done = threading.Event()
        self._done.set()
        self._switch_interval = sys.getswitchinterval()

    def attach(self, loop: asyncio.AbstractEventLoop | None) -> None:
        """The loop to pause (None: none, as when the server stops)."""
        self._loop = loop

    @contextmanager
    def working(self) -> Iterator[None]:
        """Around work the loop waits for, done in a worker thread (never on the loop)."""
        with self._lock:
            self._works += 1
            first = self._works == 1
            if first:
                self._done.clear()
                self._switch_interval = sys.getswitchinterval()
                sys.setswitchinterval(min(SWITCH_INTERVAL_S, self._switch_interval))
        loop = self._loop
        if first and loop is not None:
            with suppress(RuntimeError):  # the loop closed meanwhile: nothing to pause
                loop.call_soon_threadsafe(self._pause)
        try:
            yield
        finally:
            with self._lock:
                self._works -= 1
                if self._works == 0:
                    self._done.set()
                    sys.setswitchinterval(self._switch_interval)

    def _pause(self) -> None:
        """On the loop: wait for the work at most a slice, then again after the loop's
        next iteration while it lasts."""
        if not self._done.wait(self._slice) and self._loop is not None:
            self._loop.call_soon(self._pause)
