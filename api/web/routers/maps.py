"""``/maps``: create, list, read, delete maps; feed them observations; follow them live."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import AsyncIterator, Callable
from typing import Annotated

from fastapi import APIRouter, Depends, File, Form, Request, Response, UploadFile
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from api.service.cache import Computed
from api.service.errors import NotFound
from api.service.limits import MAX_ANGLE, MAX_DISTANCE, MAX_TEXT
from api.service.services import Services
from api.service.store import MapRecord
from api.web.bodies import payload_of
from api.web.deps import (
    MapId,
    ServicesDep,
    is_writer,
    require_map_reader,
    require_writer,
)
from api.web.errors import JSON_BODY_ERRORS, READ_ERRORS, WRITE_ERRORS, errors
from api.web.map_views import regions_json, state_json
from api.web.models import (
    Detection,
    MapCreatedOut,
    MapCreateIn,
    MapOut,
    MapStateOut,
    ObservationBatchIn,
    ObservationBatchOut,
    ObservationIn,
    ObservationOut,
    Pose2D,
    RegionOut,
)
from api.web.routing import TokenFirstRoute
from mapping.regions import RegionChange

router = APIRouter(prefix="/maps", tags=["maps"], route_class=TokenFirstRoute)
#: Matplotlib's pyplot is not thread-safe: one rendering at a time.
_RENDER_LOCK = threading.Lock()
EVENT_POLL_SECONDS = 0.25
KEEPALIVE_SECONDS = 15.0


def _map_out(record: MapRecord) -> MapOut:
    return MapOut(id=record.id, created=record.created, private=record.private,
                  observations=record.observations)


@router.post("", status_code=201, response_model=MapCreatedOut,
             dependencies=[Depends(require_writer)],
             responses={**errors(409), **WRITE_ERRORS, **JSON_BODY_ERRORS})
def create_map(body: MapCreateIn, services: ServicesDep) -> MapCreatedOut:
    """Create an empty map. A private map's read token is in the answer, and only there."""
    record, token = services.maps.create(body.id, private=body.private, seed=body.seed)
    return MapCreatedOut(**_map_out(record).model_dump(), read_token=token)


@router.get("", response_model=list[MapOut])
def list_maps(request: Request, services: ServicesDep) -> list[MapOut]:
    """Public maps; private ones too for the holder of the write token."""
    writer = is_writer(request)
    return [_map_out(r) for r in services.store.list_maps() if writer or not r.private]


# Declared before /{map_id} so that "sample.png" is not read as a map id.
@router.get("/{map_id:map_id}.png", response_class=Response,
            responses={200: {"content": {"image/png": {}}}, **READ_ERRORS})
def map_png(map_id: MapId, request: Request, services: ServicesDep) -> Response:
    """The most probable map drawn as a PNG (regions coloured by their label)."""
    record = services.maps.record(map_id)
    require_map_reader(request, map_id, record.read_token_hash)
    _, view = services.maps.published(map_id)
    with _RENDER_LOCK:
        png = view.render_png()
    return Response(png, media_type="image/png")


@router.get("/{map_id:map_id}", response_model=MapStateOut, responses=READ_ERRORS)
async def get_map(map_id: MapId, request: Request, services: ServicesDep) -> Response:
    """Poses of the most probable map, its edges, and its regions (kept like
    ``/regions``)."""
    return await _kept_json("map", map_id, request, services, state_json)


@router.delete("/{map_id:map_id}", status_code=204, response_class=Response,
               dependencies=[Depends(require_writer)], responses={**errors(404), **WRITE_ERRORS})
def delete_map(map_id: MapId, services: ServicesDep) -> Response:
    """Delete a map and its whole log."""
    services.maps.delete(map_id)
    return Response(status_code=204)


@router.get("/{map_id:map_id}/regions", response_model=list[RegionOut], responses=READ_ERRORS)
async def get_regions(map_id: MapId, request: Request, services: ServicesDep) -> Response:
    """Every region: posterior label distribution and credal intervals of its labels.

    Kept (``api.service.cache``) until the map or the ontology changes: a repeated read is served
    on the event loop without touching the particles."""
    return await _kept_json("regions", map_id, request, services, regions_json)


async def _kept_json(kind: str, map_id: str, request: Request, services: Services,
                     compute: Callable[[Services, str], Computed[bytes]]) -> Response:
    """A JSON view of a readable map, from the answer cache or computed and kept."""
    record = services.maps.record(map_id)
    require_map_reader(request, map_id, record.read_token_hash)
    body: bytes = await services.cache.through(
        (kind, map_id), record, services.knowledge.current.version,
        lambda: compute(services, map_id),
    )
    return Response(body, media_type="application/json")


@router.post("/{map_id:map_id}/observations", status_code=201, response_model=ObservationOut,
             dependencies=[Depends(require_writer)],
             responses={**errors(404), **WRITE_ERRORS, **JSON_BODY_ERRORS})
async def add_observation(map_id: MapId, body: ObservationIn, services: ServicesDep
                          ) -> ObservationOut:
    """Add one stop of the robot. It is committed to the store before this answers.
    (A coroutine that applies the stop in a worker thread: the answer is then checked
    on the event loop, not in a second trip through the thread pool.)"""
    def observe() -> ObservationOut:
        accepted = services.maps.observe(map_id, payload_of(body), image=None)
        return ObservationOut(map=map_id, pose=accepted.pose,
                              observations=accepted.observations, region=accepted.region)

    return await run_in_threadpool(observe)


@router.post("/{map_id:map_id}/observations/batch", status_code=201,
             response_model=ObservationBatchOut, dependencies=[Depends(require_writer)],
             responses={**errors(404), **WRITE_ERRORS, **JSON_BODY_ERRORS})
async def add_observations(map_id: MapId, body: ObservationBatchIn, services: ServicesDep
                           ) -> ObservationBatchOut:
    """Add several stops in the order the robot made them (a backlog: a robot back on the
    network, a recorded tour), committed to the store together before this answers, at
    the cost of one request. A check any stop fails refuses the whole batch before anything is
    written; a stop the map's own step refuses (an ill-posed pose graph) ends the batch
    there, the stops before it kept, and the refusal says which."""
    def observe() -> ObservationBatchOut:
        accepted = services.maps.observe_batch(
            map_id, [(payload_of(observation), None) for observation in body.observations])
        return ObservationBatchOut(
            map=map_id, observations=accepted[-1].observations,
            accepted=[ObservationOut(map=map_id, pose=a.pose, observations=a.observations,
                                     region=a.region) for a in accepted])

    return await run_in_threadpool(observe)


@router.post("/{map_id:map_id}/observations/image", status_code=201, response_model=ObservationOut,
             dependencies=[Depends(require_writer)],
             responses={**errors(400, 404), **WRITE_ERRORS})
def add_image_observation(
    map_id: MapId,
    services: ServicesDep,
    image: Annotated[UploadFile, File(description="the camera frame at this stop")],
    x: Annotated[float, Form(ge=-MAX_DISTANCE, le=MAX_DISTANCE, allow_inf_nan=False)],
    y: Annotated[float, Form(ge=-MAX_DISTANCE, le=MAX_DISTANCE, allow_inf_nan=False)],
    theta: Annotated[float, Form(ge=-MAX_ANGLE, le=MAX_ANGLE, allow_inf_nan=False)],
    label_text: Annotated[str | None, Form(max_length=MAX_TEXT)] = None,
) -> ObservationOut:
    """Add a stop from its image: objects are detected with the service's template library,
    each with its confidence as a likelihood (a doubtful detection moves the map less);
    the image is kept in the log."""
    services.maps.record(map_id)  # 404 before the detector runs
    data = image.file.read()
    detected = services.vision.detect(services.vision.service_library(), data)
    detections = [Detection(label=d.label, likelihood=d.likelihood) for d in detected]
    body = ObservationIn(odometry=Pose2D(x=x, y=y, theta=theta), detections=detections,
                         label_text=label_text)
    accepted = services.maps.observe(map_id, payload_of(body), image=data,
                                     objects_named="the objects detected in this image")
    return ObservationOut(map=map_id, pose=accepted.pose, observations=accepted.observations,
                          region=accepted.region)


@router.get("/{map_id:map_id}/events", response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {}}}, **READ_ERRORS})
async def map_events(map_id: MapId, request: Request, services: ServicesDep
                     ) -> StreamingResponse:
    """Server-Sent Events: a ``map`` event with the observation count whenever it changes
    (and once at the start); a ``regions`` event after it when regions lost poses at the
    new observations (``{"changes": [{"observations", "region", "into", "gone"}]}``: region
    ``region`` lost poses to the regions ``into`` at observation ``observations``, and
    ``gone`` says it has none left, so ``P(C | region N)`` for it answers 410);
    ``deleted`` when the map goes away."""
    record = await run_in_threadpool(services.maps.record, map_id)
    require_map_reader(request, map_id, record.read_token_hash)
    return StreamingResponse(
        _event_stream(map_id, request, services),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )


def _changes_json(changes: list[RegionChange]) -> dict[str, object]:
    return {"changes": [{"observations": c.observations, "region": c.region,
                         "into": list(c.into), "gone": c.gone} for c in changes]}


async def _event_stream(map_id: str, request: Request, services: Services
                        ) -> AsyncIterator[str]:
    last_count: int | None = None
    quiet = 0.0
    while not await request.is_disconnected():
        try:
            record = await run_in_threadpool(services.maps.record, map_id)
        except NotFound:
            yield "event: deleted\ndata: {}\n\n"
            return
        if record.observations != last_count:
            since, last_count = last_count, record.observations
            quiet = 0.0
            yield f"event: map\ndata: {json.dumps({'observations': last_count})}\n\n"
            if since is not None:
                changes = await run_in_threadpool(services.maps.region_changes, map_id, since)
                if changes:
                    yield f"event: regions\ndata: {json.dumps(_changes_json(changes))}\n\n"
        elif quiet >= KEEPALIVE_SECONDS:
            quiet = 0.0
            yield ": keep-alive\n\n"
        await asyncio.sleep(EVENT_POLL_SECONDS)
        quiet += EVENT_POLL_SECONDS
