"""SIFT features of one image: keypoint positions and descriptors, in original pixels.

Images larger than ``max_side`` are shrunk before SIFT (area interpolation, which
anti-aliases) and the keypoints are scaled back, so callers always see coordinates
of the image they passed in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from perception.errors import PerceptionInputError


@dataclass(frozen=True)
class SiftParams:
    """Parameters of ``cv2.SIFT.create`` plus the working resolution.

    The defaults are OpenCV's except ``contrast_threshold``: 0.02 instead of 0.04 keeps
    the weaker corners of small, blurred instances (a 0.3x scaled template), which the
    ratio test and RANSAC then filter.

    ``pyramid`` lists the scales (of the working image) at which SIFT runs; their
    keypoints are pooled. Templates use several: a template shrunk to half size and
    then described looks more like a small, far-away instance than the coarse octaves
    of the full-size template do, which raises recall on small instances.

    ``max_features`` (0: no limit) keeps only the strongest keypoints. It is off by
    default: the weak keypoints it drops are those of small, blurred instances
    (``benchmarks/bench_detect.py`` measures the recall it costs).

    ``detection_scale`` (None: off) splits detection from description to save time.
    OpenCV's SIFT always doubles its input before the first octave, and that doubled
    octave is three quarters of its work. With a factor ``a``, keypoints are found on
    the working image shrunk by ``a``, whose doubled octave is a grid of ``2a`` pixels
    per working pixel (0.5: the working grid itself, where SIFT's base blur ``sigma``
    of 1.6 finds nothing finer than its octave 0 would; a lower ``sigma`` or a larger
    ``a`` finds finer keypoints at a higher price), and the descriptors are computed on
    the working image itself, without doubling it (``describe_on_own_grid``, whose
    finest level is blurred by ``descriptor_blur``).
    """

    n_octave_layers: int = 3
    contrast_threshold: float = 0.02
    edge_threshold: float = 10.0
    sigma: float = 1.6
    max_side: int | None = None
    pyramid: tuple[float, ...] = (1.0,)
    max_features: int = 0
    detection_scale: float | None = None
    descriptor_blur: float = 1.0
    root: bool = False

    def __post_init__(self) -> None:
        if self.detection_scale is not None and not 0.0 < self.detection_scale <= 1.0:
            raise PerceptionInputError(
                f"detection_scale must be in (0, 1], got {self.detection_scale}")

    def as_key(self) -> str:
        """A stable text form, part of the template cache key."""
        return ",".join(f"{k}={v}" for k, v in sorted(asdict(self).items()))


@dataclass(frozen=True, eq=False)
class Features:
    """Keypoints of an image of ``width`` x ``height`` pixels.

    ``points`` is (N, 2) float32 (x, y); ``sizes`` (N,) the keypoint diameters and
    ``angles`` (N,) their orientations in degrees (OpenCV's convention: rotating an
    image by +a with x' = R(a) x, y down, adds a); ``descriptors`` is (N, 128) float32.
    """

    points: np.ndarray
    sizes: np.ndarray
    angles: np.ndarray
    descriptors: np.ndarray
    width: int
    height: int

    def __len__(self) -> int:
        return len(self.points)


def compute_features(gray: np.ndarray, params: SiftParams) -> Features:
    """SIFT keypoints and descriptors of a 2-D uint8 image, pooled over ``params.pyramid``."""
    height, width = gray.shape
    base = 1.0
    if params.max_side is not None and max(width, height) > params.max_side:
        base = params.max_side / max(width, height)
    sift = cv2.SIFT.create(
        nfeatures=params.max_features,
        nOctaveLayers=params.n_octave_layers,
        contrastThreshold=params.contrast_threshold,
        edgeThreshold=params.edge_threshold,
        sigma=params.sigma,
    )
    points: list[np.ndarray] = [np.empty((0, 2), np.float32)]
    sizes: list[np.ndarray] = [np.empty(0, np.float32)]
    angles: list[np.ndarray] = [np.empty(0, np.float32)]
    descriptors: list[np.ndarray] = [np.empty((0, 128), np.float32)]
    for level in params.pyramid:
        scale = base * level
        work = _resized(gray, scale)
        if params.detection_scale is None:
            keypoints, found = sift.detectAndCompute(work, None)
        else:
            small = _resized(work, params.detection_scale)
            found_small = sift.detect(small, None)
            keypoints, found = describe_on_own_grid(
                work,
                params.descriptor_blur,
                _positions(found_small, small.shape, work.shape, DOUBLING_OFFSET),
                _sizes(found_small) / params.detection_scale,
                np.array([kp.angle for kp in found_small], np.float64),
            )
        if not keypoints:
            continue
        points.append(_positions(keypoints, work.shape, gray.shape).astype(np.float32))
        sizes.append(_sizes(keypoints).astype(np.float32) / np.float32(scale))
        angles.append(np.array([kp.angle for kp in keypoints], np.float32))
        descriptors.append(root_sift(found) if params.root else found.astype(np.float32))
    return Features(
        np.concatenate(points),
        np.concatenate(sizes),
        np.concatenate(angles),
        np.concatenate(descriptors),
        width,
        height,
    )


def root_sift(descriptors: np.ndarray) -> np.ndarray:
    """RootSIFT (Arandjelovic and Zisserman 2012): each descriptor L1-normalised, then
    its square root taken, so that Euclidean distance between the results is the
    Hellinger distance between the original histograms; a bin that dominates counts
    less."""
    values = np.asarray(descriptors, np.float32)
    total = values.sum(axis=1, keepdims=True)
    return np.sqrt(values / np.maximum(total, np.float32(1e-12)))


def describe_on_own_grid(
    image: np.ndarray, blur: float, points: np.ndarray, sizes: np.ndarray, angles: np.ndarray
) -> tuple[Sequence[cv2.KeyPoint], np.ndarray]:
    """SIFT keypoints and descriptors at (N, 2) ``points`` of ``image`` with their sizes
    and angles, without SIFT's doubled octave.

    OpenCV describes a keypoint on the pyramid level its ``octave`` field names (low
    byte: octave, signed; next byte: layer) and doubles the image first only when
    some keypoint claims octave -1 (``SIFT::detectAndCompute`` with provided
    keypoints). Here every keypoint is assigned the octave o >= 0 and layer l of a
    pyramid of blur ``blur * 2 ** (o + l / 3)`` nearest its scale
    (size / 2), so the doubled image is never built. The descriptor window follows
    the keypoint's size as in SIFT but is sampled on a grid one octave coarser (scale
    1-2 octave pixels at ``blur`` 1, SIFT's 2-3.2): a descriptor costs in proportion
    to its window's area in octave pixels, so about a third of SIFT's.
    """
    if len(points) == 0:
        return (), np.empty((0, 128), np.float32)
    levels = 3.0 * np.log2(np.maximum(sizes / 2 / blur, 1e-6))
    coarsest = max(0, int(np.log2(min(image.shape))) - 4)  # octave images >= 16 pixels
    octave = np.clip(np.floor(levels / 3.0), 0, coarsest).astype(int)
    layer = np.clip(np.round(levels - 3.0 * octave), 0, 3).astype(int)
    placed = [
        cv2.KeyPoint(x, y, size, angle, 0.0, code)
        for x, y, size, angle, code in zip(
            points[:, 0].tolist(),
            points[:, 1].tolist(),
            sizes.tolist(),
            angles.tolist(),
            (octave | (layer << 8)).tolist(),
            strict=True,
        )
    ]
    return cv2.SIFT.create(sigma=blur).compute(image, placed)


def _resized(gray: np.ndarray, scale: float) -> np.ndarray:
    height, width = gray.shape
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    if size == (width, height):
        return gray
    return cv2.resize(gray, size, interpolation=cv2.INTER_AREA)


DOUBLING_OFFSET = 0.25
"""How far (pixels, in x and y) OpenCV's SIFT places keypoints from where they are. It
doubles the image with bilinear resizing, which puts the centre of doubled pixel k at
k / 2 - 0.25 in input pixels, but reports it at k / 2. Plain SIFT leaves that as it
is (frames and templates share it); keypoints passed to ``describe_on_own_grid`` are
corrected, since that pyramid has no such shift."""


def _positions(
    keypoints: Sequence[cv2.KeyPoint],
    shape: tuple[int, ...],
    target: tuple[int, ...],
    offset: float = 0.0,
) -> np.ndarray:
    """Positions (N, 2) of the keypoints of an image of ``shape``, less ``offset``, in
    the pixels of its resized copy of ``target`` shape (both (height, width)): pixel
    centres map as x_target + 0.5 = (x + 0.5) / factor, with the factor of the rounded
    sizes."""
    factor = np.array([shape[1] / target[1], shape[0] / target[0]])
    xy = np.array([kp.pt for kp in keypoints], np.float64).reshape(-1, 2) - offset
    return (xy + 0.5) / factor - 0.5


def _sizes(keypoints: Sequence[cv2.KeyPoint]) -> np.ndarray:
    return np.array([kp.size for kp in keypoints], np.float64)
