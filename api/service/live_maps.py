"""The maps the service serves: each one a ``TopologicalMap`` rebuilt from its log.

``MapRegistry`` applies an observation to the live map, then commits it to the log
before the answer; if either fails the live map is dropped and rebuilt from the log.
Every ``checkpoint_every`` observations it records a checkpoint digest and a snapshot,
and a restart restores the newest snapshot that passes its checks and replays the rest;
language events are replayed at the point they were made. Why: docs/design.md §8.2-8.4.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from api.service.classifier import Classifier
from api.service.errors import ApiError, BadRequest, Conflict, Gone, NotFound, no_such_map
from api.service.knowledge import KnowledgeBase
from api.service.map_language import LanguageStateError, MapLanguage, check_readable
from api.service.observations import map_objects_of
from api.service.ontology_fit import map_misfit_error
from api.service.settings import Settings
from api.service.store import LanguageEvent, MapRecord, MapSnapshot, Store, StoredObservation
from api.service.tokens import digest, new_token
from credal.labels import region_labels
from mapping.errors import MapInputError
from mapping.filter import FilterSettings
from mapping.frame import RelativeMeasurement
from mapping.label_prior import PriorSource
from mapping.language import DEFAULT_SPEAKER, Question
from mapping.regions import RegionChange
from mapping.sighting import Objects
from mapping.snapshot import SnapshotError
from mapping.topological_map import RegionGone, RegionSummary, TopologicalMap
from ontology.errors import InputError, InternalError

log = logging.getLogger("credalmap.maps")


@dataclass
class LiveMap:
    """A map in memory. ``lock`` guards ``topological_map`` and ``observations``."""

    record: MapRecord
    topological_map: TopologicalMap | None = None
    observations: int = 0
    lock: threading.RLock = field(default_factory=threading.RLock)
    #: The ontology version the next prior is computed with (set per observation).
    ontology_version: int = 0
    language: MapLanguage | None = None

    def ready(self) -> TopologicalMap:
        """The map, which exists once ``MapRegistry.get`` has replayed it."""
        if self.topological_map is None:
            raise InternalError(f"map {self.record.id!r} was used before its replay")
        return self.topological_map

    def said(self) -> MapLanguage:
        """The map's language state, which exists once the map does."""
        if self.language is None:
            raise InternalError(f"map {self.record.id!r} was used before its replay")
        return self.language

    def region(self, region_id: int) -> RegionSummary:
        """Region ``region_id``; ``Gone`` (410, naming where its poses went) when it has no
        poses any more, ``NotFound`` when the map never had it."""
        topological_map = self.ready()
        try:
            return topological_map.region(region_id)
        except RegionGone as gone:
            raise Gone(f"map {self.record.id!r}: {gone}", list(gone.into)) from gone
        except MapInputError as error:
            known = [r.id for r in topological_map.regions()]
            raise NotFound(f"map {self.record.id!r} has no region {region_id}; regions: "
                           f"{known}") from error

    def region_of_pose(self, pose: int) -> RegionSummary:
        if not 0 <= pose < self.observations:
            raise NotFound(f"map {self.record.id!r} has no pose {pose}; poses: "
                           f"0..{self.observations - 1}")
        return self.ready().region_of_pose(pose)


@dataclass(frozen=True)
class Accepted:
    pose: int
    observations: int
    region: int | None


class MapRegistry:
    def __init__(self, store: Store, knowledge: KnowledgeBase, classifier: Classifier,
                 settings: Settings) -> None:
        self._store = store
        self._knowledge = knowledge
        self._classifier = classifier
        self._settings = settings
        self._live: dict[str, LiveMap] = {}
        self._lock = threading.Lock()

    # -- lifecycle ---------------------------------------------------------------------
    def create(self, map_id: str, *, private: bool, seed: int) -> tuple[MapRecord, str | None]:
        """The new map and, for a private map, its read token (never stored in clear)."""
        token = new_token() if private else None
        labels = tuple(region_labels(self._knowledge.current.ontology))
        record = self._store.create_map(
            map_id, private=private, read_token_hash=digest(token) if token else None,
            seed=seed, labels=labels,
        )
        if record is None:
            raise Conflict(f"map {map_id!r} already exists")
        return record, token

    def record(self, map_id: str) -> MapRecord:
        record = self._store.get_map(map_id)
        if record is None:
            raise no_such_map(map_id)
        return record

    def delete(self, map_id: str) -> None:
        with self._lock:
            self._live.pop(map_id, None)
            if not self._store.delete_map(map_id):
                raise no_such_map(map_id)
            self._knowledge.forget_map(map_id)

    def get(self, map_id: str) -> LiveMap:
        """The live map, replayed from its log on first use; 409 while the ontology in
        force lacks concepts the map uses (``api.service.ontology_fit``)."""
        misfit = self._knowledge.misfit(map_id)
        if misfit is not None:
            raise map_misfit_error(misfit, self._knowledge.current.version)
        with self._lock:
            live = self._live.get(map_id)
            if live is None:
                live = LiveMap(self.record(map_id))
                self._live[map_id] = live
        with live.lock:
            if live.topological_map is None:
                self._replay(live)
        return live

    def warm_up(self) -> None:
        """Replay every map now (a background thread at start-up), so the first query after
        a restart does not pay for it."""
        for record in self._store.list_maps():
            try:
                self.get(record.id)
            except NotFound:
                continue  # deleted meanwhile
            except Conflict:
                continue  # the ontology in force does not fit it: replayed once it does
            except Exception:  # one broken log must not keep the other maps cold
                log.exception("map %r: replay failed", record.id)

    # -- observations --------------------------------------------------------------------
    def observe(self, map_id: str, payload: dict[str, Any], image: bytes | None) -> Accepted:
        """Apply and log one observation; nothing is written if it is refused."""
        live = self.get(map_id)
        with live.lock:
            seq = live.observations
            for m in payload["relative"]:
                if not 0 <= m["target"] < seq:
                    raise BadRequest(f"relative measurement to pose {m['target']}: only poses "
                                     f"0..{seq - 1} exist before pose {seq}")
            version = self._knowledge.current.version
            if payload.get("label_text"):
                live.said().check(payload["label_text"])
            # Unknown labels are refused here, before the log or the map is touched.
            self._classifier.classify(
                {k: v for k, v in payload["objects"].items() if v > 0}, version
            )
            # Apply, then commit (a short transaction, so the store is not held while the
            # particles update). If either fails the live map is dropped, to be rebuilt
            # from the log, which holds exactly the observations that were answered 201.
            # A refusal from the filter itself (an ill-posed pose graph) comes after the
            # particles moved, so it drops the live map too.
            with self._applying(map_id, live, refusals_changed_nothing=False):
                self._apply(live, payload, image, version)
                self._store.append_observation(map_id, seq, version, payload, image)
            live.observations = seq + 1
            if live.observations % self._settings.checkpoint_every == 0:
                checkpoint = state_digest(live)
                self._store.put_checkpoint(map_id, seq, checkpoint)
                self._put_snapshot(live, version, checkpoint)
            region = live.ready().region_of_pose(seq).id
        return Accepted(seq, seq + 1, region)

    def region_changes(self, map_id: str, since: int) -> list[RegionChange]:
        """The regions that lost poses at the observations after the first ``since``."""
        live = self.get(map_id)
        with live.lock:
            return live.ready().region_changes(since)

    # -- language --------------------------------------------------------------------
    def describe(self, map_id: str, text: str, speaker: str = DEFAULT_SPEAKER) -> None:
        """Ground and apply a description, then log it; a refused one writes nothing."""
        check_readable(text)

        def apply(live: LiveMap) -> LanguageEvent:
            live.said().describe(live.ready(), text, live.observations, speaker=speaker)
            return LanguageEvent(live.observations, "description",
                                 {"text": text, "speaker": speaker})

        self._said(map_id, apply)

    def answer(self, map_id: str, question_id: str, yes: bool) -> None:
        """Fold an answer in, then log it."""
        def apply(live: LiveMap) -> LanguageEvent:
            live.said().answer(live.ready(), question_id, yes)
            return LanguageEvent(live.observations, "answer",
                                 {"question_id": question_id, "yes": yes})

        self._said(map_id, apply)

    def suggested_question(self, map_id: str) -> tuple[Question | None, bool]:
        """(the question worth asking now, whether it was asked): the one asked while
        nothing changed, else the one ``ask`` would ask now; changes nothing."""
        live = self.get(map_id)
        with live.lock:
            said = live.said()
            return said.suggest(live.ready(), time.time()), said.asked is not None

    def ask(self, map_id: str) -> Question | None:
        """Ask the question worth asking now: the one already asked while nothing
        changed, else a new one (logged with the time it was chosen at, so a replay asks
        it again), or None."""
        live = self.get(map_id)
        with live.lock:
            if live.said().asked is not None:
                return live.said().asked
            now = time.time()
            with self._applying(map_id, live):
                question = live.said().ask(live.ready(), now)
                if question is not None:
                    self._store.append_language_event(map_id, LanguageEvent(
                        live.observations, "question", {"now": now, "id": question.id}))
            return question

    def _said(self, map_id: str, apply: Callable[[LiveMap], LanguageEvent]) -> None:
        live = self.get(map_id)
        with live.lock, self._applying(map_id, live):
            self._store.append_language_event(map_id, apply(live))

    @contextmanager
    def _applying(self, map_id: str, live: LiveMap,
                  refusals_changed_nothing: bool = True) -> Iterator[None]:
        """Apply-then-commit: an API refusal is raised before anything changed (unless the
        caller says otherwise); any other failure drops the live map, to be rebuilt from
        the log, which holds exactly what was answered with success."""
        try:
            yield
        except ApiError:
            if not refusals_changed_nothing:
                self._evict(map_id, live)
            raise
        except sqlite3.IntegrityError as error:  # the map was deleted meanwhile
            self._evict(map_id, live)
            raise no_such_map(map_id) from error
        except BaseException:
            self._evict(map_id, live)
            raise

    def _evict(self, map_id: str, live: LiveMap) -> None:
        with self._lock:
            if self._live.get(map_id) is live:
                del self._live[map_id]
        live.topological_map = None
        live.language = None

    def _new_map(self, live: LiveMap) -> TopologicalMap:
        return TopologicalMap(live.record.labels, self._prior_source(live),
                              seed=live.record.seed)

    def _prior_source(self, live: LiveMap) -> PriorSource:
        """The credal prior of an object set, under the ontology of the observation being
        applied (``live.ontology_version``)."""
        def prior_of(objects: Objects) -> dict[str, tuple[float, float]]:
            result = self._classifier.label_intervals(objects, live.ontology_version)
            return {label: result.intervals[label] for label in live.record.labels
                    if label in result.intervals}

        return prior_of

    def _apply(self, live: LiveMap, payload: dict[str, Any], image: bytes | None,
               ontology_version: int) -> None:
        if live.topological_map is None:
            live.topological_map = self._new_map(live)
            live.language = MapLanguage(live.record.labels)
        live.ontology_version = ontology_version
        try:
            live.topological_map.observe(
                tuple(payload["odometry"]),
                map_objects_of(payload),
                [RelativeMeasurement(m["target"], tuple(m["pose"]), tuple(m["sigmas"]))
                 for m in payload["relative"]],
                image=image,
                timestamp=payload["timestamp"],
            )
        except InputError as error:  # the map's own checks (e.g. a measurement target)
            raise BadRequest(str(error)) from error
        except RuntimeError as error:
            if type(error) is not RuntimeError:  # InternalError, RecursionError: bugs
                raise
            # gtsam's only exception type: an ill-posed pose problem (e.g. a huge odometry
            # jump next to centimetre noise). The observation is refused, not the map.
            log.warning("map %r: observation refused by the pose solver", live.record.id,
                        exc_info=True)
            first_line = next((ln for ln in str(error).splitlines() if ln.strip()), "")
            raise BadRequest(f"the map cannot take this observation: the pose solver "
                             f"failed ({first_line.strip()}); check the odometry and "
                             "relative measurements") from error
        language = live.said()
        language.map_changed(live.topological_map)
        if payload.get("label_text"):
            # An observation's egocentric text is a description made at that stop.
            language.describe(live.topological_map, payload["label_text"],
                              live.observations + 1, source="observation")

    def _put_snapshot(self, live: LiveMap, ontology_version: int, digest: str) -> None:
        """Snapshot the map just after an observation was committed. Only an accelerator of
        the next replay: a failure is logged, and the observation stays accepted."""
        try:
            self._store.put_snapshot(live.record.id, MapSnapshot(
                live.observations, ontology_version, digest, live.ready().snapshot(),
                live.said().state()))
        except sqlite3.IntegrityError:
            pass  # the map was deleted meanwhile: nothing to accelerate
        except Exception:
            log.exception("map %r: the snapshot at %d observations was not written",
                          live.record.id, live.observations)

    def _replay(self, live: LiveMap) -> None:
        """Rebuild the map: from its latest valid snapshot, else from the empty map, then
        the observations and language events after that point, in their order."""
        start = self._restore_snapshot(live)
        if start == 0:
            live.topological_map = self._new_map(live)
            live.language = MapLanguage(live.record.labels)
        checkpoint = self._store.checkpoint(live.record.id)
        entries: list[StoredObservation] = self._store.observations(live.record.id, start - 1)
        said: dict[int, list[LanguageEvent]] = {}  # by the observation count they followed
        for event in self._store.language_events(live.record.id):
            if event.after >= start:  # the others are inside the snapshot
                said.setdefault(event.after, []).append(event)
        for entry in entries:
            live.observations = entry.seq
            for event in said.pop(entry.seq, []):
                self._replay_event(live, event)
            try:
                self._apply(live, entry.payload, entry.image, entry.ontology_version)
            except BadRequest:  # a logged label_text the grammar cannot read
                log.warning("map %r: observation %d: its label_text was not taken on "
                            "replay", live.record.id, entry.seq, exc_info=True)
            if checkpoint and entry.seq == checkpoint[0] and state_digest(live) != checkpoint[1]:
                log.error("map %r: replaying observations 0..%d did not reproduce the "
                          "checkpointed state (library versions changed?)",
                          live.record.id, entry.seq)
        live.observations = start + len(entries)
        for event in said.pop(live.observations, []):
            self._replay_event(live, event)

    def _restore_snapshot(self, live: LiveMap) -> int:
        """Restore the newest snapshot that passes every check and return its observation
        count; 0 (and nothing set) when there is none. A snapshot that fails is logged and
        skipped: the log, not the snapshot, is the state of record."""
        map_id = live.record.id
        for observations in self._store.snapshot_points(map_id):
            try:
                restored = self._restored(live, self._store.snapshot(map_id, observations))
            except (SnapshotError, LanguageStateError, json.JSONDecodeError, KeyError) as error:
                # KeyError: the snapshot was deleted meanwhile (``Store.snapshot``)
                log.warning("map %r: snapshot at %d observations ignored: %s", map_id,
                            observations, error)
                continue
            live.topological_map, live.language, live.ontology_version = restored
            live.observations = observations
            return observations
        return 0

    def _restored(self, live: LiveMap, snapshot: MapSnapshot
                  ) -> tuple[TopologicalMap, MapLanguage, int]:
        """The map and language a snapshot holds, checked against the log (the ontology
        version of its last observation) and against its own digest of the map JSON."""
        logged = self._store.ontology_version_of(live.record.id, snapshot.observations - 1)
        if logged is None:
            raise SnapshotError(f"the log has fewer than {snapshot.observations} observations")
        if logged != snapshot.ontology_version:
            raise SnapshotError(f"made with ontology version {snapshot.ontology_version}, "
                                f"the log says {logged}")
        # The filter settings a new map gets: a snapshot made with others is refused.
        topological_map = TopologicalMap.restore(
            snapshot.map, live.record.labels, self._prior_source(live),
            settings=FilterSettings())
        if map_digest(topological_map) != snapshot.digest:
            raise SnapshotError("the restored map differs from the one snapshotted "
                                "(digest mismatch)")
        language = MapLanguage.replayed(live.record.labels, snapshot.language)
        return topological_map, language, snapshot.ontology_version

    def _replay_event(self, live: LiveMap, event: LanguageEvent) -> None:
        language, topological_map = live.said(), live.ready()
        try:
            if event.kind == "description":
                language.describe(topological_map, event.payload["text"], event.after,
                                  speaker=event.payload.get("speaker", DEFAULT_SPEAKER))
            elif event.kind == "answer":
                language.answer(topological_map, event.payload["question_id"],
                                event.payload["yes"])
            elif event.kind == "question":
                asked = language.ask(topological_map, event.payload["now"])
                if asked is None or asked.id != event.payload["id"]:
                    log.error("map %r: replay asked %s instead of question %r",
                              live.record.id, asked and asked.id, event.payload["id"])
        except ApiError:
            log.error("map %r: the logged %s %r could not be replayed", live.record.id,
                      event.kind, event.payload, exc_info=True)


def state_digest(live: LiveMap) -> str:
    return map_digest(live.ready())


def map_digest(topological_map: TopologicalMap) -> str:
    """SHA-256 of the map's JSON: what replay checkpoints and snapshots are checked by."""
    text = json.dumps(topological_map.to_json(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()
