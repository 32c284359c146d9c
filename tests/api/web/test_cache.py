"""The answer cache of ``GET /query`` and ``GET /maps/{id}/regions`` (``api.service.cache``).

The app runs in-process behind httpx's ASGI transport, so a test can count how often an
answer is really computed (the router's ``answer`` / ``regions_json``, wrapped). Every
answer, cached or fresh, is checked against the credal classifier called directly on the
region's objects under the ontology in force: a cache that served a stale answer after an
observation, a description, a new ontology or a deleted map fails here.
"""

from __future__ import annotations

import asyncio
import dataclasses
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any

import httpx
import pytest

import ontology
from api.service import answers
from api.service.settings import Settings
from api.web import map_views
from api.web.app import create_app
from api.web.routers import maps as maps_router
from api.web.routers import query as query_router
from credal.classify import classify
from credal.objects import ObjectEvidence
from ontology.model import Ontology
from tests.support.region_evidence import robust_evidence

pytestmark = pytest.mark.anyio

QUERY = "P(Office | region 0) map cached"
#: The same query written differently: the cache key is the parsed query, not the text.
RESPACED = "  P( Office|region 0 )  map cached "
#: Cabinet made likelier among interior objects: the Office interval of a region that
#: has seen no cabinet moves.
EDIT = ("P(Cabinet | InteriorObject and OfficeObject) in [0.2, 0.8]",
        "P(Cabinet | InteriorObject and OfficeObject) in [0.6, 0.9]")


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


class Counter:
    """Wraps a function and counts its calls."""

    def __init__(self, function: Callable[..., Any]) -> None:
        self.function = function
        self.calls = 0

    def __call__(self, *args: Any) -> Any:
        self.calls += 1
        return self.function(*args)


@dataclasses.dataclass
class Service:
    client: httpx.AsyncClient
    token: str
    answers: Counter
    regions: Counter

    @property
    def auth(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}

    async def query(self, text: str = QUERY) -> dict[str, Any]:
        response = await self.client.get("/query", params={"q": text})
        assert response.status_code == 200, response.text
        return response.json()

    async def region_objects(self, map_id: str = "cached", region: int = 0) -> dict[str, int]:
        response = await self.client.get(f"/maps/{map_id}/regions")
        assert response.status_code == 200, response.text
        [found] = [r for r in response.json() if r["id"] == region]
        return {k: v for k, v in found["objects"].items() if v > 0}

    async def observe(self, x: float, objects: dict[str, int], map_id: str = "cached") -> None:
        body = {"odometry": {"x": x, "y": 0.0, "theta": 0.0}, "objects": objects}
        response = await self.client.post(f"/maps/{map_id}/observations", json=body,
                                          headers=self.auth)
        assert response.status_code == 201, response.text

    async def new_map(self, map_id: str = "cached") -> None:
        response = await self.client.post("/maps", json={"id": map_id}, headers=self.auth)
        assert response.status_code == 201, response.text


@pytest.fixture
async def service(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> AsyncIterator[Service]:
    answers_counter = Counter(answers.answer)
    regions_counter = Counter(map_views.regions_json)
    monkeypatch.setattr(query_router, "answer", answers_counter)
    monkeypatch.setattr(maps_router, "regions_json", regions_counter)
    app = create_app(Settings(data_dir=tmp_path / "data", load_sample=False))
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
        service = Service(client, app.state.services.write_token, answers_counter, regions_counter)
        await service.new_map()
        await service.observe(0.0, {"Chair": 1, "Table": 1})
        yield service
    app.state.services.close()


def office(current: Ontology, objects: dict[str, int] | list[ObjectEvidence]
           ) -> tuple[float, float]:
    """The oracle: the credal classifier called directly."""
    return classify(current, objects).intervals["Office"]


def interval(answer: dict[str, Any]) -> tuple[float, float]:
    return answer["lower"], answer["upper"]


async def test_a_repeated_query_is_answered_from_the_cache(service: Service) -> None:
    first = await service.query()
    assert service.answers.calls == 1
    again = await service.query()
    respaced = await service.query(RESPACED)
    assert service.answers.calls == 1
    assert again == first
    assert respaced == first | {"query": RESPACED.strip()}
    expected = office(ontology.default_ontology(), await service.region_objects())
    assert interval(first) == pytest.approx(expected, abs=1e-12)
    other = await service.query("P(Office | objects Chair=1)")  # another key: computed
    assert service.answers.calls == 2
    assert interval(other) == pytest.approx(
        office(ontology.default_ontology(), {"Chair": 1}), abs=1e-12)


async def test_a_new_observation_invalidates_the_answer(service: Service) -> None:
    before = await service.query()
    await service.observe(0.2, {"Monitor": 1, "Cabinet": 1})  # the same place, more seen
    objects = await service.region_objects()
    assert objects == {"Chair": 1, "Table": 1, "Monitor": 1, "Cabinet": 1}
    after = await service.query()
    assert service.answers.calls == 2
    expected = office(ontology.default_ontology(),
                      robust_evidence([{"Chair": 1, "Table": 1}, {"Monitor": 1, "Cabinet": 1}]))
    assert interval(after) == pytest.approx(expected, abs=1e-12)
    assert interval(after) != pytest.approx(interval(before), abs=1e-3)
    await service.query()
    assert service.answers.calls == 2


async def test_a_new_ontology_version_invalidates_the_answer(service: Service) -> None:
    before = await service.query()
    old_text = (await service.client.get("/ontology")).text
    assert EDIT[0] in old_text
    new_text = old_text.replace(*EDIT)
    put = await service.client.put("/ontology", content=new_text.encode(),
                                   headers=service.auth | {"Content-Type": "text/plain"})
    assert put.status_code == 200, put.text
    after = await service.query()
    assert service.answers.calls == 2
    assert after["ontology_version"] == before["ontology_version"] + 1
    expected = office(ontology.parse(new_text), await service.region_objects())
    assert interval(after) == pytest.approx(expected, abs=1e-12)
    assert interval(after) != pytest.approx(interval(before), abs=1e-3)


async def test_a_description_invalidates_the_answer(service: Service) -> None:
    before = await service.query()
    said = await service.client.post("/maps/cached/descriptions",
                                     json={"text": "this is the office"}, headers=service.auth)
    assert said.status_code == 201, said.text
    after = await service.query()
    assert service.answers.calls == 2
    assert after["posterior"] > before["posterior"] + 0.05  # the map now leans to Office
    [region] = [r for r in said.json()["regions"] if r["id"] == 0]
    assert after["posterior"] == pytest.approx(region["labels"]["Office"], abs=1e-12)


async def test_a_deleted_map_is_not_answered_from_the_cache(service: Service) -> None:
    await service.query()
    deleted = await service.client.delete("/maps/cached", headers=service.auth)
    assert deleted.status_code == 204
    gone = await service.client.get("/query", params={"q": QUERY})
    assert gone.status_code == 404, gone.text
    await service.new_map()  # the same id, a new map with other objects
    await service.observe(0.0, {"Board": 1, "Chair": 3})
    again = await service.query()
    expected = office(ontology.default_ontology(), {"Board": 1, "Chair": 3})
    assert interval(again) == pytest.approx(expected, abs=1e-12)


async def test_regions_are_cached_until_the_map_changes(service: Service) -> None:
    first = (await service.client.get("/maps/cached/regions")).json()
    again = (await service.client.get("/maps/cached/regions")).json()
    assert again == first and service.regions.calls == 1
    await service.observe(0.2, {"Monitor": 2})
    changed = (await service.client.get("/maps/cached/regions")).json()
    assert service.regions.calls == 2
    assert changed[0]["objects"]["Monitor"] == 2
    state = (await service.client.get("/maps/cached")).json()  # uncached view, same map
    assert changed == state["regions"]


async def test_concurrent_misses_share_one_computation(service: Service) -> None:
    await service.query()
    await service.observe(0.2, {"Monitor": 1, "Cabinet": 1})
    answers = await asyncio.gather(*(service.query() for _ in range(8)))
    assert service.answers.calls == 2
    assert all(a == answers[0] for a in answers)
    expected = office(ontology.default_ontology(),
                      robust_evidence([{"Chair": 1, "Table": 1}, {"Monitor": 1, "Cabinet": 1}]))
    assert interval(answers[0]) == pytest.approx(expected, abs=1e-12)
