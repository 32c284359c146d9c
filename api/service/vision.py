"""Objects in uploaded images: SIFT template detection with the service's template
library (``<data dir>/templates/<Concept>/*.png``) or one uploaded with the request.

Nothing from a request becomes a path: an uploaded template is written into a fresh
temporary folder under a name the service makes up (``<Concept>/<n>.png``), where the
concept is checked against the ontology first, and the folder is removed once its SIFT
features are computed. Frames are decoded from memory.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path

from api.service.errors import BadRequest, PayloadTooLarge
from api.service.knowledge import KnowledgeBase
from credal.objects import ObjectEvidence
from perception.detector import Detector
from perception.errors import ImageError, PerceptionInputError, TemplateLibraryError
from perception.images import decode_gray
from perception.library import TemplateLibrary
from perception.likelihoods import to_evidence

log = logging.getLogger("credalmap.templates")

#: A stamp of a folder tree: every file's path, mtime and size.
Stamp = tuple[tuple[str, int, int], ...]


def _stamp(folder: Path) -> Stamp:
    return tuple(
        (str(p.relative_to(folder)), p.stat().st_mtime_ns, p.stat().st_size)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.relative_to(folder).parts[0].startswith(".")
    )


def _inside(path: Path, folder: Path) -> Path | str:
    return path.relative_to(folder) if path.is_relative_to(folder) else ""


class Vision:
    def __init__(self, templates_dir: Path, knowledge: KnowledgeBase, max_image_bytes: int,
                 max_pixels: int) -> None:
        self._templates_dir = templates_dir
        self._knowledge = knowledge
        self._max_image_bytes = max_image_bytes
        self._max_pixels = max_pixels
        self._lock = threading.Lock()
        self._cached: tuple[Stamp, int, TemplateLibrary] | None = None

    def check_size(self, data: bytes, what: str) -> None:
        if len(data) > self._max_image_bytes:
            raise PayloadTooLarge(f"{what} is {len(data)} bytes; the limit is "
                                  f"{self._max_image_bytes}")

    def service_library(self) -> TemplateLibrary:
        """The data dir's library, reloaded when a file in it or the ontology changed."""
        folder = self._templates_dir
        if not folder.is_dir():
            raise BadRequest(f"the service has no template library (put images in "
                             f"<data dir>/{folder.name}/<Concept>/) and none was uploaded")
        version = self._knowledge.current.version
        with self._lock:
            stamp = _stamp(folder)
            if self._cached is None or self._cached[:2] != (stamp, version):
                library = self._load(folder, f"template library {folder.name}/")
                self._cached = (stamp, version, library)
            return self._cached[2]

    def uploaded_library(self, templates: Sequence[tuple[str, bytes]]) -> TemplateLibrary:
        """A library from (concept, image bytes) pairs sent with the request."""
        concepts = set(self._knowledge.current.ontology.concepts)
        for number, (concept, data) in enumerate(templates, start=1):
            if concept not in concepts:
                raise BadRequest(f"uploaded template {number}: {concept!r} is not a concept "
                                 "of the ontology")
            self.check_size(data, f"uploaded template {number}")
        folder = Path(tempfile.mkdtemp(prefix="credalmap-templates-"))
        try:
            for number, (concept, data) in enumerate(templates, start=1):
                (folder / concept).mkdir(exist_ok=True)
                # The library selects files by suffix; decoding goes by content, so a
                # JPEG named .png still reads as the JPEG it is.
                (folder / concept / f"{number}.png").write_bytes(data)
            return self._load(folder, "uploaded templates")
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    def _load(self, folder: Path, what: str) -> TemplateLibrary:
        """Load and log its warnings; errors and warnings name the file inside the
        library, never the temporary folder an upload sits in."""
        try:
            library = TemplateLibrary.load(folder, self._knowledge.current.ontology.concepts,
                                           max_pixels=self._max_pixels)
        except (TemplateLibraryError, ImageError) as error:
            raise BadRequest(f"{what}: {_inside(error.path, folder)}: {error.reason}"
                             ) from error
        for warning in library.warnings:
            log.warning("%s: %s: %s", what, _inside(warning.path, folder), warning.reason)
        return library

    def detect(self, library: TemplateLibrary, image: bytes) -> list[ObjectEvidence]:
        """One ``ObjectEvidence`` per object instance detected in the image."""
        self.check_size(image, "the image")
        try:
            gray = decode_gray(image, "uploaded image", self._max_pixels)
            return to_evidence(Detector(library).detect(gray))
        except PerceptionInputError as error:
            raise BadRequest(str(error)) from error
