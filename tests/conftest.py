"""Suite-wide collection rule: a test that runs against a real ``credalmap serve`` process
(the ``server`` fixture of tests/api/web/conftest.py) is an integration test and counts as
slow, so ``make test-fast`` stays an in-process loop."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if "server" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)
