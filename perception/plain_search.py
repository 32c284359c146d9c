"""Finding a texture-poor template without keypoints: correlation search over the frame.

A plain template gives SIFT too few keypoints to match, but its pixels are still there,
and they are mostly coarse shapes, which survive on a coarse pyramid level. Its
thumbnail, shrunk to a few scales and turned to a few rotations, is correlated
(normalised cross-correlation) with the coarsest level of the frame's pyramid where it
keeps a few pixels across; the best places, away from the regions detections already
explain, are refined on the next finer level and are poses for the caller to align by
the template's pixels
(``perception.confirmation``). An aligned pose is accepted when the template explains
the frame's pixels there (``explained_by``): closely on most of them (a part may be
hidden), and far better than a smooth surface does, since a plain template correlates
well with any smooth patch. Settings and figures: docs/design.md §4.2.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.confirmation import FramePyramid, sample
from perception.geometry import points_in_convex_quad


@dataclass(frozen=True)
class SearchParams:
    """The search: ``scales``, instance sizes relative to the template's own, and
    ``rotations``, turns evenly spaced over the full circle, are tried on the coarsest
    level (at most ``max_level``) where the template's shorter side keeps
    ``min_side`` pixels; the ``peaks`` best places, apart from one another, are
    refined on the next finer level (half a scale step and half a turn step either
    way, within ``reach`` pixels of that level), and the ``candidates`` best of them
    are proposed. Acceptance: ``min_alignment``, the aligned correlation (ECC, all
    pixels) from which a pose is examined by ``explained_by``, whose settings are the
    rest: ``blur`` (thumbnail pixels, as the alignment's), ``outlier_sigmas`` and
    ``min_outlier``: a pixel whose residual exceeds this many robust sigmas and grey
    levels is hidden; ``min_visible``: the share of pixels that must be seen;
    ``min_correlation``: of the template with the seen pixels; ``max_smooth_share``:
    the template's residual at most this share of a quadratic surface's."""

    scales: tuple[float, ...] = (0.3, 0.39, 0.5, 0.65, 0.85, 1.05)
    rotations: int = 8
    min_side: float = 7.0
    max_level: int = 3
    peaks: int = 3
    reach: int = 3
    candidates: int = 1
    min_alignment: float = 0.85
    blur: float = 1.0
    outlier_sigmas: float = 3.0
    min_outlier: float = 4.0
    min_visible: float = 0.5
    min_correlation: float = 0.975
    max_smooth_share: float = 0.035


@dataclass(frozen=True, eq=False)
class _View:
    """The thumbnail at one scale and rotation on one pyramid level, with the corners
    its turned outline leaves filled with its mean (they then add nothing to the
    correlation's numerator)."""

    level: int
    scale: float
    turn: float
    image: np.ndarray


@dataclass(frozen=True)
class _Peak:
    """A view's best correlation and the place of its centre."""

    score: float
    x: float  # frame pixels
    y: float
    view: _View


class PlainTemplate:
    """One template's coarse views, built once per detector, and its search."""

    def __init__(self, thumbnail: np.ndarray, size: tuple[int, int],
                 params: SearchParams) -> None:
        self.width, self.height = size
        self.params = params
        self.small = thumbnail.astype(np.float32)
        self._views: dict[tuple[int, float, float], _View] = {}
        self.views = [
            self._view(_level(min(size) * scale, params), scale, turn)
            for scale in params.scales
            for turn in np.arange(params.rotations) * (2 * np.pi / params.rotations)
        ]

    def poses(self, pyramid: FramePyramid, explained: list[np.ndarray]) -> list[np.ndarray]:
        """The ``params.candidates`` best similarity poses (3x3, template pixels to
        frame pixels) in the frame, best first, whose centres lie outside the
        ``explained`` outlines (frame pixels) and apart from one another."""
        params = self.params
        if params.candidates == 0:
            return []
        masks: dict[int, np.ndarray] = {}
        coarse: list[_Peak] = []
        for view in self.views:
            if view.level >= len(pyramid.levels):
                continue
            if view.level not in masks:
                masks[view.level] = _explained_mask(pyramid.levels[view.level].shape,
                                                    explained, 2.0**view.level)
            peak = _best(pyramid.levels[view.level], view, masks[view.level], (0, 0))
            if peak is not None:
                coarse.append(peak)
        refined = [self._refined(pyramid, peak) for peak in _apart(coarse, params.peaks, self)]
        outside = [p for p in refined if p is not None
                   and not any(points_in_convex_quad(np.array([[p.x, p.y]]), o)[0]
                               for o in explained)]
        best = _apart(outside, params.candidates, self)
        return [self._similarity((p.x, p.y), p.view.scale, p.view.turn) for p in best]

    def radius(self, scale: float) -> float:
        """Half the template's shorter side at ``scale`` (frame pixels)."""
        return min(self.width, self.height) * scale / 2

    def _view(self, level: int, scale: float, turn: float) -> _View:
        """The view at ``level``, ``scale`` and ``turn``, made once: the refinement
        asks for the same few views in every frame."""
        key = (level, scale, turn)
        if key not in self._views:
            self._views[key] = _View(level, scale, turn, _turned(
                self.small, (self.width, self.height), scale / 2.0**level, turn))
        return self._views[key]

    def _refined(self, pyramid: FramePyramid, peak: _Peak) -> _Peak | None:
        """The best view next to ``peak``'s (its own, and half a step of scale or of
        turn either way) near its place on the next finer level, where the template's
        shapes are sharper; None when no view fits in the frame there."""
        params = self.params
        step_scale = (params.scales[1] / params.scales[0]) ** 0.5
        step_turn = np.pi / params.rotations
        scale, turn = peak.view.scale, peak.view.turn
        views = [(scale, turn), (scale / step_scale, turn), (scale * step_scale, turn),
                 (scale, turn - step_turn), (scale, turn + step_turn)]
        return self._best_view(pyramid, max(peak.view.level - 1, 0), peak, views)

    def _best_view(self, pyramid: FramePyramid, level: int, peak: _Peak,
                   views: list[tuple[float, float]]) -> _Peak | None:
        """The best of the (scale, turn) ``views`` within ``params.reach`` pixels of
        ``level`` around ``peak``'s place; None when none fits in the frame."""
        image = pyramid.levels[level]
        factor = 2.0**level
        reach = self.params.reach
        best: _Peak | None = None
        for scale, turn in views:
            view = self._view(level, scale, turn)
            rows, cols = view.image.shape
            left = max(round(peak.x / factor - (cols - 1) / 2) - reach, 0)
            top = max(round(peak.y / factor - (rows - 1) / 2) - reach, 0)
            window = image[top : top + rows + 2 * reach, left : left + cols + 2 * reach]
            found = _best(window, view, None, (left, top))
            if found is not None and (best is None or found.score > best.score):
                best = found
        return best

    def _similarity(self, centre: tuple[float, float], scale: float,
                    turn: float) -> np.ndarray:
        """Template pixels to frame pixels: the template's centre onto ``centre``,
        scaled and turned (image axes, y down)."""
        c, s = scale * np.cos(turn), scale * np.sin(turn)
        middle = np.array([(self.width - 1) / 2, (self.height - 1) / 2])
        linear = np.array([[c, -s], [s, c]])
        offset = np.asarray(centre) - linear @ middle
        return np.array([[c, -s, offset[0]], [s, c, offset[1]], [0.0, 0.0, 1.0]])


def _best(image: np.ndarray, view: _View, explained: np.ndarray | None,
          origin: tuple[int, int]) -> _Peak | None:
    """The view's best correlation with ``image`` (a level, or a window of it whose
    top-left is ``origin`` in level pixels), its centre outside ``explained`` (a mask
    of the whole level), or None when the view does not fit in the image."""
    rows, cols = view.image.shape
    if rows >= image.shape[0] or cols >= image.shape[1]:
        return None
    response = cv2.matchTemplate(image, view.image, cv2.TM_CCOEFF_NORMED)
    if explained is not None:
        oy, ox = rows // 2, cols // 2
        covered = explained[oy : oy + response.shape[0], ox : ox + response.shape[1]]
        response[covered > 0] = -1.0
    _, score, _, (x, y) = cv2.minMaxLoc(response)
    factor = 2.0**view.level
    return _Peak(score, (origin[0] + x + (cols - 1) / 2) * factor,
                 (origin[1] + y + (rows - 1) / 2) * factor, view)


def _apart(peaks: list[_Peak], count: int, template: PlainTemplate) -> list[_Peak]:
    """The ``count`` best peaks, each farther from every better one than the larger
    of their radii."""
    chosen: list[_Peak] = []
    for peak in sorted(peaks, key=lambda p: -p.score):
        if len(chosen) >= count:
            break
        radius = template.radius(peak.view.scale)
        if all(np.hypot(peak.x - c.x, peak.y - c.y)
               >= max(radius, template.radius(c.view.scale)) for c in chosen):
            chosen.append(peak)
    return chosen


def _level(shorter_side: float, params: SearchParams) -> int:
    """The coarsest pyramid level (at most ``params.max_level``) where a side of
    ``shorter_side`` frame pixels is at least ``params.min_side`` pixels."""
    number = int(np.floor(np.log2(max(shorter_side / params.min_side, 1.0))))
    return min(number, params.max_level)


def _turned(small: np.ndarray, size: tuple[int, int], factor: float,
            turn: float) -> np.ndarray:
    """The thumbnail resized to ``factor`` times the template's ``size`` and turned by
    ``turn`` radians about its centre, in the square that holds every rotation."""
    width, height = size[0] * factor, size[1] * factor
    resized = cv2.resize(small, (max(3, round(width)), max(3, round(height))),
                         interpolation=cv2.INTER_AREA)
    side = int(np.ceil(np.hypot(*resized.shape))) | 1
    rows, cols = resized.shape
    rotation = cv2.getRotationMatrix2D(((cols - 1) / 2, (rows - 1) / 2), -np.degrees(turn), 1.0)
    rotation[:, 2] += [(side - cols) / 2, (side - rows) / 2]
    return cv2.warpAffine(resized, rotation, (side, side), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=float(resized.mean()))


def _explained_mask(shape: tuple[int, ...], outlines: list[np.ndarray],
                    factor: float) -> np.ndarray:
    """A level-sized uint8 mask, 1 inside the outlines (frame pixels, drawn at the
    level's ``factor``)."""
    mask = np.zeros(shape[:2], np.uint8)
    for outline in outlines:
        cv2.fillConvexPoly(mask, np.round(outline / factor).astype(np.int32), 1)
    return mask


@dataclass(frozen=True)
class Explanation:
    """How well a template explains the frame at an aligned pose: the share of pixels
    seen (not hidden), the correlation over them, and the template's residual as a
    share of a smooth (quadratic) surface's residual there."""

    visible: float
    correlation: float
    smooth_share: float

    def accepted(self, params: SearchParams) -> bool:
        return (self.visible >= params.min_visible
                and self.correlation >= params.min_correlation
                and self.smooth_share <= params.max_smooth_share)


def explained_by(thumbnail: np.ndarray, size: tuple[int, int], pyramid: FramePyramid,
                 homography: np.ndarray, params: SearchParams) -> Explanation:
    """How the template of ``thumbnail`` and ``size`` explains the frame where
    ``homography`` puts it. Pixels are hidden by iterated robust fitting of gain and
    offset (an occluder leaves residuals far above the fit's spread)."""
    rows, cols = thumbnail.shape
    patch, _, _ = sample(pyramid, homography, size, (rows, cols))
    seen = cv2.GaussianBlur(patch, (0, 0), params.blur).ravel().astype(np.float64)
    own = cv2.GaussianBlur(thumbnail.astype(np.float32), (0, 0), params.blur)
    model = own.ravel().astype(np.float64)
    keep = np.ones(seen.size, dtype=bool)
    for _ in range(3):
        residual = seen - _fitted(model[keep, None], seen[keep], model[:, None])
        spread = 1.4826 * float(np.median(np.abs(residual[keep])))
        keep = np.abs(residual) < max(params.outlier_sigmas * spread, params.min_outlier)
        if keep.sum() < 8:
            return Explanation(float(keep.mean()), 0.0, 1.0)
    y, x = np.mgrid[0:rows, 0:cols]
    x, y = x.ravel()[keep] / cols - 0.5, y.ravel()[keep] / rows - 0.5
    surface = np.column_stack([x, y, x * x, x * y, y * y])
    values = seen[keep]
    smooth = values - _fitted(surface, values, surface)
    template = values - _fitted(model[keep, None], values, model[keep, None])
    centred = model[keep] - model[keep].mean()
    spread_values = values - values.mean()
    norm = float(np.sqrt(np.dot(centred, centred) * np.dot(spread_values, spread_values)))
    correlation = float(np.dot(centred, spread_values)) / norm if norm > 0 else 0.0
    share = float(np.dot(template, template)) / max(float(np.dot(smooth, smooth)), 1e-9)
    return Explanation(float(keep.mean()), correlation, share)


def _fitted(columns: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Least-squares fit of ``values`` by ``columns`` plus a constant, evaluated at
    ``at`` (the same columns, at other rows)."""
    design = np.column_stack([np.ones(len(columns)), columns])
    coefficients, *_ = np.linalg.lstsq(design, values, rcond=None)
    return np.column_stack([np.ones(len(at)), at]) @ coefficients
