"""Where the distributable work runs: in this process, or on a Dask cluster.

Both executors offer the same two operations: ``unordered`` (batches of frames through
a function with a shared context, results as they complete, with a bounded number of
batches in flight so a long recording never sits in memory at once) and ``map`` (a
function over a few items, results in order; used for per-area pose graphs). The
pipeline does not care which one it has, which is what keeps the outputs the same.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Iterator
from itertools import islice
from typing import Any, Protocol, TypeVar

from api.labeling.errors import LabelingError

T = TypeVar("T")
R = TypeVar("R")
BATCHES_IN_FLIGHT_PER_WORKER = 2
CONNECT_TIMEOUT = "10s"


class Executor(Protocol):
    workers: int
    description: str

    def unordered(
        self, function: Callable[[Any, T], R], context: Any, batches: Iterable[T]
    ) -> Iterator[R]: ...

    def map(self, function: Callable[[T], R], items: list[T]) -> list[R]: ...

    def close(self) -> None: ...


class LocalExecutor:
    """Everything in the calling process, one batch after another."""

    workers = 1
    description = "in-process"

    def unordered(
        self, function: Callable[[Any, T], R], context: Any, batches: Iterable[T]
    ) -> Iterator[R]:
        for batch in batches:
            yield function(context, batch)

    def map(self, function: Callable[[T], R], items: list[T]) -> list[R]:
        return [function(item) for item in items]

    def close(self) -> None:
        pass


class DaskExecutor:
    """A Dask client: of a new ``LocalCluster`` of ``workers`` single-threaded workers,
    or of the existing scheduler at ``scheduler`` (``tcp://host:port``)."""

    def __init__(
        self, workers: int | None = None, scheduler: str | None = None, processes: bool = True
    ) -> None:
        from distributed import Client, LocalCluster

        self._cluster = None
        try:
            if scheduler is not None:
                self.client = Client(scheduler, timeout=CONNECT_TIMEOUT)
                self.description = f"Dask scheduler {scheduler}"
            else:
                self._cluster = LocalCluster(
                    n_workers=workers or 1, threads_per_worker=1, processes=processes,
                    dashboard_address=None, silence_logs=logging.ERROR,
                )
                self.client = Client(self._cluster)
                kind = "processes" if processes else "threads"
                self.description = f"Dask LocalCluster of {workers or 1} worker {kind}"
        except (OSError, TimeoutError) as error:
            self.close()
            raise LabelingError(f"cannot reach the Dask scheduler {scheduler}: {error}"
                                ) from error
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def unordered(
        self, function: Callable[[Any, T], R], context: Any, batches: Iterable[T]
    ) -> Iterator[R]:
        from distributed import as_completed

        shared = self.client.scatter(context, broadcast=True)
        pending = iter(batches)
        limit = BATCHES_IN_FLIGHT_PER_WORKER * self.workers
        first = [self.client.submit(function, shared, b, pure=False)
                 for b in islice(pending, limit)]
        running = as_completed(first)
        for future in running:
            result = future.result()
            future.release()
            for batch in islice(pending, 1):
                running.add(self.client.submit(function, shared, batch, pure=False))
            yield result

    def map(self, function: Callable[[T], R], items: list[T]) -> list[R]:
        futures = self.client.map(function, items, pure=False)
        return self.client.gather(futures)

    def close(self) -> None:
        if getattr(self, "client", None) is not None:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(
    workers: int | None, scheduler: str | None, processes: bool = True
) -> Executor:
    """In-process without ``workers`` and ``scheduler``; otherwise Dask."""
    if workers is not None and workers < 1:
        raise LabelingError(f"--workers must be at least 1, got {workers}")
    if workers is None and scheduler is None:
        return LocalExecutor()
    return DaskExecutor(workers, scheduler, processes)
