"""Descriptor matching (FLANN kNN + Lowe's ratio test) and robust homography fitting.

Shared by template detection and frame-to-frame matching so both use one pipeline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

_FLANN_KDTREE = 1
FLANN_SEED = 0


@dataclass(frozen=True)
class MatchParams:
    """``ratio``: Lowe's test, keep a match when its distance is below ``ratio`` times the
    second-nearest (0.8 is Lowe's own choice, which removes 90% of false matches while
    losing under 5% of correct ones). ``trees``/``checks``: FLANN kd-forest size and
    leaves visited per query (more: closer to exact search, slower)."""

    ratio: float = 0.8
    trees: int = 4
    checks: int = 64


class DescriptorIndex:
    """A FLANN kd-forest over one image's descriptors, queried with another's."""

    def __init__(self, descriptors: np.ndarray, params: MatchParams) -> None:
        self.size = len(descriptors)
        self.params = params
        # FLANN draws its kd-trees from OpenCV's random generator: seed it so the same
        # templates give the same index, hence the same detections, in every process.
        cv2.setRNGSeed(FLANN_SEED)
        self._index = cv2.flann.Index(
            np.ascontiguousarray(descriptors, dtype=np.float32),
            {"algorithm": _FLANN_KDTREE, "trees": params.trees},
        )

    def nearest(self, queries: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` nearest indexed descriptors of each query: (indices, distances), both
        (N, k), nearest first. Needs at least ``k`` indexed descriptors."""
        neighbours, squared = self._index.knnSearch(
            queries, k, params={"checks": self.params.checks}
        )
        # FLANN's L2 index returns squared distances.
        return neighbours.astype(np.intp), np.sqrt(np.maximum(squared, 0))

    def ratio_matches(self, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices (query, indexed) of the matches passing Lowe's ratio test (k = 2).

        With fewer than two indexed descriptors the ratio test is undefined: no matches.
        """
        if self.size < 2 or len(queries) == 0:
            return np.empty(0, np.intp), np.empty(0, np.intp)
        neighbours, distances = self.nearest(queries, 2)
        keep = distances[:, 0] < self.params.ratio * distances[:, 1]
        return np.flatnonzero(keep), neighbours[keep, 0]


@dataclass(frozen=True)
class RansacParams:
    """``threshold``: reprojection error (pixels of the destination image) for an inlier;
    ``iterations``/``confidence``: RANSAC stopping rule."""

    threshold: float = 5.0
    iterations: int = 2000
    confidence: float = 0.995


def iterations_to_find(points: int, needed: int, sample: int, confidence: float) -> int:
    """RANSAC iterations after which a model with at least ``needed`` inliers among
    ``points`` would have been found with probability ``confidence``: one sample of
    ``sample`` points is all-inlier with probability C(needed, sample) / C(points,
    sample). Past that count, a search that found no such model can stop: the model
    most likely does not exist. Clutter clusters, with no good model, otherwise run
    the full iteration budget."""
    if needed < sample or points < needed:
        return 0
    all_inliers = math.comb(needed, sample) / math.comb(points, sample)
    if all_inliers >= 1.0:
        return 1
    return math.ceil(math.log(1.0 - confidence) / math.log1p(-all_inliers))


def fit_homography(
    source: np.ndarray,
    destination: np.ndarray,
    params: RansacParams,
    needed: int | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """RANSAC homography from (N, 2) source to destination points: (H, inlier mask), or
    None when fewer than 4 points or no model was found. With ``needed``, the caller
    rejects models of fewer inliers anyway, so the search stops once such a model
    would have been found (``iterations_to_find``)."""
    if len(source) < 4:
        return None
    iterations = params.iterations
    if needed is not None:
        iterations = min(iterations, iterations_to_find(len(source), needed, 4, params.confidence))
        if iterations == 0:
            return None
    homography, mask = cv2.findHomography(
        source.astype(np.float32),
        destination.astype(np.float32),
        cv2.RANSAC,
        params.threshold,
        maxIters=iterations,
        confidence=params.confidence,
    )
    if homography is None or mask is None:
        return None
    return homography, mask.ravel().astype(bool)
