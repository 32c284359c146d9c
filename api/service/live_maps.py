"""The maps the service serves: each one a ``TopologicalMap`` rebuilt from its log.

``MapRegistry`` commits an observation to the log while it applies it to the live map
(a row the map refuses is deleted again), records it as acknowledged
(``api.service.acknowledged``) and publishes the new state for readers
(``api.service.published``) before the answer; if applying or committing fails the live
map is dropped and rebuilt from the log. Every ``checkpoint_every`` observations,
or less often on a large map (``snapshot_due``), it records a checkpoint digest and a
snapshot, and a restart restores the newest
snapshot that passes its checks (``api.service.snapshots``) and replays the rest;
language events are replayed at the point they were made. Why: docs/design.md §8.2-8.4,
§8.9-8.10.
"""

from __future__ import annotations

import gc
import logging
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any

from api.service.acknowledged import Acknowledged, Acknowledgements
from api.service.classifier import Classifier
from api.service.errors import ApiError, BadRequest, Conflict, NotFound, no_such_map
from api.service.knowledge import KnowledgeBase
from api.service.map_language import MapLanguage, check_readable
from api.service.observations import map_objects_of, observe_stored
from api.service.ontology_fit import map_misfit_error
from api.service.published import PublishedMap, published
from api.service.settings import Settings
from api.service.snapshots import map_digest, restored
from api.service.store import (
    LanguageEvent,
    LogDigest,
    MapRecord,
    MapSnapshot,
    Store,
    StoredObservation,
    image_digest,
    payload_text,
)
from api.service.tokens import digest, new_token
from credal.labels import region_labels
from mapping.label_prior import PriorSource
from mapping.language import DEFAULT_SPEAKER, Question
from mapping.regions import RegionChange
from mapping.sighting import Objects
from mapping.topological_map import TopologicalMap
from ontology.errors import InputError, InternalError

log = logging.getLogger("credalmap.maps")

SNAPSHOT_FRACTION = 20
"""A map is snapshotted once its observations since the last snapshot reach the
checkpoint interval and a ``1 / SNAPSHOT_FRACTION`` of its observations: a snapshot
costs time in proportion to the map's size, a step does not, so a fixed interval would
make a large map's ingestion pay mostly for snapshots; this bounds their share, and the
replay after a restart to a twentieth of the map."""


def settle_heap(generation: int = 1) -> None:
    """Collect the generations up to ``generation``, then move every object the collector
    tracks to its permanent generation, out of later collections. The maps are
    long-lived and large (at 1,000 nodes a full collection walks them for 60 ms of CPU,
    100-300 ms on a busy machine, holding the interpreter lock: readers wait that long),
    and the collector walks them all again each time the heap grew by a quarter. Called
    once the maps are warm and after each snapshot, with the young generations only (after
    the replays of a 1,000-node map and another, a full collection found nothing to free
    and held the interpreter lock for 0.15 s, a read's wait right after a restart); an object
    freed by its reference count is freed as ever, only cycles among the frozen stay
    (the map's states avoid them, ``mapping.particle``) until ``Services.close``
    unfreezes them. Why: docs/design.md §8.10."""
    gc.collect(generation)
    gc.freeze()


def _snapshot_failed(map_id: str, observations: int, error: BaseException | None) -> None:
    """Log a snapshot that was not written (none when ``error`` is None): the log is the
    state of record, so the map goes on."""
    if error is None or isinstance(error, sqlite3.IntegrityError):
        return  # written, or the map was deleted meanwhile: nothing to accelerate
    log.error("map %r: the snapshot at %d observations was not written", map_id,
              observations, exc_info=error)


def snapshot_due(observations: int, last_snapshot: int, every: int) -> bool:
    """Whether a map of ``observations`` whose newest snapshot holds ``last_snapshot``
    is due for one (``SNAPSHOT_FRACTION``)."""
    return observations - last_snapshot >= max(every, observations // SNAPSHOT_FRACTION)


@dataclass
class LiveMap:
    """A map in memory. ``lock`` serialises its writers and guards ``topological_map``,
    ``language`` and the counts; readers read ``published`` without it."""

    record: MapRecord
    topological_map: TopologicalMap | None = None
    observations: int = 0
    lock: threading.RLock = field(default_factory=threading.RLock)
    #: The ontology version the next prior is computed with (set per observation).
    ontology_version: int = 0
    language: MapLanguage | None = None
    #: The newest committed state, for readers (None until the first replay is done).
    published: PublishedMap | None = None
    language_events: int = 0
    log_digest: LogDigest = field(default_factory=LogDigest)
    #: Observations logged after a gap in the log: not replayed, and the map takes no
    #: new ones (``api.service.damage``).
    stranded: int = 0
    #: The observation count of the map's newest snapshot (``snapshot_due``).
    snapshot_at: int = 0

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

    def view(self) -> PublishedMap:
        """The published state, which exists once the map was replayed."""
        if self.published is None:
            raise InternalError(f"map {self.record.id!r} was read before its replay")
        return self.published


class RefusedByMap(BadRequest):
    """The map's step refused an observation (its own checks, or the pose solver)."""


@contextmanager
def _naming_in(batch: Sequence[object], k: int) -> Iterator[None]:
    """A refusal of observation ``k`` of a batch of several names it."""
    try:
        yield
    except BadRequest as error:
        if len(batch) == 1:
            raise
        raise BadRequest(f"observation {k} of the batch: {error.message}; nothing of the "
                         "batch was applied", details=error.details) from error


def _kept_before(error: RefusedByMap, k: int, first: int) -> RefusedByMap:
    """The refusal by the map's step of stop ``k`` of a batch, saying what was kept."""
    kept = (f"observations 0..{k - 1} of it were applied and kept, as poses "
            f"{first}..{first + k - 1}" if k else "nothing of it was applied")
    return RefusedByMap(f"observation {k} of the batch: {error.message}; {kept}",
                        details=error.details)


def _row(seq: int, version: int, payload: dict[str, Any], image: bytes | None
         ) -> StoredObservation:
    """Observation ``seq`` as the log stores it."""
    return StoredObservation(seq, version, payload_text(payload), image, image_digest(image))


@dataclass(frozen=True)
class Accepted:
    pose: int
    observations: int
    region: int | None


class MapRegistry:
    def __init__(self, store: Store, knowledge: KnowledgeBase, classifier: Classifier,
                 settings: Settings, acknowledgements: Acknowledgements) -> None:
        self._store = store
        self._acknowledgements = acknowledgements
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
        self._acknowledge_record(Acknowledged(record.id, record.created, 0, 0))
        return record, token

    def record(self, map_id: str) -> MapRecord:
        """The map's record; for a map in memory without reading the store, so a reader
        never waits for a writer's commit."""
        with self._lock:
            live = self._live.get(map_id)
        if live is not None:
            return replace(live.record, observations=live.observations)
        record = self._store.get_map(map_id)
        if record is None:
            raise no_such_map(map_id)
        return record

    def delete(self, map_id: str) -> None:
        with self._lock:
            self._live.pop(map_id, None)
            if self._store.get_map(map_id) is None:
                raise no_such_map(map_id)
            self._acknowledgements.forget(map_id)
            if not self._store.delete_map(map_id):
                raise no_such_map(map_id)
            self._knowledge.forget_map(map_id)

    def get(self, map_id: str) -> LiveMap:
        """The live map, replayed from its log on first use; 409 while the ontology in
        force lacks concepts the map uses (``api.service.ontology_fit``)."""
        self._check_fit(map_id)
        live = self._live_map(map_id)
        with live.lock:
            if live.topological_map is None:
                self._replay(live)
        return live

    def published(self, map_id: str) -> tuple[LiveMap, PublishedMap]:
        """The live map and its newest committed state, without waiting for a writer
        (only for the replay of a map not read since the start); 409 as ``get``."""
        self._check_fit(map_id)
        live = self._live_map(map_id)
        view = live.published
        if view is None:
            view = self.get(map_id).view()
        return live, view

    def _check_fit(self, map_id: str) -> None:
        misfit = self._knowledge.misfit(map_id)
        if misfit is not None:
            raise map_misfit_error(misfit, self._knowledge.current.version)

    def _live_map(self, map_id: str) -> LiveMap:
        with self._lock:
            live = self._live.get(map_id)
            if live is None:
                record = self._store.get_map(map_id)
                if record is None:
                    raise no_such_map(map_id)
                live = LiveMap(record)
                self._live[map_id] = live
        return live

    def warm_up(self) -> None:
        """Replay every map now (a background thread at start-up) and classify its
        regions, so the first query after a restart does not pay for it; the heap is
        settled after each map, so the collections the next map's replay sets off do not
        walk the maps warmed before it (while readers of those wait)."""
        for record in self._store.list_maps():
            try:
                self._classify_regions(self.get(record.id))
            except NotFound:
                continue  # deleted meanwhile
            except Conflict:
                continue  # the ontology in force does not fit it: replayed once it does
            except Exception:  # one broken log must not keep the other maps cold
                log.exception("map %r: replay failed", record.id)
            finally:
                settle_heap()

    def snapshot_behind(self) -> None:
        """At an orderly shutdown: snapshot each map in memory that took observations
        since its newest snapshot, so the next start restores it with no log tail to
        replay. Left as they are: a map being replayed or written to now, a damaged one,
        and one with something said since its last observation (the snapshot would hold
        it and the replay, which goes on from the snapshot's observation count, would add
        it again). A crash leaves the tail, replayed as ever."""
        with self._lock:
            maps = list(self._live.values())
        for live in maps:
            if not live.lock.acquire(blocking=False):
                continue
            try:
                if live.topological_map is None or live.stranded or \
                        live.observations <= live.snapshot_at:
                    continue
                map_id = live.record.id
                if any(event.after >= live.observations
                       for event in self._store.language_events(map_id)):
                    continue
                version = self._store.ontology_version_of(map_id, live.observations - 1)
                if version is not None:
                    self._put_snapshot(live, version, map_digest(live.ready()))
            finally:
                live.lock.release()

    def _classify_regions(self, live: LiveMap) -> None:
        """Classify the objects of the map's published regions under the ontology in
        force, as its first read does (``GET /maps/{id}``, ``/regions``): after a restart
        each object set is classified anew, the first loading the inference kernels, and
        doing it here, before the next map's replay, keeps that replay from running beside
        the read. A region over the grounding budget is left to the read to refuse."""
        for summary in live.view().regions:
            try:
                self._classifier.label_intervals(summary.evidence)
            except BadRequest:
                continue

    # -- observations --------------------------------------------------------------------
    def observe(self, map_id: str, payload: dict[str, Any], image: bytes | None,
                objects_named: str = "this observation's objects") -> Accepted:
        """Apply and log one observation; nothing is written if it is refused.
        ``objects_named`` names its objects in a refusal over the grounding budget."""
        (accepted,) = self.observe_batch(map_id, [(payload, image)], objects_named)
        return accepted

    def observe_batch(self, map_id: str, batch: Sequence[tuple[dict[str, Any], bytes | None]],
                      objects_named: str = "this observation's objects") -> list[Accepted]:
        """Apply and log observations in order, under one hold of the map's lock, one
        commit (``_apply_and_log``) and one publication: a backlog (a robot back on the
        network, a recorded tour uploaded) pays the service's per-request costs once, and
        the map is the one posting them one by one makes. Every check a request can fail
        runs on every observation before any is applied, so a refused batch writes
        nothing; a refusal of the map's own step, which no check foresees (an ill-posed
        pose graph), stops the batch there, the observations before it kept, and the
        refusal says so. Why: docs/design.md §8.3."""
        live = self.get(map_id)
        with live.lock:
            if live.stranded:
                raise Conflict(f"map {map_id!r} takes no observations: its log is damaged "
                               f"({live.stranded} observations follow a gap); see /health")
            first = live.observations
            for k, (payload, _) in enumerate(batch):
                with _naming_in(batch, k):
                    self._check_observation(live, payload, first + k, objects_named)
            version = self._knowledge.current.version
            if len(batch) == 1:
                self._log_and_apply(live, *batch[0], version)
            else:
                self._apply_and_log(live, batch, version)
            self._settle_committed(live, version)
            view = self._publish(live)
        return [Accepted(seq, seq + 1,
                         next((r.id for r in view.regions if seq in r.nodes), None))
                for seq in range(first, first + len(batch))]

    def _check_observation(self, live: LiveMap, payload: dict[str, Any], seq: int,
                           objects_named: str) -> None:
        """Refuse observation ``seq`` for what it says alone, before the log or the map
        is touched."""
        for m in payload["relative"]:
            if not 0 <= m["target"] < seq:
                raise BadRequest(f"relative measurement to pose {m['target']}: only poses "
                                 f"0..{seq - 1} exist before pose {seq}")
        if payload.get("label_text"):
            live.said().check(payload["label_text"])
        # Unknown labels (and objects over the grounding budget) are refused here: a
        # check of the names and a bound, not a classification, which the map makes only
        # for a sighting new to it (after a restart a classification is compiled anew,
        # 5-10 ms for each object set).
        objects = map_objects_of(payload)
        self._classifier.check_budget(
            {k: v for k, v in objects.items() if v > 0} if isinstance(objects, dict)
            else objects, objects_named)

    def _log_and_apply(self, live: LiveMap, payload: dict[str, Any], image: bytes | None,
                       version: int) -> None:
        """Commit and apply one checked observation at once (``_apply_logged``; the caller
        holds the map's lock, then acknowledges and publishes). If either fails the live
        map is dropped, to be rebuilt from the log, which holds exactly the observations
        that were acknowledged. A refusal from the filter itself (an ill-posed pose graph)
        comes after the particles moved, so it drops the live map too."""
        seq = live.observations
        row = _row(seq, version, payload, image)
        with self._applying(live.record.id, live, refusals_changed_nothing=False):
            self._apply_logged(live, row, payload, image)
        live.observations = seq + 1
        live.log_digest.add_row(row)

    def _apply_and_log(self, live: LiveMap, batch: Sequence[tuple[dict[str, Any], bytes | None]],
                       version: int) -> None:
        """A batch's checked stops applied one after the other, then committed together
        in one transaction: one sync for the batch, where posting them one by one pays
        one each (a single stop's commit overlaps its step instead, ``_apply_logged``).
        Nothing of the batch is committed, acknowledged or answered before that commit,
        so a crash before it leaves the log as it was. A refusal of the map's step at
        stop k commits and acknowledges the stops before it, then is raised saying so;
        the live map, whose particles the refused step moved, is dropped and rebuilt
        from the log, as for a single stop."""
        first = live.observations
        rows: list[StoredObservation] = []
        refusal: RefusedByMap | None = None
        with self._applying(live.record.id, live, refusals_changed_nothing=False):
            for k, (payload, image) in enumerate(batch):
                try:
                    self._apply(live, payload, image, version)
                except RefusedByMap as error:
                    refusal = _kept_before(error, k, first)
                    break
                rows.append(_row(first + k, version, payload, image))
                live.observations = first + k + 1  # what the next stop's language counts
            self._store.append_observations(live.record.id, rows)
            for row in rows:
                live.log_digest.add_row(row)
            if refusal is not None:
                self._acknowledge(live)
                raise refusal

    def _settle_committed(self, live: LiveMap, version: int) -> None:
        """After a commit: record it as acknowledged, before the answer, and snapshot
        the map if that is due."""
        self._acknowledge(live)
        if snapshot_due(live.observations, live.snapshot_at, self._settings.checkpoint_every):
            self._put_snapshot(live, version, map_digest(live.ready()), checkpoint=True,
                               wait=False)
            settle_heap()

    def _apply_logged(self, live: LiveMap, row: StoredObservation, payload: dict[str, Any],
                      image: bytes | None) -> None:
        """Log ``row`` and apply it to the map, the commit's sync overlapping the map's
        step: the commit runs in the store's writer thread, and this returns once both
        are done, so the observation is durable before it is answered. If the map
        refuses it, the committed row is deleted again before the refusal is answered
        (the compensating delete); a crash before that delete leaves it last in the log,
        where the replay, refused by the map the same way (the map is deterministic),
        drops it (``_replay``). A ``label_text`` is refused by the language after the
        step, which a replay after a change of the grammar may not repeat, so such an
        observation is committed only once the map took it. Why: docs/design.md §8.3."""
        map_id = live.record.id
        if payload.get("label_text"):
            self._apply(live, payload, image, row.ontology_version)
            self._store.append_observation(map_id, row)
            return
        logged = self._store.append_observation_started(map_id, row)
        try:
            self._apply(live, payload, image, row.ontology_version)
        except BaseException:
            self._withdraw(map_id, row.seq, logged)
            raise
        logged.result()

    def _withdraw(self, map_id: str, seq: int, logged: Future[None]) -> None:
        """Take back a logged observation the map refused (``_apply_logged``)."""
        if logged.exception() is not None:
            return  # it was never committed
        try:
            self._store.withdraw_observation(map_id, seq)
        except Exception:  # noqa: BLE001 - the map's replay drops it (``_replay``)
            log.exception("map %r: refused observation %d could not be taken back from the "
                          "log; the map's replay drops it", map_id, seq)

    def _publish(self, live: LiveMap) -> PublishedMap:
        """Publish the map's state now (the caller holds its lock; the change is
        committed)."""
        live.published = published(live.record.id, live.ready(), live.observations)
        return live.published

    def _acknowledge(self, live: LiveMap) -> None:
        """Record what was committed as acknowledged, before the answer."""
        self._acknowledge_record(Acknowledged(live.record.id, live.record.created,
                                              live.observations, live.language_events))

    def _acknowledge_record(self, acknowledged: Acknowledged) -> None:
        """A record that cannot be written costs only the detection of a later loss: the
        write is committed, so it is answered with success, and the failure logged."""
        try:
            self._acknowledgements.record(acknowledged)
        except OSError:
            log.exception("map %r: the acknowledgement record was not written",
                          acknowledged.map_id)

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
                    self._log_event(live, LanguageEvent(
                        live.observations, "question", {"now": now, "id": question.id}))
            return question

    def _said(self, map_id: str, apply: Callable[[LiveMap], LanguageEvent]) -> None:
        """Apply something said (it changes the regions' label distributions), log it,
        publish the new state."""
        live = self.get(map_id)
        with live.lock:
            with self._applying(map_id, live):
                self._log_event(live, apply(live))
            self._publish(live)

    def _log_event(self, live: LiveMap, event: LanguageEvent) -> None:
        self._store.append_language_event(live.record.id, event)
        live.language_events += 1
        self._acknowledge(live)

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
            observe_stored(live.topological_map, payload, image)
        except InputError as error:  # the map's own checks (e.g. a measurement target)
            raise RefusedByMap(str(error)) from error
        except RuntimeError as error:
            if type(error) is not RuntimeError:  # InternalError, RecursionError: bugs
                raise
            # gtsam's only exception type: an ill-posed pose problem (e.g. a huge odometry
            # jump next to centimetre noise). The observation is refused, not the map.
            log.warning("map %r: observation refused by the pose solver", live.record.id,
                        exc_info=True)
            first_line = next((ln for ln in str(error).splitlines() if ln.strip()), "")
            raise RefusedByMap(f"the map cannot take this observation: the pose solver "
                             f"failed ({first_line.strip()}); check the odometry and "
                             "relative measurements") from error
        language = live.said()
        language.map_changed(live.topological_map)
        if payload.get("label_text"):
            # An observation's egocentric text is a description made at that stop.
            language.describe(live.topological_map, payload["label_text"],
                              live.observations + 1, source="observation")

    def _put_snapshot(self, live: LiveMap, ontology_version: int, digest: str,
                      checkpoint: bool = False, wait: bool = True) -> None:
        """Snapshot the map just after an observation was committed (with ``checkpoint``,
        its digest recorded as the replay checkpoint too). Only an accelerator and a check
        of the next replay: a failure is logged, and the observation stays accepted.
        Without ``wait`` the snapshot is encoded now (it reads the map) and committed in
        the store's writer thread, so the observation that made it due is answered
        without waiting for the snapshot's sync."""
        live.snapshot_at = live.observations  # a failed one is not tried again at once
        map_id, observations = live.record.id, live.observations
        try:
            snapshot = MapSnapshot(
                observations, ontology_version, digest, live.ready().snapshot(),
                live.said().state(), observations - 1, live.log_digest.hexdigest())
            if wait:
                self._store.put_snapshot(map_id, snapshot, checkpoint=checkpoint)
                return
        except Exception as error:  # noqa: BLE001 - logged by ``_snapshot_failed``
            _snapshot_failed(map_id, observations, error)
            return
        written = self._store.put_snapshot_started(map_id, snapshot, checkpoint=checkpoint)
        written.add_done_callback(lambda done: _snapshot_failed(map_id, observations,
                                                                done.exception()))

    def _replay(self, live: LiveMap) -> None:
        """Rebuild the map: from its newest valid snapshot, else from the empty map, then
        the observations and language events after that point, in their order, up to
        the first gap in the log; then publish it. A replay that had to go back further
        than a snapshot's interval (``snapshot_due``) writes one at the end, for the next
        start."""
        map_id = live.record.id
        start = self._restore_snapshot(live)
        if start == 0:
            live.topological_map = self._new_map(live)
            live.language = MapLanguage(live.record.labels)
            live.log_digest = LogDigest()
        checkpoint = self._store.checkpoint(map_id)
        entries = self._store.observations(map_id, start - 1)
        events = self._store.language_events(map_id)
        said: dict[int, list[LanguageEvent]] = {}  # by the observation count they followed
        for event in events:
            if event.after >= start:  # the others are inside the snapshot
                said.setdefault(event.after, []).append(event)
        replayed = 0
        for entry in entries:
            if entry.seq != start + replayed:
                live.stranded = len(entries) - replayed
                log.error("map %r: the log jumps from observation %d to %d: the %d "
                          "observations from there on are not replayed", map_id,
                          start + replayed - 1, entry.seq, live.stranded)
                break
            live.observations = entry.seq
            for event in said.pop(entry.seq, []):
                self._replay_event(live, event)
            try:
                self._apply(live, entry.payload, entry.image, entry.ontology_version)
            except RefusedByMap:
                if entry is entries[-1]:
                    self._drop_refused(live, entry.seq)
                    return
                log.error("map %r: observation %d, taken when posted, is refused on replay "
                          "(library versions changed?)", map_id, entry.seq, exc_info=True)
            except BadRequest:  # a logged label_text the grammar cannot read
                log.warning("map %r: observation %d: its label_text was not taken on "
                            "replay", map_id, entry.seq, exc_info=True)
            live.log_digest.add_row(entry)
            replayed += 1
            if checkpoint and entry.seq == checkpoint[0] and map_digest(
                    live.ready()) != checkpoint[1]:
                log.error("map %r: replaying observations 0..%d did not reproduce the "
                          "checkpointed state (library versions changed?)", map_id, entry.seq)
        live.observations = start + replayed
        for event in said.pop(live.observations, []):
            self._replay_event(live, event)
        live.language_events = len(events)
        self._publish(live)
        if snapshot_due(live.observations, start, self._settings.checkpoint_every) \
                and not live.stranded:
            version = self._store.ontology_version_of(map_id, live.observations - 1)
            if version is not None:
                self._put_snapshot(live, version, map_digest(live.ready()))

    def _drop_refused(self, live: LiveMap, seq: int) -> None:
        """The last observation of the log, which the map refuses: one it refused when it
        was posted, whose compensating delete a crash prevented (``_apply_logged``), so
        never answered with success. Delete it, replay the map without it, and record
        the count acknowledged anew (the start-up check counted it)."""
        log.warning("map %r: observation %d, last in the log, is refused by the map: it "
                    "was refused when posted, and is deleted from the log", live.record.id,
                    seq)
        self._store.withdraw_observation(live.record.id, seq)
        self._replay(live)
        self._acknowledge(live)

    def _restore_snapshot(self, live: LiveMap) -> int:
        """Restore the newest snapshot that passes every check and return its observation
        count; 0 (and nothing set) when there is none. A snapshot that fails, whatever
        the failure, is logged with the reason and dropped from the store: the log, not
        the snapshot, is the state of record."""
        map_id = live.record.id
        for observations in self._store.snapshot_points(map_id):
            try:
                snapshot = self._store.snapshot(map_id, observations)
                if snapshot is None:  # deleted meanwhile
                    continue
                restored_map = restored(self._store, map_id, live.record.labels,
                                        self._prior_source(live), snapshot)
            except Exception as error:  # noqa: BLE001 - any failure falls back (docstring)
                log.warning("map %r: snapshot at %d observations rejected and dropped "
                            "(falling back to %s): %s: %s", map_id, observations,
                            "an older snapshot or a full replay", type(error).__name__,
                            error)
                self._store.delete_snapshot(map_id, observations)
                continue
            live.topological_map = restored_map.topological_map
            live.language = restored_map.language
            live.ontology_version = restored_map.ontology_version
            live.log_digest = restored_map.log_digest
            live.observations = live.snapshot_at = observations
            return observations
        return 0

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

