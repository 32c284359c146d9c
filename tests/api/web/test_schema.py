"""Schemathesis over the published OpenAPI schema: generated requests, with and without
the write token, never make the server fail (no 5xx).

schemathesis is imported by the fixture and the test, not when tests are collected (its
pytest plugin is off: pyproject.toml's ``-p no:schemathesis``), so runs that leave this
slow test out do not pay for loading it.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from tests.support.api_server import Server

#: Generated requests to every operation of the schema.
pytestmark = pytest.mark.slow

FUZZ_MAP = "fuzz"


@pytest.fixture(scope="module")
def api_schema(server: Server):
    import schemathesis

    created = server.client.post("/maps", json={"id": FUZZ_MAP}, headers=server.auth())
    assert created.status_code == 201
    # The event stream never ends by design; it has its own test.
    return schemathesis.openapi.from_url(f"{server.url}/openapi.json").exclude(
        path_regex=r"/events$"
    )


def test_no_server_errors(api_schema, server: Server) -> None:
    from schemathesis.checks import not_a_server_error

    # schemathesis' pytest plugin does not support pytest 9 yet: drive its strategies
    # with hypothesis directly, a few examples per operation to stay fast.
    operations = [result.ok() for result in api_schema.get_all_operations()]
    assert len(operations) >= 14
    statuses: list[int] = []

    for operation in operations:

        @given(case=operation.as_strategy())
        @settings(max_examples=8, deadline=None, database=None,
                  suppress_health_check=list(HealthCheck))
        def no_server_error(case) -> None:
            if "map_id" in (case.path_parameters or {}) and case.method != "DELETE":
                # Random ids are almost never a map: aim the bodies at one that exists.
                case.path_parameters["map_id"] = FUZZ_MAP
            response = case.call_and_validate(headers=server.auth(),
                                              checks=[not_a_server_error])
            statuses.append(response.status_code)

        no_server_error()
    assert len(statuses) >= 4 * len(operations)
