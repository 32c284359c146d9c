"""Reader and writer of ``MapView`` as plain JSON types, for the language model's inputs.

A view is all the language model reads of a map, so the views it was called with (kept
by ``api.service.map_language``) are enough to rebuild its state without the map states they
came from. Floats go through Python's shortest round-tripping repr, so a view read back is
equal, bit for bit, to the one written; a region without ``views`` reads with none.
``MapView`` validates itself on construction; anything else malformed raises ``ViewError``
naming the field.
"""

from __future__ import annotations

from typing import Any

from mapping.language import MapView, RegionView, ViewError


def view_to_json(view: MapView) -> dict[str, Any]:
    return {
        "regions": [
            {"id": r.id, "position": list(r.position),
             "label_distribution": dict(r.label_distribution), "strength": r.strength,
             "heading": r.heading, "views": r.views}
            for r in view.regions
        ],
        "pose": list(view.pose),
        "current_region": view.current_region,
    }


def view_from_json(item: dict[str, Any]) -> MapView:
    """The view ``view_to_json`` wrote; ``ViewError`` for anything malformed."""
    try:
        regions = tuple(
            RegionView(int(r["id"]), (float(r["position"][0]), float(r["position"][1])),
                       {str(k): float(v) for k, v in r["label_distribution"].items()},
                       float(r["strength"]),
                       None if r["heading"] is None else float(r["heading"]),
                       _views(r.get("views", 0)))
            for r in item["regions"]
        )
        pose = tuple(float(v) for v in item["pose"])
        current = int(item["current_region"])
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as error:
        raise ViewError(f"malformed map view: {type(error).__name__}: {error}") from error
    if len(pose) != 3:
        raise ViewError(f"malformed map view: a pose is (x, y, theta), got {pose}")
    return MapView(regions, pose, current)


def _views(value: Any) -> int:
    """A region's views, a JSON whole number, else ``ViewError``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ViewError(f"malformed map view: a region's views are a whole number, "
                        f"got {value!r}")
    return value
