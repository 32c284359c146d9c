"""A template library: one sub-folder per object concept, each holding template images.

``templates/Chair/*.png``, ``templates/Monitor/*.jpg``, ... and ``templates/.sift-cache/``
(features and thumbnails, written on first load: an unchanged library loads without
decoding an image, ``perception.cache``). Folder names must be concepts the ontology
declares. A template with few keypoints is kept, and named in the library's warnings: it
is texture-poor and found less often (docs/design.md §4.1).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.cache import Described, FeatureCache, cache_key
from perception.confirmation import thumbnail
from perception.errors import (
    EmptyTemplateFolderError,
    ImageTooLargeError,
    TemplateLibraryError,
    UnknownConceptError,
)
from perception.features import Features, SiftParams, compute_features
from perception.geometry import image_corners
from perception.images import decode_gray, read_bytes
from perception.limits import DEFAULT_MAX_PIXELS

IMAGE_SUFFIXES = frozenset(
    {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm", ".pnm", ".gif"}
)
CACHE_DIR_NAME = ".sift-cache"
MIN_KEYPOINTS = 100
"""Keypoints (over all scales of ``DEFAULT_TEMPLATE_PARAMS``) below which a template is
texture-poor: on generated scenes such templates get too few matches for the
detector's inlier test, and are found mostly by pixel confirmation
(``perception.confirmation``), less often (docs/design.md §4.1)."""

DEFAULT_TEMPLATE_PARAMS = SiftParams(
    max_side=640, pyramid=(1.0, 0.7, 0.5, 0.35, 0.25), contrast_threshold=0.01,
    detection_scale=0.6, root=True,
)
"""Templates are described like the frames of the default detector, on their own grid
without SIFT's doubled octave (``SiftParams.detection_scale``), at five scales: a
template shrunk and then described looks more like a small, far-away instance than the
coarse octaves of the full-size template do. Measured on 100 generated 640x480 scenes of
10 templates, default frames: recall 0.80 with three scales (1, 0.6, 0.35) described by
plain SIFT (8136 descriptors), 0.82 with those three on their own grid, 0.84 with these
five (4211 descriptors: a faster search too). Keypoints come from the template shrunk
to 0.6, whose doubled octave is a little finer than its own grid, at the frames' contrast
threshold, 0.01 (docs/design.md §4.2)."""


@dataclass(frozen=True, eq=False)
class Template:
    """One template image of a concept: its features (in the image's own pixels), its
    thumbnail (``perception.confirmation``) and whether it is texture-poor."""

    concept: str
    path: Path
    features: Features
    thumbnail: np.ndarray
    texture_poor: bool = False

    @property
    def size(self) -> tuple[int, int]:
        """The image's (width, height) in pixels, the frame of ``corners``."""
        return self.features.width, self.features.height

    @property
    def corners(self) -> np.ndarray:
        """The image outline, (4, 2): top-left, top-right, bottom-right, bottom-left."""
        return image_corners(self.features.width, self.features.height)


@dataclass(frozen=True)
class TexturePoorTemplate:
    """A template the library keeps although it has few keypoints: it will be found
    less often. ``str()`` is the warning a user reads."""

    path: Path
    keypoints: int
    minimum: int

    @property
    def reason(self) -> str:
        return (
            f"only {self.keypoints} SIFT keypoints, fewer than the minimum of {self.minimum} "
            "for reliable detection: this texture-poor template will be found less often, "
            "mostly when large in the frame and not partly hidden (a larger, sharper or "
            "more textured view of the object helps)"
        )

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


@dataclass(frozen=True, eq=False)
class TemplateLibrary:
    """The templates of a folder. ``warnings``: the texture-poor ones, for the caller
    to show (the command line prints them, the service logs them)."""

    folder: Path
    templates: tuple[Template, ...]
    params: SiftParams
    warnings: tuple[TexturePoorTemplate, ...] = ()

    @property
    def concepts(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(t.concept for t in self.templates))

    @classmethod
    def load(
        cls,
        folder: str | Path,
        known_concepts: Iterable[str] | None,
        *,
        cache_dir: str | Path | None = None,
        params: SiftParams = DEFAULT_TEMPLATE_PARAMS,
        max_pixels: int = DEFAULT_MAX_PIXELS,
        min_keypoints: int = MIN_KEYPOINTS,
    ) -> TemplateLibrary:
        """Load (and cache) every template under ``folder``.

        ``known_concepts`` is the ontology's vocabulary; None skips the check (for
        callers, like image-to-image matching, that have no ontology). ``cache_dir``
        defaults to ``folder/.sift-cache``. A template with fewer than
        ``min_keypoints`` keypoints is texture-poor: kept, and warned about.
        """
        folder = Path(folder)
        if not folder.is_dir():
            raise TemplateLibraryError(folder, "template folder does not exist or is not a folder")
        cache = FeatureCache(folder / CACHE_DIR_NAME if cache_dir is None else cache_dir)
        known = None if known_concepts is None else frozenset(known_concepts)
        templates: list[Template] = []
        warnings: list[TexturePoorTemplate] = []
        for concept_dir in _concept_folders(folder):
            concept = concept_dir.name
            if known is not None and concept not in known:
                raise UnknownConceptError(concept_dir, concept, known)
            images = _image_files(concept_dir)
            if not images:
                raise EmptyTemplateFolderError(concept_dir, f"no template images for {concept!r}")
            for path in images:
                described = _described(path, cache, params, max_pixels)
                count = len(described.features)
                poor = count < min_keypoints
                if poor:
                    warnings.append(TexturePoorTemplate(path, count, min_keypoints))
                templates.append(
                    Template(concept, path, described.features, described.thumbnail, poor)
                )
        if not templates:
            raise EmptyTemplateFolderError(folder, "no concept sub-folders with template images")
        return cls(folder, tuple(templates), params, tuple(warnings))


def _concept_folders(folder: Path) -> list[Path]:
    """Visible sub-folders, sorted; an image lying directly in ``folder`` is an error
    because it belongs to no concept."""
    entries = sorted(p for p in folder.iterdir() if not p.name.startswith("."))
    for path in entries:
        if path.is_file() and path.suffix.lower() in IMAGE_SUFFIXES:
            raise TemplateLibraryError(
                path, "template images must be inside a sub-folder named after their concept"
            )
    return [p for p in entries if p.is_dir()]


def _image_files(concept_dir: Path) -> list[Path]:
    return sorted(
        p
        for p in concept_dir.iterdir()
        if p.is_file() and not p.name.startswith(".") and p.suffix.lower() in IMAGE_SUFFIXES
    )


def _described(
    path: Path, cache: FeatureCache, params: SiftParams, max_pixels: int
) -> Described:
    data = read_bytes(path)
    key = cache_key(data, params)
    cached = cache.get(key)
    if cached is not None:
        width, height = cached.features.width, cached.features.height
        if width * height > max_pixels:
            raise ImageTooLargeError(
                path, f"{width}x{height} pixels exceeds the limit of {max_pixels}"
            )
        return cached
    gray = decode_gray(data, path, max_pixels)
    described = Described(compute_features(gray, params), thumbnail(gray))
    cache.put(key, described)
    return described
