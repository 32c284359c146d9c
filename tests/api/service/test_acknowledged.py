"""The acknowledgement records on real files: every write is readable at once (a
crash of the process keeps it), syncs are batched to one per map per interval, and
what was written is synced within the interval and at close."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from api.service.acknowledged import Acknowledged, Acknowledgements


@pytest.fixture
def syncs(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """The times of every ``os.fdatasync`` call (the real call is made too)."""
    times: list[float] = []
    real = os.fdatasync

    def counted(fd: int) -> None:
        real(fd)
        times.append(time.monotonic())

    monkeypatch.setattr(os, "fdatasync", counted)
    return times


def acknowledged(observations: int) -> Acknowledged:
    return Acknowledged("m", "2026-12-21T00:00:00Z", observations, 0)


def test_writes_are_read_back_at_once_and_synced_once_per_interval(
        tmp_path: Path, syncs: list[float]) -> None:
    records = Acknowledgements(tmp_path, sync_interval=0.5)
    try:
        for n in range(200):
            records.record(acknowledged(n))
            # what a process crash would leave: the page cache holds the newest record
            assert records.read(records.path_of("m")) == acknowledged(n)
        written = time.monotonic()
        deadline = written + 5.0
        while (not syncs or syncs[-1] < written) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert syncs[-1] >= written, "the last write was never synced"
        # 200 writes in well under the interval: a few syncs, not one each
        assert len(syncs) <= 3 + int((time.monotonic() - written) / 0.5) + 1
    finally:
        records.close()


def test_close_syncs_what_was_written(tmp_path: Path, syncs: list[float]) -> None:
    records = Acknowledgements(tmp_path, sync_interval=60.0)
    records.record(acknowledged(0))
    records.record(acknowledged(1))  # the background sync of this one may wait a minute
    records.record(acknowledged(2))
    written = time.monotonic()
    records.close()
    assert syncs and syncs[-1] >= written
    assert Acknowledgements(tmp_path).read(records.path_of("m")) == acknowledged(2)


def test_a_forgotten_map_is_not_synced(tmp_path: Path, syncs: list[float]) -> None:
    records = Acknowledgements(tmp_path, sync_interval=60.0)
    records.record(acknowledged(0))
    records.record(acknowledged(1))
    records.forget("m")
    records.sync()  # the descriptor is gone: nothing to sync, and no error
    records.close()
    assert not records.path_of("m").exists()
