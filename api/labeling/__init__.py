"""Offline labeling of recorded tours: ``credalmap label`` (docs/design.md §8.8).

A dataset folder or ROS bag goes through perception (or its recorded detections),
credal classification, area segmentation by label continuity and the topological
particle map; out come per-frame labels, the map, per-area metric maps with timings,
and a self-contained HTML report. The per-frame work runs in-process or on a Dask
cluster, and is journalled so that an interrupted run resumes (``pipeline``).
"""

from api.labeling.errors import LabelingError
from api.labeling.pipeline import LabelingOptions, LabelingSummary, label_dataset

__all__ = ["LabelingError", "LabelingOptions", "LabelingSummary", "label_dataset"]
