"""The service's current ontology: versioned in the store, mirrored to an editable file.

Every accepted version is kept in SQLite; observations record the version they were
classified with, so replaying a map after an edit reproduces what was accepted. A new
ontology is checked against every stored map (``api.service.ontology_fit``): one that
lacks concepts a map uses is refused unless forced, and a forced one leaves those maps
refused (``misfit``) until an ontology fits them again. The copy in the data dir is for
people: edits to it are picked up by polling its mtime, validated exactly like
``PUT /ontology`` (never forced), and a bad edit is logged and ignored (the old ontology
stays in force, and ``/health`` shows the error until the file is fixed).
"""

from __future__ import annotations

import asyncio
import logging
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import ontology
from api.service.limits import Limits
from api.service.ontology_fit import MapsMisfitError, Misfit, misfits
from api.service.store import OntologyVersion, Store
from credal.grounding import Grounder, GroundingError
from ontology.errors import Diagnostic, InternalError, OntologyError
from ontology.files import replace_atomically
from ontology.grounding import NotClassifiableError, require_classifiable
from ontology.model import Ontology

log = logging.getLogger("credalmap.ontology")


@dataclass(frozen=True)
class CurrentOntology:
    version: int
    text: str
    source: str
    created: str
    ontology: Ontology


class KnowledgeBase:
    """Holds the ontology in force and swaps it atomically when a valid one arrives."""

    def __init__(self, store: Store, file_path: Path, limits: Limits) -> None:
        self._store = store
        self._file = file_path
        self._limits = limits
        self._lock = threading.Lock()
        self._parsed = lru_cache(maxsize=8)(self._parse_version)
        self.file_error: str | None = None
        #: The maps a rejected file edit would not have fitted (shown to writers only).
        self.file_misfits: tuple[Misfit, ...] = ()
        latest = store.latest_ontology_version() or store.add_ontology_version(
            ontology.DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8"), "bundled"
        )
        self._current = self._make_current(latest)
        self._misfits = {m.map_id: m for m in misfits(self._current.ontology, store)}
        self._file_stamp: tuple[int, int] | None = None
        if file_path.exists():
            self.check_file()  # an edit made while the service was down
        else:
            self._write_file(latest.text)

    @property
    def current(self) -> CurrentOntology:
        return self._current

    def ontology_of_version(self, version: int) -> Ontology:
        """The ontology an observation was classified with (parsed once, then cached)."""
        return self._parsed(version)

    def _parse_version(self, version: int) -> Ontology:
        if version == self._current.version:
            return self._current.ontology
        stored = self._store.ontology_version(version)
        if stored is None:
            raise InternalError(f"ontology version {version} is not in the store, which "
                                "keeps every version the log names")
        return ontology.parse(stored.text, f"<ontology version {version}>")

    def _make_current(self, stored: OntologyVersion) -> CurrentOntology:
        parsed = ontology.parse(stored.text, f"<ontology version {stored.version}>")
        return CurrentOntology(stored.version, stored.text, stored.source, stored.created, parsed)

    @property
    def misfits(self) -> tuple[Misfit, ...]:
        """The stored maps the ontology in force does not fit (after a forced swap)."""
        return tuple(self._misfits.values())

    def misfit(self, map_id: str) -> Misfit | None:
        """Why the ontology in force does not fit this map, or None when it does."""
        return self._misfits.get(map_id)

    def forget_map(self, map_id: str) -> None:
        """A deleted map stands in the way of no ontology."""
        self._misfits.pop(map_id, None)

    def replace(self, text: str, source: str, *, origin: str = "<request>",
                force: bool = False) -> CurrentOntology:
        """Validate ``text`` and make it current; raises ``OntologyError`` and keeps the old.

        ``origin`` names the text in diagnostics (``<request>:3:7: ...`` or the file path).
        ``MapsMisfitError`` when stored maps use concepts it lacks, unless ``force``.
        """
        parsed = ontology.parse(text, origin)
        check_usable(parsed, origin, self._limits)
        with self._lock:
            found = misfits(parsed, self._store)
            if found and not force:
                raise MapsMisfitError(found)
            self._misfits = {m.map_id: m for m in found}
            if text == self._current.text:
                return self._current
            stored = self._store.add_ontology_version(text, source)
            self._current = CurrentOntology(stored.version, text, source, stored.created, parsed)
            if source != "file":
                self._write_file(text)
        log.info("ontology version %d is now current (from %s)%s", stored.version, source,
                 f"; {len(found)} map(s) do not fit it" if found else "")
        return self._current

    def restore(self, version: int, *, force: bool = False) -> CurrentOntology:
        """Make the text of an earlier version current (as a new version whose source
        is ``restore``), checked as ``replace`` checks; ``KeyError`` for no such version."""
        stored = self._store.ontology_version(version)
        if stored is None:
            raise KeyError(version)
        return self.replace(stored.text, "restore", origin=f"<ontology version {version}>",
                            force=force)

    # -- the editable file ------------------------------------------------------
    def _stamp(self) -> tuple[int, int] | None:
        try:
            st = self._file.stat()
        except FileNotFoundError:
            return None
        return st.st_mtime_ns, st.st_size

    def _write_file(self, text: str) -> None:
        """Atomic replace, so a person's editor never sees half a file."""
        self._file.parent.mkdir(parents=True, exist_ok=True)
        replace_atomically(self._file, text)
        self._file_stamp = self._stamp()
        self._file_accepted()

    def check_file(self) -> None:
        """Reload the file if it changed since last seen; log and keep the old if invalid."""
        stamp = self._stamp()
        if stamp is None or stamp == self._file_stamp:
            return
        self._file_stamp = stamp
        try:
            text = self._file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            self._reject_file(f"{self._file}: cannot read: {error}")
            return
        if text == self._current.text:
            self._file_accepted()
            return
        try:
            self.replace(text, "file", origin=str(self._file))
        except OntologyError as error:
            self._reject_file(str(error))
            return
        except MapsMisfitError as error:
            # The error names maps, private ones too: /health shows them to writers only.
            self.file_misfits = error.misfits
            self._reject_file(f"{self._file}: not loaded: {len(error.misfits)} stored map(s) "
                              "use concepts it lacks (GET /health with the write token "
                              "lists them)", detail="\n".join(error.details))
            return
        self._file_accepted()

    def _file_accepted(self) -> None:
        self.file_error = None
        self.file_misfits = ()

    def _reject_file(self, message: str, detail: str = "") -> None:
        self.file_error = message
        log.error("ontology file edit rejected, version %d stays in force:\n%s",
                  self._current.version, "\n".join(filter(None, (message, detail))))

    async def watch(self, interval: float) -> None:
        """Background task: poll the file's mtime until cancelled."""
        while True:
            await asyncio.sleep(interval)
            try:
                await asyncio.to_thread(self.check_file)
            except Exception:  # a watcher that dies silently would be worse than a log line
                log.exception("ontology file watcher failed; retrying")


def check_usable(candidate: Ontology, origin: str, limits: Limits) -> None:
    """A valid ontology the service cannot classify with (no place or object root, in
    ``ontology.require_classifiable``'s words; no object labels, no place concept below
    the root, definitions nested deeper than grounding follows, a place with one object
    over the grounding budget) would break every map: refuse it too."""
    try:
        require_classifiable(candidate)
    except NotClassifiableError as error:
        raise _unusable(origin, "classification", str(error)) from error
    try:
        grounder = Grounder(candidate)
    except GroundingError as error:
        raise _unusable(origin, "classification", str(error)) from error
    root = grounder.vocabulary.place_root
    if not [c for c in candidate.concepts_under(root) if c != root]:
        raise _unusable(origin, "maps", f"no place concept is below {root!r}")
    labels = grounder.vocabulary.labels
    too_deep = grounder.cost(grounder.classes(dict.fromkeys(labels, 1))).too_deep()
    if too_deep is not None:
        raise _unusable(origin, "classification", too_deep)
    for label in labels:
        refusal = limits.grounding_refusal(grounder.cost(grounder.classes({label: 1})),
                                           f"a place holding one {label}")
        if refusal is not None:
            raise _unusable(origin, "classification", refusal)


def _unusable(origin: str, what: str, why: str) -> OntologyError:
    return OntologyError([Diagnostic(None, f"{origin}: unusable for {what}: {why}")])
