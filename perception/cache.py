"""An on-disk cache of what a template image gives: its features and its thumbnail.

The key is a SHA-256 of the image bytes, the SIFT parameters, the thumbnail size and
the cache format version, so a change misses by construction; an unreadable entry is a
miss, and a failed write is no error: the cache only saves time (docs/design.md §4.1).
"""

from __future__ import annotations

import hashlib
import io
import logging
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ontology.files import replace_atomically
from perception.confirmation import THUMBNAIL_SIDE
from perception.features import Features, SiftParams

FORMAT_VERSION = "3"

log = logging.getLogger(__name__)


def cache_key(image_bytes: bytes, params: SiftParams) -> str:
    digest = hashlib.sha256()
    digest.update(
        f"credalmap-sift-cache/{FORMAT_VERSION}/{params.as_key()}/{THUMBNAIL_SIDE}/".encode()
    )
    digest.update(image_bytes)
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class Described:
    """A template image's features and its thumbnail (``perception.confirmation``)."""

    features: Features
    thumbnail: np.ndarray


class FeatureCache:
    """Entries stored as ``<key>.npz`` files in one directory (created on first write)."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def get(self, key: str) -> Described | None:
        """The cached entry, or None when absent or unreadable."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as entry:
                points = entry["points"]
                sizes = entry["sizes"]
                angles = entry["angles"]
                descriptors = entry["descriptors"]
                width, height = (int(v) for v in entry["size"])
                small = entry["thumbnail"]
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
            log.warning("ignoring unreadable cache entry %s (%s)", path, error)
            return None
        features = Features(points, sizes, angles, descriptors, width, height)
        if not (_well_formed(features) and _well_formed_thumbnail(small)):
            log.warning("ignoring malformed cache entry %s", path)
            return None
        return Described(features, small)

    def put(self, key: str, described: Described) -> None:
        """Store atomically (write a temporary file, then rename), so readers never see
        half an entry even when several processes fill the cache at once."""
        buffer = io.BytesIO()
        features = described.features
        np.savez(
            buffer,
            points=features.points,
            sizes=features.sizes,
            angles=features.angles,
            descriptors=features.descriptors,
            size=np.array([features.width, features.height], dtype=np.int64),
            thumbnail=described.thumbnail,
        )
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            replace_atomically(self.path(key), buffer.getvalue())
        except OSError as error:
            log.warning("cannot write feature cache entry %s (%s)", self.path(key), error)


def _well_formed_thumbnail(small: np.ndarray) -> bool:
    return small.dtype == np.uint8 and small.ndim == 2 and small.size > 0


def _well_formed(features: Features) -> bool:
    count = len(features.points)
    arrays = (features.points, features.sizes, features.angles, features.descriptors)
    return (
        all(a.dtype == np.float32 for a in arrays)
        and features.points.shape == (count, 2)
        and features.sizes.shape == (count,)
        and features.angles.shape == (count,)
        and features.descriptors.shape == (count, 128)
        and features.width > 0
        and features.height > 0
    )
