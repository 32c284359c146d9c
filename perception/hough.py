"""Hough voting of matches for a template's pose, before RANSAC (Lowe 2004, section 7.3).

Every match predicts the template's centre, scale and rotation in the frame; votes in
coarse pose bins (two nearest bins per dimension) group each instance's matches, so that
RANSAC on a group sees mostly inliers. The bins and why: docs/design.md §4.2.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np


@dataclass(frozen=True)
class HoughParams:
    scale_bin: float = 1.0
    """Width of a scale bin in log2 units (1: a factor 2)."""
    angle_bin: float = 30.0
    """Width of a rotation bin in degrees; must divide 360."""
    location_bin: float = 0.25
    """Width of a location bin as a fraction of the template's larger side times the
    scale of the bin."""


@dataclass(frozen=True, eq=False)
class MatchedKeypoints:
    """Matches of one template, aligned arrays: frame keypoints, then template keypoints."""

    frame_points: np.ndarray
    frame_sizes: np.ndarray
    frame_angles: np.ndarray
    template_points: np.ndarray
    template_sizes: np.ndarray
    template_angles: np.ndarray

    def __len__(self) -> int:
        return len(self.frame_points)


def pose_clusters(
    matches: MatchedKeypoints,
    template_size: tuple[int, int],
    min_votes: int,
    params: HoughParams,
) -> list[np.ndarray]:
    """Groups of match indices that agree on a pose, largest first; only groups of at
    least ``min_votes`` matches. Groups of neighbouring bins overlap."""
    if len(matches) < min_votes:
        return []
    width, height = template_size
    centre = np.array([(width - 1) / 2, (height - 1) / 2])
    scale = matches.frame_sizes / matches.template_sizes
    turn = np.deg2rad(matches.frame_angles - matches.template_angles)
    offset = centre - matches.template_points  # template centre seen from the keypoint
    cos, sin = np.cos(turn), np.sin(turn)
    predicted = matches.frame_points + scale[:, None] * np.column_stack(
        [cos * offset[:, 0] - sin * offset[:, 1], sin * offset[:, 0] + cos * offset[:, 1]]
    )
    scale_coord = np.log2(scale) / params.scale_bin
    angle_coord = np.mod(np.rad2deg(turn), 360.0) / params.angle_bin
    angle_bins = round(360.0 / params.angle_bin)
    # The two nearest bins per dimension: offsets (ds, da, dx, dy) in {0, 1}^4, one row
    # of ``votes`` per offset, all computed at once. The location grid depends on the
    # scale bin, hence the (2, n) arrays indexed by ds.
    ds, da, dx, dy = np.array(list(product((0, 1), repeat=4))).T[:, :, None]
    scale_index = np.floor(scale_coord - 0.5).astype(np.int64) + np.array([[0], [1]])
    bin_scale = 2.0 ** ((scale_index + 0.5) * params.scale_bin)
    cell = params.location_bin * max(width, height) * bin_scale
    x_index = np.floor(predicted[:, 0] / cell - 0.5).astype(np.int64)
    y_index = np.floor(predicted[:, 1] / cell - 0.5).astype(np.int64)
    angle_index = np.floor(angle_coord - 0.5).astype(np.int64)
    votes = np.stack(
        [
            scale_index[ds[:, 0]],
            np.mod(angle_index + da, angle_bins),
            x_index[ds[:, 0]] + dx,
            y_index[ds[:, 0]] + dy,
        ],
        axis=-1,
    ).reshape(-1, 4)
    votes -= votes.min(axis=0)
    flat = np.ravel_multi_index(votes.T, tuple(votes.max(axis=0) + 1))  # one int per bin
    # Group the votes by bin: a stable sort of the bin numbers keeps each bin's voters
    # in match order.
    order = np.argsort(flat, kind="stable")
    ranked = flat[order]
    starts = np.flatnonzero(np.concatenate([[True], ranked[1:] != ranked[:-1]]))
    counts = np.diff(np.append(starts, len(flat)))
    full = np.flatnonzero(counts >= min_votes)
    largest = full[np.argsort(-counts[full], kind="stable")]
    voter = order % len(matches)
    return [np.sort(voter[starts[b] : starts[b] + counts[b]]) for b in largest]
