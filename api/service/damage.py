"""The start-up check of the store: damage is detected and said, never hidden.

Before any map is replayed the service compares what it holds with what it promised:
SQLite's integrity check, every map's log contiguous from sequence number 0, and the
store against the acknowledgement records (``api.service.acknowledged``): a map with
fewer observations or language events than were answered with success lost its tail
(SQLite drops a damaged write-ahead log silently), a map missing from the store was lost
whole. Each finding is logged, kept in the store's ``damage`` table (``/health`` shows
it to writers), and the records are brought in line with the store, so the next write
counts from what is there. Why: docs/design.md §8.9.
"""

from __future__ import annotations

import logging

from api.service.acknowledged import Acknowledged, Acknowledgements, UnreadableRecord
from api.service.store import Damage, LogShape, MapRecord, Store, now

log = logging.getLogger("credalmap.store")


def check_store(store: Store, acknowledgements: Acknowledgements) -> list[Damage]:
    """Find, log and keep the damage of a store; return it (empty when none)."""
    detected = now()
    found: list[Damage] = []
    if store.integrity != "ok":
        found.append(Damage(detected, "integrity", None, 0, 0,
                            f"SQLite's integrity check failed: {store.integrity}"))
    found += [_gap(detected, shape) for shape in store.log_shapes() if not shape.contiguous]
    found += _against_records(detected, store, acknowledgements)
    for damage in found:
        log.error("store damage (%s%s): %s", damage.kind,
                  f", map {damage.map_id!r}" if damage.map_id else "", damage.message)
        store.add_damage(damage)
    return found


def _gap(detected: str, shape: LogShape) -> Damage:
    missing = shape.last + 1 - shape.count
    return Damage(detected, "gap", shape.map_id, 0, 0,
                  f"the log holds {shape.count} observations numbered {shape.first}.."
                  f"{shape.last}: {missing} are missing; the map is served from the "
                  "observations before the first gap and refuses new ones")


def _against_records(detected: str, store: Store, acknowledgements: Acknowledgements
                     ) -> list[Damage]:
    maps = {record.id: record for record in store.list_maps()}
    events = store.language_event_counts()
    by_path = {acknowledgements.path_of(map_id): map_id for map_id in maps}
    found: list[Damage] = []
    for path in acknowledgements.paths():
        map_id = by_path.get(path)
        try:
            acknowledged = acknowledgements.read(path)
        except (UnreadableRecord, OSError) as error:
            found.append(Damage(detected, "record", map_id, 0, 0,
                                f"the acknowledgement record {path.name} is unreadable "
                                f"({error}): whether acknowledged writes were lost cannot "
                                "be told"))
            if map_id is None:
                acknowledgements.remove(path)
            continue
        record = maps.get(acknowledged.map_id)
        if record is None or record.created != acknowledged.created:
            found.append(_lost_map(detected, acknowledged, record))
            if record is None:
                acknowledgements.remove(path)
            continue
        lost = acknowledged.observations - record.observations
        lost_events = acknowledged.language_events - events.get(record.id, 0)
        if lost > 0 or lost_events > 0:
            found.append(Damage(
                detected, "lost tail", record.id, max(lost, 0), max(lost_events, 0),
                f"{acknowledged.observations} observations and "
                f"{acknowledged.language_events} language events were acknowledged, the "
                f"store holds {record.observations} and {events.get(record.id, 0)}: the "
                "tail of the write-ahead log was lost"))
    for record in maps.values():  # in line with the store: later writes count from here
        acknowledgements.record(Acknowledged(record.id, record.created, record.observations,
                                             events.get(record.id, 0)))
    return found


def _lost_map(detected: str, acknowledged: Acknowledged, record: MapRecord | None) -> Damage:
    now_there = ("the store has no such map" if record is None
                 else f"the store has one created at {record.created}")
    return Damage(detected, "lost map", acknowledged.map_id, acknowledged.observations,
                  acknowledged.language_events,
                  f"the map created at {acknowledged.created}, with "
                  f"{acknowledged.observations} acknowledged observations and "
                  f"{acknowledged.language_events} language events, is gone: {now_there}")
