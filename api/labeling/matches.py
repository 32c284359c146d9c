"""Image matches for loop closures in a labeling run: computed once, journalled.

The filter asks whether two stops' images show one view (``ImageMatchValidator``,
``mapping.closure_validation``); ``TourViews`` answers from the journal
``matches.jsonl`` when an earlier run already matched the pair, else matches the two
images (``perception.relative.FrameMatcher``, each frame's features computed once) and
appends the match. So a resumed run decides its loop closures on the numbers the first
run saw, and a run's map does not depend on where its frames were detected. Pairs are
named by the frames' dataset indices. ``ImageFiles`` gives the filter stage every
frame's image as a file: a folder's own, or a bag's written to a temporary folder.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from api.labeling.journal import JsonLines
from api.labeling.source import Dataset
from mapping.closure_validation import ViewCriteria, ViewMatch
from mapping.frame import Frame
from perception.errors import PerceptionError
from perception.relative import FrameMatcher, RelativeParams

MATCHES_NAME = "matches.jsonl"
SYNC_EVERY_SECONDS = 5.0


def match_params() -> RelativeParams:
    """Frame matching for loop closures: the 500 strongest keypoints of a frame at up to
    480 pixels, RANSAC looking for models of the validator's minimum of inliers: enough
    to tell a revisit from a look-alike room, a few milliseconds a pair (docs/design.md
    §6.4)."""
    from perception.features import SiftParams

    return RelativeParams(sift=SiftParams(max_side=480, max_features=500),
                          min_inliers=ViewCriteria().min_inliers)


@dataclass
class MatchCounts:
    """Pairs matched in this run (``computed``), taken from the journal of an earlier one
    (``journalled``), and of those pairs how many had an image that could not be read
    (``unreadable``: no match)."""

    computed: int = 0
    journalled: int = 0
    unreadable: int = 0


class TourViews:
    """The filter's ``ViewMatcher`` for a labeling run (module docstring)."""

    def __init__(self, path: Path, fingerprint: str, sources: Sequence[int],
                 params: RelativeParams | None = None) -> None:
        self.params = params or match_params()
        digest = hashlib.sha256(f"{fingerprint}|{self.params!r}".encode()).hexdigest()
        self._lines = JsonLines(path, digest, _decoded)
        self._known = dict(self._lines.loaded)
        self._earlier = set(self._known)
        self._sources = list(sources)
        self._matcher = FrameMatcher(self.params)
        self._last_sync = time.monotonic()
        self.counts = MatchCounts()

    def __call__(self, new: Frame, old: Frame) -> ViewMatch:
        """The match of the two frames' images; an image that cannot be read matches
        nothing."""
        key = (self._sources[new.index], self._sources[old.index])
        if key in self._known:
            if key in self._earlier:
                self._earlier.discard(key)
                self.counts.journalled += 1
            return self._known[key]
        try:
            found = self._matcher.match(key[1], old.image, key[0], new.image)
            view = ViewMatch(found.inliers, found.coverage)
        except PerceptionError:
            view = ViewMatch(0, 0.0)
            self.counts.unreadable += 1
        self._known[key] = view
        self.counts.computed += 1
        now = time.monotonic()
        sync = now - self._last_sync >= SYNC_EVERY_SECONDS
        self._last_sync = now if sync else self._last_sync
        self._lines.write([{"new": key[0], "old": key[1], "inliers": view.inliers,
                            "coverage": view.coverage}], sync=sync)
        return view

    def close(self) -> None:
        self._lines.close()


def _decoded(record: dict) -> tuple[tuple[int, int], ViewMatch]:
    return ((int(record["new"]), int(record["old"])),
            ViewMatch(int(record["inliers"]), float(record["coverage"])))


class ImageFiles:
    """Every frame's image as a file the filter stage can read again: a folder's image
    where it is, a bag's bytes written once to ``folder`` (a temporary folder: a
    resumed run reads the bag again)."""

    def __init__(self, dataset: Dataset, folder: Path) -> None:
        self.dataset = dataset
        self.folder = folder

    def kept(self, frame: Frame) -> Frame:
        """``frame`` with its image as an absolute path (None stays None)."""
        if frame.image is None:
            return frame
        if isinstance(frame.image, str):
            return replace(frame, image=str((self.dataset.path / frame.image).resolve()))
        extension = ".png" if frame.image.startswith(b"\x89PNG") else ".jpg"
        path = self.folder / f"{frame.index:08d}{extension}"
        path.write_bytes(frame.image)
        return replace(frame, image=str(path))
