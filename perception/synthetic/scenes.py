"""Seeded synthetic scenes made from real photos, with exact ground truth.

A ``TemplateSet`` gives each concept 1-2 photo crops and keeps the rest as distractors; a
``Scene`` pastes warped, rescaled, rotated, relit and blurred template instances onto a
background, adds distractors, occluding strips and noise, and keeps each instance's
outline (through the pasting homography) and visible fraction. Everything is a function
of the seed (docs/design.md §4.8).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from perception.errors import PerceptionInputError
from perception.geometry import axis_aligned_box, image_corners
from perception.synthetic.photos import (
    BACKGROUNDS,
    DISTRACTOR_CROPS,
    EXTRA_TEMPLATE_GROUPS,
    TEMPLATE_GROUPS,
    Crop,
    photo,
)

CATALOGUE: tuple[tuple[Crop, ...], ...] = TEMPLATE_GROUPS + EXTRA_TEMPLATE_GROUPS
"""Every concept slot, in the order ``make_template_set`` hands them out."""


@dataclass(frozen=True, eq=False)
class Patch:
    """A photo crop, resized: where it came from and its pixels."""

    crop: Crop
    image: np.ndarray


@dataclass(frozen=True, eq=False)
class TemplateImage(Patch):
    """A template: a patch that stands for ``concept``, written as ``<name>.png``."""

    concept: str = ""
    name: str = ""


@dataclass(frozen=True, eq=False)
class TemplateSet:
    """Templates per concept plus distractors (crops of photos no template comes from)."""

    templates: tuple[TemplateImage, ...]
    distractors: tuple[Patch, ...]

    def write(self, folder: str | Path) -> Path:
        """Write ``folder/<concept>/<name>.png`` for every template; returns ``folder``."""
        folder = Path(folder)
        for template in self.templates:
            (folder / template.concept).mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(folder / template.concept / f"{template.name}.png"), template.image)
        return folder


def make_template_set(
    concepts: Sequence[str],
    seed: int,
    template_side: int = 256,
    *,
    crops_per_concept: int | None = None,
    groups: Sequence[tuple[Crop, ...]] = CATALOGUE,
) -> TemplateSet:
    """Give each concept crops of its own group of ``groups`` (the first
    ``len(concepts)``), resized so the longer side is ``template_side`` pixels. The seed
    decides which concept gets which group and, unless ``crops_per_concept`` fixes it
    (capped by the group's size), how many of the group's crops (1 or more)."""
    if len(set(concepts)) != len(concepts):
        raise PerceptionInputError(f"concept names repeat: {list(concepts)}")
    if len(concepts) > len(groups):
        raise PerceptionInputError(
            f"{len(concepts)} concepts asked, the photo catalogue has {len(groups)}")
    if crops_per_concept is not None and crops_per_concept < 1:
        raise PerceptionInputError(f"crops_per_concept must be at least 1, got {crops_per_concept}")
    rng = np.random.default_rng(seed)
    used = groups[: len(concepts)]
    order = rng.permutation(len(used))
    templates: list[TemplateImage] = []
    for concept, group_index in zip(concepts, order, strict=True):
        group = used[group_index]
        count = int(rng.integers(1, len(group) + 1))
        if crops_per_concept is not None:
            count = min(crops_per_concept, len(group))
        for number, crop in enumerate(group[:count], start=1):
            image = _resize_longer_side(crop.image(), template_side)
            templates.append(TemplateImage(crop, image, concept, f"{concept}-{number}"))
    # Distractors come from photos no template comes from; the other groups are not
    # distractors (most are regions of template photos), so scenes of up to nine
    # concepts do not depend on them.
    template_photos = {t.crop.photo for t in templates}
    unused = [c for group in TEMPLATE_GROUPS for c in group]
    distractors = tuple(
        Patch(crop, _resize_longer_side(crop.image(), template_side))
        for crop in (*DISTRACTOR_CROPS, *unused)
        if crop.photo not in template_photos
    )
    return TemplateSet(tuple(templates), distractors)


@dataclass(frozen=True)
class SceneParams:
    """Ranges the generator draws from (uniformly unless said otherwise).

    ``scale`` is relative to the template's own size; ``perspective`` is the largest
    corner displacement as a fraction of the scaled template's width/height;
    ``occlusion`` is the fraction of an instance a covering strip hides, applied with
    ``occlusion_probability``; ``contrast``/``brightness`` map a pixel v to
    contrast * (v - 128) + 128 + brightness; ``blur`` is a Gaussian sigma (pixels) per
    pasted crop; ``noise`` the sigma of Gaussian noise over the whole frame.
    ``placement_attempts``: random spots tried for a crop before it is left out
    (instances never overlap one another, nor distractors). ``backgrounds``: the photos
    a background is drawn from (a benchmark keeps some out of its tuning scenes).
    """

    size: tuple[int, int] = (960, 720)
    instances: tuple[int, int] = (1, 5)
    distractors: tuple[int, int] = (0, 3)
    scale: tuple[float, float] = (0.3, 1.5)
    rotation: tuple[float, float] = (-180.0, 180.0)
    perspective: float = 0.15
    contrast: tuple[float, float] = (0.6, 1.4)
    brightness: tuple[float, float] = (-40.0, 40.0)
    blur: tuple[float, float] = (0.0, 1.5)
    noise: tuple[float, float] = (0.0, 6.0)
    occlusion_probability: float = 0.35
    occlusion: tuple[float, float] = (0.1, 0.35)
    placement_attempts: int = 60
    backgrounds: tuple[str, ...] = BACKGROUNDS


EMPTY_SCENE_PARAMS = SceneParams(instances=(0, 0), distractors=(2, 5))
"""Scenes with no template in them, only distractors on a background."""


@dataclass(frozen=True, eq=False)
class Instance:
    """Ground truth of one pasted template: the projected template outline (4, 2) in
    frame pixels and the fraction of its pixels left visible."""

    concept: str
    template: str
    corners: np.ndarray
    visible_fraction: float

    @property
    def box(self) -> tuple[float, float, float, float]:
        return axis_aligned_box(self.corners)


@dataclass(frozen=True, eq=False)
class Scene:
    seed: int
    image: np.ndarray
    instances: tuple[Instance, ...]

    def counts(self) -> Counter[str]:
        return Counter(i.concept for i in self.instances)


def make_scene(templates: TemplateSet, seed: int, params: SceneParams | None = None, *,
               background: np.ndarray | None = None) -> Scene:
    """One scene, fully determined by ``templates``, ``seed``, ``params`` and
    ``background`` (a grey image of ``params.size``; None: a background photo drawn
    with the seed)."""
    params = params or SceneParams()
    rng = np.random.default_rng(seed)
    if background is not None and background.shape != (params.size[1], params.size[0]):
        raise PerceptionInputError(
            f"background is {background.shape[1]}x{background.shape[0]}, the scene "
            f"{params.size[0]}x{params.size[1]}")
    canvas = _Canvas(_background(rng, params.size, params.backgrounds) if background is None
                     else background.astype(np.float32))
    placed: list[np.ndarray] = []
    pasted: list[tuple[TemplateImage, np.ndarray, int]] = []
    for _ in range(_draw_count(rng, params.instances)):
        template = templates.templates[int(rng.integers(len(templates.templates)))]
        quad = _place(rng, template.image.shape, params, placed)
        if quad is not None:
            area = canvas.paste(
                _restyle(rng, template.image, params), quad, rng, params, len(pasted)
            )
            pasted.append((template, quad, area))
    for _ in range(_draw_count(rng, params.distractors)):
        crop = templates.distractors[int(rng.integers(len(templates.distractors)))].image
        quad = _place(rng, crop.shape, params, placed)
        if quad is not None:
            canvas.paste(_restyle(rng, crop, params), quad, rng, params, _Canvas.NOBODY)
    for index in range(len(pasted)):
        if rng.random() < params.occlusion_probability:
            fraction = rng.uniform(*params.occlusion)
            canvas.cover(index, fraction, templates.distractors, rng)
    image = canvas.finish(rng.uniform(*params.noise), rng)
    instances = tuple(
        Instance(t.concept, t.name, quad, canvas.visible(index) / area)
        for index, (t, quad, area) in enumerate(pasted)
    )
    return Scene(seed, image, instances)


def make_empty_scene(templates: TemplateSet, seed: int, params: SceneParams | None = None, *,
                     background: np.ndarray | None = None) -> Scene:
    """A scene with distractors only (``params`` defaults to ``EMPTY_SCENE_PARAMS``)."""
    base = params or EMPTY_SCENE_PARAMS
    return make_scene(templates, seed, replace(base, instances=(0, 0)), background=background)


# -- drawing ------------------------------------------------------------------


def _draw_count(rng: np.random.Generator, bounds: tuple[int, int]) -> int:
    low, high = bounds
    return int(rng.integers(low, high + 1))


def _resize_longer_side(image: np.ndarray, side: int) -> np.ndarray:
    factor = side / max(image.shape[:2])
    size = (max(1, round(image.shape[1] * factor)), max(1, round(image.shape[0] * factor)))
    interpolation = cv2.INTER_AREA if factor < 1 else cv2.INTER_CUBIC
    return cv2.resize(image, size, interpolation=interpolation)


def _background(
    rng: np.random.Generator, size: tuple[int, int], names: Sequence[str]
) -> np.ndarray:
    """One of the ``names`` photos scaled to cover the frame (plus up to 30% zoom),
    cropped at a random place."""
    width, height = size
    source = photo(names[int(rng.integers(len(names)))])
    zoom = max(width / source.shape[1], height / source.shape[0]) * rng.uniform(1.0, 1.3)
    scaled = cv2.resize(
        source,
        (max(width, round(source.shape[1] * zoom)), max(height, round(source.shape[0] * zoom))),
        interpolation=cv2.INTER_CUBIC,
    )
    top = int(rng.integers(scaled.shape[0] - height + 1))
    left = int(rng.integers(scaled.shape[1] - width + 1))
    return scaled[top : top + height, left : left + width].astype(np.float32)


def _restyle(rng: np.random.Generator, image: np.ndarray, params: SceneParams) -> np.ndarray:
    contrast = rng.uniform(*params.contrast)
    brightness = rng.uniform(*params.brightness)
    return np.clip(contrast * (image.astype(np.float32) - 128) + 128 + brightness, 0, 255)


def _place(
    rng: np.random.Generator,
    shape: tuple[int, ...],
    params: SceneParams,
    placed: list[np.ndarray],
) -> np.ndarray | None:
    """The frame outline of a crop of ``shape``: scaled, rotated, perspective-jittered and
    moved to a random spot inside the frame that overlaps nothing placed before. None
    when no such spot is found (the instance is then left out of the scene)."""
    height, width = shape[:2]
    width_frame, height_frame = params.size
    for _ in range(params.placement_attempts):
        scale = rng.uniform(*params.scale)
        angle = np.deg2rad(rng.uniform(*params.rotation))
        corners = (image_corners(width, height) - [(width - 1) / 2, (height - 1) / 2]) * scale
        jitter = rng.uniform(-params.perspective, params.perspective, (4, 2))
        corners = corners + jitter * [width * scale, height * scale]
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        quad = corners @ rotation.T
        low, high = quad.min(axis=0), quad.max(axis=0)
        room = np.array([width_frame - 1, height_frame - 1]) - (high - low)
        if np.any(room < 0):
            continue
        quad = quad - low + rng.uniform([0, 0], room)
        if not any(_overlap(quad, other) for other in placed):
            placed.append(quad)
            return quad
    return None


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    area, _ = cv2.intersectConvexConvex(a.astype(np.float32), b.astype(np.float32))
    return area > 0


# -- compositing ----------------------------------------------------------------


class _Canvas:
    """The frame being composed, and which instance owns each pixel (for visibility)."""

    NOBODY = -1

    def __init__(self, background: np.ndarray) -> None:
        self.pixels = background
        self.owner = np.full(background.shape, self.NOBODY, dtype=np.int32)
        self.shape = background.shape

    def paste(
        self,
        image: np.ndarray,
        quad: np.ndarray,
        rng: np.random.Generator,
        params: SceneParams,
        owner: int,
    ) -> int:
        """Warp ``image`` onto ``quad`` with a random blur; returns how many pixels it
        now owns. Shrinking is done first with area averaging, as a camera would
        integrate light, so small instances are not aliased."""
        height, width = image.shape
        homography = cv2.getPerspectiveTransform(
            image_corners(width, height).astype(np.float32), quad.astype(np.float32)
        )
        shrink = min(1.0, np.sqrt(abs(cv2.contourArea(quad.astype(np.float32))) / (width * height)))
        if shrink < 1.0:
            small = cv2.resize(
                image,
                (max(1, round(width * shrink)), max(1, round(height * shrink))),
                interpolation=cv2.INTER_AREA,
            )
            to_original = np.linalg.inv(
                cv2.getPerspectiveTransform(
                    image_corners(width, height).astype(np.float32),
                    image_corners(small.shape[1], small.shape[0]).astype(np.float32),
                )
            )
            image, homography = small, homography @ to_original
        size = (self.shape[1], self.shape[0])
        colour = cv2.warpPerspective(
            image.astype(np.float32), homography, size, flags=cv2.INTER_LINEAR
        )
        alpha = cv2.warpPerspective(
            np.ones(image.shape, np.float32), homography, size, flags=cv2.INTER_LINEAR
        )
        sigma = rng.uniform(*params.blur)
        if sigma > 0.05:
            colour = cv2.GaussianBlur(colour, (0, 0), sigma)
            alpha = cv2.GaussianBlur(alpha, (0, 0), sigma)
        # colour is premultiplied by alpha (zero outside the quad), hence no colour * alpha.
        self.pixels = self.pixels * (1 - alpha) + colour
        covered = alpha > 0.5
        self.owner[covered] = owner
        return int(covered.sum())

    def cover(
        self,
        index: int,
        fraction: float,
        textures: Sequence[Patch],
        rng: np.random.Generator,
    ) -> None:
        """Hide about ``fraction`` of instance ``index`` under a textured strip that
        enters its bounding box from a random side."""
        mask = self.owner == index
        rows, cols = np.nonzero(mask)
        if len(rows) == 0:
            return
        top, bottom, left, right = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
        region = mask[top:bottom, left:right]
        side = int(rng.integers(4))  # 0: from the left, 1: right, 2: top, 3: bottom
        along_columns = side < 2
        profile = region.sum(axis=0 if along_columns else 1)
        if side in (1, 3):
            profile = profile[::-1]
        depth = int(np.searchsorted(np.cumsum(profile), fraction * region.sum())) + 1
        if along_columns:
            x0 = left if side == 0 else right - depth
            box = (x0, top, depth, bottom - top)
        else:
            y0 = top if side == 2 else bottom - depth
            box = (left, y0, right - left, depth)
        x, y, width, height = box
        texture = textures[int(rng.integers(len(textures)))].image
        strip = cv2.resize(texture, (width, height), interpolation=cv2.INTER_AREA)
        self.pixels[y : y + height, x : x + width] = strip
        self.owner[y : y + height, x : x + width] = self.NOBODY

    def visible(self, index: int) -> int:
        return int((self.owner == index).sum())

    def finish(self, noise_sigma: float, rng: np.random.Generator) -> np.ndarray:
        noisy = self.pixels + rng.normal(0.0, noise_sigma, self.shape).astype(np.float32)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
