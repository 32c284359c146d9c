"""Read-side views of a live map: its JSON state and its regions with credal intervals.

Callers hold the map's lock (``live.lock``) while a view is built, because observations
mutate the particles in place; ``regions_json`` takes it itself.
"""

from __future__ import annotations

from pydantic import TypeAdapter

from api.service.cache import Computed, stamp_of
from api.service.classifier import Classifier
from api.service.live_maps import LiveMap
from api.service.services import Services
from api.web.models import IntervalOut, MapStateOut, PoseOut, RegionOut
from mapping.topological_map import RegionSummary

_REGIONS = TypeAdapter(list[RegionOut])


def region_view(live: LiveMap, summary: RegionSummary, classifier: Classifier) -> RegionOut:
    """A region with its posterior label distribution and, per label, the interval the
    credal classifier gives the region's objects (with their detections' likelihoods)
    under the current ontology."""
    result = classifier.label_intervals(summary.evidence)
    return RegionOut(
        id=summary.id,
        poses=list(summary.nodes),
        objects=dict(summary.objects),
        label=summary.label if summary.label_distribution else None,
        labels=summary.label_distribution,
        intervals={
            label: IntervalOut(lower=lo, upper=hi)
            for label, (lo, hi) in result.intervals.items()
            if label in live.record.labels
        },
    )


def regions_view(live: LiveMap, classifier: Classifier) -> list[RegionOut]:
    return [region_view(live, s, classifier) for s in live.ready().regions()]


def regions_json(services: Services, map_id: str) -> Computed[bytes]:
    """The regions of a map as the JSON body of ``GET /maps/{id}/regions``, stamped with
    the state they were read from (the caller checked access)."""
    live = services.maps.get(map_id)
    version = services.knowledge.current.version
    with live.lock:
        stamp = stamp_of(live, version)
        regions = regions_view(live, services.classifier)
    return Computed(live, stamp, _REGIONS.dump_json(regions))


def state_view(live: LiveMap, classifier: Classifier) -> MapStateOut:
    topological_map = live.ready()
    summaries = topological_map.regions()
    region_of = {node: s.id for s in summaries for node in s.nodes}
    poses = [
        PoseOut(index=i, x=float(x), y=float(y), theta=float(t), region=region_of.get(i))
        for i, (x, y, t) in enumerate(topological_map.poses())
    ]
    odometry_edges = [(i, i + 1) for i in range(len(poses) - 1)]
    return MapStateOut(
        id=live.record.id,
        created=live.record.created,
        private=live.record.private,
        observations=live.observations,
        poses=poses,
        edges=odometry_edges + [(a, b) for a, b in topological_map.loop_closures()],
        regions=[region_view(live, s, classifier) for s in summaries],
    )
