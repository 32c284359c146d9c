"""The bundled sample tour, loaded as map ``sample`` on first start so that a fresh
``make run`` answers ``GET /query?q=P(Office | region 3)`` right away.

``tour.json`` is the simulator's default tour (``api.sample.generate`` writes it). Its
observations are in exactly the JSON that ``POST /maps/{id}/observations`` takes, and
they go through the same validation and log, so the sample map is an ordinary map (it
survives restarts, can be deleted, and is rebuilt if deleted); the ground truth beside
them (``truth``) is for scoring and is not sent.
"""

from __future__ import annotations

import json
from pathlib import Path

from api.service.live_maps import MapRegistry
from api.web.bodies import payload_of
from api.web.models import ObservationIn

TOUR_PATH = Path(__file__).parent / "tour.json"


def load_sample_tour(maps: MapRegistry, map_id: str) -> None:
    tour = json.loads(TOUR_PATH.read_text(encoding="utf-8"))
    maps.create(map_id, private=False, seed=int(tour["seed"]))
    for observation in tour["observations"]:
        maps.observe(map_id, payload_of(ObservationIn.model_validate(observation)), image=None)
