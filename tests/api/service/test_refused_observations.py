"""An observation is committed while the map steps (``MapRegistry._apply_logged``); one the
map then refuses is deleted from the log again before the refusal is answered. On a real
SQLite file: the refusal leaves nothing, and a process killed (SIGKILL) between the
commit and that delete leaves the row last in the log, where the next start drops it, so
it is never replayed as accepted and nothing counts it as lost."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from api.service.errors import BadRequest
from api.service.services import Services
from api.service.settings import Settings
from api.web.bodies import payload_of
from api.web.models import ObservationIn
from tests.support import ROOT

ACCEPTED = 3
"""Observations each test's map takes before the refused one."""


def services(data: Path) -> Services:
    return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False))


def stop(i: int) -> dict[str, Any]:
    body = ObservationIn.model_validate({
        "odometry": {"x": 2.0 * i, "y": 0.0, "theta": 0.0},
        "objects": {"Chair": 2, "Table": 1} if i % 2 else {"Door": 1, "Sign": 1}})
    return payload_of(body)


def refused_stop() -> dict[str, Any]:
    """A stop whose measurement the map's own checks refuse (zero sigmas): the service's
    checks before the log let it through, so it is committed first."""
    payload = stop(ACCEPTED)
    payload["relative"] = [{"target": 0, "pose": [6.0, 0.0, 0.0], "sigmas": [0.0, 0.0, 0.0]}]
    return payload


def logged(data: Path) -> list[int]:
    with sqlite3.connect(data / "credalmap.sqlite3") as db:
        return [seq for (seq,) in db.execute(
            "SELECT seq FROM observations WHERE map_id = 'm' ORDER BY seq")]


def accepted_map(data: Path) -> None:
    opened = services(data)
    try:
        opened.maps.create("m", private=False, seed=3)
        for i in range(ACCEPTED):
            opened.maps.observe("m", stop(i), image=None)
    finally:
        opened.close()


def reference_state(tmp_path: Path) -> dict[str, object]:
    """The map fed the accepted stops and the next one, never the refused one."""
    data = tmp_path / "reference"
    accepted_map(data)
    opened = services(data)
    try:
        opened.maps.observe("m", stop(ACCEPTED + 1), image=None)
        return opened.maps.get("m").ready().to_json()
    finally:
        opened.close()


def test_a_refused_observation_is_taken_back_from_the_log(tmp_path: Path) -> None:
    data = tmp_path / "data"
    accepted_map(data)
    opened = services(data)
    withdrawn: list[int] = []
    withdraw = opened.store.withdraw_observation

    def withdraw_seen(map_id: str, seq: int) -> None:
        withdrawn.append(seq)
        withdraw(map_id, seq)

    opened.store.withdraw_observation = withdraw_seen  # type: ignore[method-assign]
    try:
        with pytest.raises(BadRequest, match="sigmas"):
            opened.maps.observe("m", refused_stop(), image=None)
        assert withdrawn == [ACCEPTED]  # it was committed, then deleted
        assert logged(data) == list(range(ACCEPTED))
        accepted = opened.maps.observe("m", stop(ACCEPTED + 1), image=None)
        assert (accepted.pose, accepted.observations) == (ACCEPTED, ACCEPTED + 1)
    finally:
        opened.close()
    opened = services(data)
    try:
        assert opened.maps.get("m").ready().to_json() == reference_state(tmp_path)
        assert opened.store.damage() == []
    finally:
        opened.close()


KILLED_BEFORE_THE_DELETE = """
import os, signal, sys
from pathlib import Path
from api.service.store import Store
from tests.api.service.test_refused_observations import refused_stop, services

Store.withdraw_observation = lambda *_: os.kill(os.getpid(), signal.SIGKILL)
opened = services(Path(sys.argv[1]))
opened.maps.observe("m", refused_stop(), image=None)
"""


@pytest.mark.slow
def test_a_kill_between_the_commit_and_its_take_back_never_replays_the_refused_row(
        tmp_path: Path) -> None:
    data = tmp_path / "data"
    accepted_map(data)
    env = {k: v for k, v in os.environ.items() if not k.startswith("CREDALMAP_")}
    env["PYTHONPATH"] = str(ROOT)
    killed = subprocess.run([sys.executable, "-c", KILLED_BEFORE_THE_DELETE, str(data)],
                            env=env, cwd=ROOT, capture_output=True, timeout=120)
    assert killed.returncode == -9, killed.stderr.decode()
    assert logged(data) == list(range(ACCEPTED + 1))  # the refused row is on disk
    opened = services(data)
    try:
        live = opened.maps.get("m")
        assert live.observations == ACCEPTED
        assert logged(data) == list(range(ACCEPTED))
        accepted = opened.maps.observe("m", stop(ACCEPTED + 1), image=None)
        assert accepted.pose == ACCEPTED
        assert live.ready().to_json() == reference_state(tmp_path)
    finally:
        opened.close()
    opened = services(data)  # the acknowledgement record counts what the store holds
    try:
        assert opened.maps.get("m").observations == ACCEPTED + 1
        assert opened.store.damage() == []
    finally:
        opened.close()
