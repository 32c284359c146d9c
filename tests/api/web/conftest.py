"""The HTTP tests' server: a real ``credalmap serve`` process (tests/support/api_server.py)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.support.api_server import Server, running


@pytest.fixture(scope="module")
def server(request: pytest.FixtureRequest,
           tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One server for the module's tests, with an empty data directory of its own.

    A module that wants the bundled sample tour loaded says
    ``pytestmark = pytest.mark.server(sample=True)``; the marker's keywords are
    :class:`Server`'s (``sample``, ``watch_interval``, ``env``).
    """
    marker = request.node.get_closest_marker("server")
    options = marker.kwargs if marker else {}
    folder = tmp_path_factory.mktemp(request.module.__name__.rpartition(".")[2])
    with running(Server(folder / "data", **options)) as srv:
        yield srv
