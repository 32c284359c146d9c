"""What readers read of a map: an immutable view of its newest committed state.

Applying an observation changes the particles in place for tens of milliseconds; a
reader must neither wait for that nor see it half done. So after each change is
committed the writer publishes a ``PublishedMap`` (the map's ``summary()``, copied out of
the particles) and readers take the published one without the map's lock: one attribute
read. A new object per change is also what cached answers are stamped with
(``api.service.cache``). Why: docs/design.md §8.10.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from api.service.errors import Gone, NotFound
from mapping.regions import holders
from mapping.topological_map import MapSummary, RegionSummary, TopologicalMap, gone_message


@dataclass(frozen=True, eq=False)
class PublishedMap:
    """A map's state after its first ``observations`` observations and the language said
    by then. Compared by identity: each publication is a state of its own."""

    map_id: str
    labels: tuple[str, ...]
    observations: int
    summary: MapSummary

    @property
    def regions(self) -> tuple[RegionSummary, ...]:
        return self.summary.regions

    @property
    def poses(self) -> np.ndarray:
        return self.summary.poses

    @property
    def loop_closures(self) -> tuple[tuple[int, int], ...]:
        return self.summary.loop_closures

    def region(self, region_id: int) -> RegionSummary:
        """Region ``region_id``; ``Gone`` (410, naming the regions that hold its poses now)
        when it has none any more, ``NotFound`` when the map never had it."""
        for summary in self.regions:
            if summary.id == region_id:
                return summary
        if region_id in self.summary.moved:
            into = holders(region_id, {r.id for r in self.regions}, self.summary.moved)
            raise Gone(f"map {self.map_id!r}: {gone_message(region_id, into)}", list(into))
        known = [r.id for r in self.regions]
        raise NotFound(f"map {self.map_id!r} has no region {region_id}; regions: {known}")

    def region_of_pose(self, pose: int) -> RegionSummary:
        for summary in self.regions:
            if pose in summary.nodes:
                return summary
        raise NotFound(
            f"map {self.map_id!r} has no pose {pose}; poses: 0..{self.observations - 1}"
        )

    def render_png(self) -> bytes:
        """The most probable map drawn, regions coloured by their label."""
        from mapping.render import render_png  # matplotlib: imported when first drawn

        return render_png(self.labels, self.poses, self.loop_closures, self.regions)


def published(map_id: str, topological_map: TopologicalMap, observations: int
              ) -> PublishedMap:
    return PublishedMap(map_id, topological_map.labels, observations,
                        topological_map.summary())
