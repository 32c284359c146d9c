"""A template library: one sub-folder per object concept, each holding template images.

``templates/Chair/*.png``, ``templates/Monitor/*.jpg``, ... and ``templates/.sift-cache/``
(features, written on first load: an unchanged library loads without decoding an image,
``perception.cache``). Folder names must be concepts the ontology declares
(docs/design.md §4.1).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.cache import FeatureCache, cache_key
from perception.errors import (
    EmptyTemplateFolderError,
    FeaturelessTemplateError,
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
DEFAULT_MIN_INLIERS = 8
"""The detector's default minimum inlier count, repeated here because a template with
fewer keypoints than that can never be detected (see ``perception.detector``)."""

DEFAULT_TEMPLATE_PARAMS = SiftParams(
    max_side=640, pyramid=(1.0, 0.7, 0.5, 0.35, 0.25), detection_scale=0.6
)
"""Templates are described like the frames of the default detector, on their own grid
without SIFT's doubled octave (``SiftParams.detection_scale``), at five scales: a
template shrunk and then described looks more like a small, far-away instance than the
coarse octaves of the full-size template do. Measured on 100 generated 640x480 scenes of
10 templates, default frames: recall 0.80 with three scales (1, 0.6, 0.35) described by
plain SIFT (8136 descriptors), 0.82 with those three on their own grid, 0.84 with these
five (4211 descriptors: a faster search too). Keypoints come from the template shrunk
to 0.6, whose doubled octave is a little finer than its own grid."""


@dataclass(frozen=True, eq=False)
class Template:
    """One template image of a concept and its features (in the image's own pixels)."""

    concept: str
    path: Path
    features: Features

    @property
    def corners(self) -> np.ndarray:
        """The image outline, (4, 2): top-left, top-right, bottom-right, bottom-left."""
        return image_corners(self.features.width, self.features.height)


@dataclass(frozen=True, eq=False)
class TemplateLibrary:
    folder: Path
    templates: tuple[Template, ...]
    params: SiftParams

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
        min_keypoints: int = DEFAULT_MIN_INLIERS,
    ) -> TemplateLibrary:
        """Load (and cache) every template under ``folder``.

        ``known_concepts`` is the ontology's vocabulary; None skips the check (for
        callers, like image-to-image matching, that have no ontology). ``cache_dir``
        defaults to ``folder/.sift-cache``.
        """
        folder = Path(folder)
        if not folder.is_dir():
            raise TemplateLibraryError(folder, "template folder does not exist or is not a folder")
        cache = FeatureCache(folder / CACHE_DIR_NAME if cache_dir is None else cache_dir)
        known = None if known_concepts is None else frozenset(known_concepts)
        templates: list[Template] = []
        for concept_dir in _concept_folders(folder):
            concept = concept_dir.name
            if known is not None and concept not in known:
                raise UnknownConceptError(concept_dir, concept, known)
            images = _image_files(concept_dir)
            if not images:
                raise EmptyTemplateFolderError(concept_dir, f"no template images for {concept!r}")
            for path in images:
                features = _features(path, cache, params, max_pixels)
                if len(features) < min_keypoints:
                    raise FeaturelessTemplateError(
                        path,
                        f"only {len(features)} SIFT keypoints; at least {min_keypoints} are "
                        "needed to ever be detected (use a larger or more textured image)",
                    )
                templates.append(Template(concept, path, features))
        if not templates:
            raise EmptyTemplateFolderError(folder, "no concept sub-folders with template images")
        return cls(folder, tuple(templates), params)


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


def _features(path: Path, cache: FeatureCache, params: SiftParams, max_pixels: int) -> Features:
    data = read_bytes(path)
    key = cache_key(data, params)
    cached = cache.get(key)
    if cached is not None:
        if cached.width * cached.height > max_pixels:
            raise ImageTooLargeError(
                path, f"{cached.width}x{cached.height} pixels exceeds the limit of {max_pixels}"
            )
        return cached
    features = compute_features(decode_gray(data, path, max_pixels), params)
    cache.put(key, features)
    return features
