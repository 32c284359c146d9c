"""Read-side views of a map: its JSON state and its regions with credal intervals.

Built from the map's published state (``api.service.published``), which no writer
changes, so no lock is held while a view is built.
"""

from __future__ import annotations

from pydantic import TypeAdapter

from api.service.cache import Computed, Stamp
from api.service.classifier import Classifier
from api.service.published import PublishedMap
from api.service.services import Services
from api.service.store import MapRecord
from api.web.models import IntervalOut, MapStateOut, PoseOut, RegionOut
from mapping.topological_map import RegionSummary

_REGIONS = TypeAdapter(list[RegionOut])


def region_view(labels: tuple[str, ...], summary: RegionSummary, classifier: Classifier
                ) -> RegionOut:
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
            if label in labels
        },
    )


def regions_view(view: PublishedMap, classifier: Classifier) -> list[RegionOut]:
    return [region_view(view.labels, s, classifier) for s in view.regions]


def regions_json(services: Services, map_id: str) -> Computed[bytes]:
    """The regions of a map as the JSON body of ``GET /maps/{id}/regions``, stamped with
    the state they were read from (the caller checked access)."""
    live, view = services.maps.published(map_id)
    version = services.knowledge.current.version
    regions = regions_view(view, services.classifier)
    return Computed(live, Stamp(version, view), _REGIONS.dump_json(regions))


def state_json(services: Services, map_id: str) -> Computed[bytes]:
    """The JSON body of ``GET /maps/{id}``, stamped like ``regions_json``."""
    live, view = services.maps.published(map_id)
    version = services.knowledge.current.version
    body = state_view(live.record, view, services.classifier).model_dump_json()
    return Computed(live, Stamp(version, view), body.encode())


def state_view(record: MapRecord, view: PublishedMap, classifier: Classifier) -> MapStateOut:
    summaries = view.regions
    region_of = {node: s.id for s in summaries for node in s.nodes}
    poses = [
        PoseOut(index=i, x=float(x), y=float(y), theta=float(t), region=region_of.get(i))
        for i, (x, y, t) in enumerate(view.poses.tolist())
    ]
    odometry_edges = [(i, i + 1) for i in range(len(poses) - 1)]
    return MapStateOut(
        id=record.id,
        created=record.created,
        private=record.private,
        observations=view.observations,
        poses=poses,
        edges=odometry_edges + [(a, b) for a, b in view.loop_closures],
        regions=[region_view(view.labels, s, classifier) for s in summaries],
    )
