"""Accuracy of a labelled tour against the ground truth it carries (``mapping.metrics``).

Only computed when every labelled frame has truth; a recording with truth on some
frames only would give numbers about an unknown subset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mapping import metrics
from mapping.frame import Frame
from mapping.posterior import most_probable_label
from mapping.topological_map import TopologicalMap


def accuracy(topological_map: TopologicalMap, frames: Sequence[Frame]) -> dict[str, float] | None:
    """Label accuracy, segmentation Jaccard, mass on the true topology (and ATE when the
    truth has poses); None without ground truth. ``frames`` are the map's nodes."""
    truths = [f.truth for f in frames if f.truth is not None]
    if not frames or len(truths) != len(frames):
        return None
    predicted = [most_probable_label(topological_map.pose_label_distribution(i))
                 for i in range(len(frames))]
    scores = {
        "label_accuracy": metrics.label_accuracy(predicted, [t.label for t in truths]),
        "segmentation_jaccard": metrics.region_jaccard(
            [r.nodes for r in topological_map.regions()], [t.region for t in truths]),
        "topology_mass": topological_map.topology_mass().get(metrics.true_topology(frames),
                                                             0.0),
        "topological_accuracy": metrics.topological_accuracy(
            topological_map.map_topology(), metrics.true_topology(frames)),
    }
    if all(t.pose is not None for t in truths):
        scores["ate_m"] = metrics.absolute_trajectory_error(
            topological_map.poses(), np.array([t.pose for t in truths]))
    return scores
