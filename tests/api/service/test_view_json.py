"""A map view as JSON: read back equal, views included; malformed views refused."""

from __future__ import annotations

import json

import pytest

from api.service.view_json import view_from_json, view_to_json
from mapping.language import MapView, RegionView, ViewError

VIEW = MapView((RegionView(0, (0.0, 0.1), {"Office": 0.2, "Hallway": 0.8}, 7.5, 0.3, 4),
                RegionView(1, (4.0, -2.0), {"Office": 0.5, "Hallway": 0.5})),
               (1.0, 2.0, -0.5), 0)


def test_a_view_reads_back_equal() -> None:
    assert view_from_json(json.loads(json.dumps(view_to_json(VIEW)))) == VIEW


def test_a_region_without_views_reads_with_none() -> None:
    written = view_to_json(VIEW)
    del written["regions"][0]["views"]
    assert view_from_json(written).regions[0].views == 0


@pytest.mark.parametrize("views", [-1, 2.5, "3", True, None])
def test_views_that_are_no_whole_number_are_refused(views: object) -> None:
    written = view_to_json(VIEW)
    written["regions"][0]["views"] = views
    with pytest.raises(ViewError, match="views"):
        view_from_json(written)
