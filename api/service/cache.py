"""Answers of read requests, reused until the map or the ontology they came from changes.

``AnswerCache`` keeps an answer by (map id, normalised request) with a ``Stamp`` of what
it was computed from (the ontology version and the map's published state,
``api.service.published``) and serves it only while the stamp still holds; a miss runs
in a worker thread. Why the stamp suffices: docs/design.md §8.6.
"""

from __future__ import annotations

import asyncio
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from functools import partial
from typing import Any, Generic, TypeVar, cast

import anyio.to_thread

from api.service.live_maps import LiveMap
from api.service.store import MapRecord

Value = TypeVar("Value")
DEFAULT_SIZE = 1024


@dataclass(frozen=True, eq=False)
class Stamp:
    """What an answer was computed from (module docstring): ``published`` is the map's
    published state (None: an answer that reads no map), compared by identity."""

    ontology_version: int
    published: object | None

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Stamp)
                and self.published is other.published
                and self.ontology_version == other.ontology_version)


def stamp_of(live: LiveMap | None, ontology_version: int) -> Stamp:
    """The stamp of the map's state now (``live`` None: an answer that reads no map; a
    map not published yet matches nothing)."""
    if live is None:
        return Stamp(ontology_version, None)
    return Stamp(ontology_version, live.published or object())


@dataclass(frozen=True)
class Computed(Generic[Value]):
    """An answer and the state it was computed from: ``stamp`` names the published state
    that was read, ``live`` the map read (None: an answer that reads no map)."""

    live: LiveMap | None
    stamp: Stamp
    value: Value


class AnswerCache:
    """A bounded LRU of answers, each valid while its ``Stamp`` holds. Thread-safe.

    Keys start with the kind of answer (``("regions", map_id)``), so one key always
    holds one type of value. A service has one (``Services.cache``), as it has one set of
    the maps and ontology the answers describe."""

    def __init__(self, size: int = DEFAULT_SIZE) -> None:
        self._size = size
        self._entries: OrderedDict[Hashable, Computed[Any]] = OrderedDict()
        self._lock = threading.Lock()
        #: Computations under way, by key (touched on the event loop only).
        self._pending: dict[Hashable, asyncio.Future[Computed[Any]]] = {}

    def get(self, key: Hashable, record: MapRecord | None, ontology_version: int
            ) -> Any | None:
        """The answer stored for ``key`` if it is still true for the map whose store
        ``record`` was just read (None: the answer reads no map), else None."""
        with self._lock:
            entry = self._entries.get(key)
            if entry is None:
                return None
            self._entries.move_to_end(key)
        if record is not None and (entry.live is None
                                   or entry.live.record.created != record.created):
            return None  # the map of that id was deleted and created again
        if stamp_of(entry.live, ontology_version) != entry.stamp:
            return None
        return entry.value

    def put(self, key: Hashable, computed: Computed[Any]) -> None:
        with self._lock:
            self._entries[key] = computed
            self._entries.move_to_end(key)
            while len(self._entries) > self._size:
                self._entries.popitem(last=False)

    async def through(self, key: Hashable, record: MapRecord | None, ontology_version: int,
                      compute: Callable[[], Computed[Value]]) -> Value:
        """The stored answer, else ``compute``'s, run in a worker thread (it reads the map
        and runs inference) and stored. A hit never leaves the event loop.

        Misses of one key share one computation: after an observation, every connection
        asking the same query would otherwise recompute it at once. A request that waited
        for a computation started by another takes its answer only if it is still true
        (``get``); else it computes (or waits) again, so it never sees a state older than
        the one in force when it arrived."""
        value = self.get(key, record, ontology_version)
        while value is None:
            pending = self._pending.get(key)
            if pending is None:
                pending = asyncio.ensure_future(anyio.to_thread.run_sync(compute))
                self._pending[key] = pending
                pending.add_done_callback(partial(self._computed, key))
                return cast(Value, (await asyncio.shield(pending)).value)
            await asyncio.wait([pending])
            value = self.get(key, record, ontology_version)
        return cast(Value, value)

    def _computed(self, key: Hashable, pending: asyncio.Future[Computed[Any]]) -> None:
        """On the event loop, when a computation ends: store it, whoever still waits."""
        if self._pending.get(key) is pending:
            del self._pending[key]
        if not pending.cancelled() and pending.exception() is None:
            self.put(key, pending.result())
