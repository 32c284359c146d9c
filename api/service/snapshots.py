"""Map snapshots checked against the log they summarise.

A snapshot names the log prefix it was made from: its observation count, the sequence
number of its last observation, the ``LogDigest`` of the rows up to it and the ontology
version of that row; the map it holds must have one pose per observation and the JSON
digest recorded with it. A restore that fails any check, or fails in any other way (a
corrupt blob, JSON nested past the recursion limit, a missing key, memory), is refused
with the reason, and the caller falls back to the previous snapshot or a full replay:
the log, not the snapshot, is the state of record. Why: docs/design.md §8.4.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from api.service.map_language import MapLanguage
from api.service.store import LogDigest, MapSnapshot, Store
from mapping.filter import FilterSettings
from mapping.label_prior import PriorSource
from mapping.snapshot import SnapshotError
from mapping.topological_map import TopologicalMap


@dataclass(frozen=True)
class Restored:
    """A snapshot restored and checked: the map and language after its ``observations``,
    the ontology version of its last observation, and the digest of the log up to it
    (to go on with)."""

    observations: int
    topological_map: TopologicalMap
    language: MapLanguage
    ontology_version: int
    log_digest: LogDigest


def map_digest(topological_map: TopologicalMap) -> str:
    """SHA-256 of the map's JSON (``json.dumps(..., sort_keys=True)``): what replay
    checkpoints and snapshots are checked by. The same text encoded an item of each list
    at a time: one call of the C encoder holds the interpreter lock until it returns, and
    the digest of a large map is taken while other threads answer readers."""
    digest = hashlib.sha256()
    document = topological_map.to_json()
    for n, key in enumerate(sorted(document)):
        value = document[key]
        digest.update(f'{"{" if n == 0 else ", "}{json.dumps(key)}: '.encode())
        if isinstance(value, list):
            digest.update(("[" + ", ".join(json.dumps(item, sort_keys=True)
                                           for item in value) + "]").encode())
        else:
            digest.update(json.dumps(value, sort_keys=True).encode())
    digest.update(b"}" if document else b"{}")
    return digest.hexdigest()


def restored(store: Store, map_id: str, labels: tuple[str, ...], prior_of: PriorSource,
             snapshot: MapSnapshot) -> Restored:
    """The map a snapshot holds, once it passed every check (``SnapshotError`` naming the
    first that failed)."""
    count = snapshot.observations
    if count < 1:
        raise SnapshotError(f"it holds {count} observations")
    if snapshot.last_seq is None or snapshot.log_digest is None:
        raise SnapshotError("it names no log prefix (written before snapshots kept one)")
    if snapshot.last_seq != count - 1:
        raise SnapshotError(f"it holds {count} observations but ends at sequence number "
                            f"{snapshot.last_seq}")
    digest = LogDigest()
    last_version = None
    for row in store.observations(map_id, upto=snapshot.last_seq, images=False):
        if row.seq != digest.rows:
            break
        digest.add_row(row)
        last_version = row.ontology_version
    if digest.rows != count:
        raise SnapshotError(f"the log has {digest.rows} contiguous observations, the snapshot "
                            f"summarises {count}")
    if digest.hexdigest() != snapshot.log_digest:
        raise SnapshotError(f"the log's first {count} observations are not the ones it "
                            "summarises (log digest mismatch)")
    if last_version != snapshot.ontology_version:
        raise SnapshotError(f"made with ontology version {snapshot.ontology_version}, "
                            f"the log says {last_version}")
    # The filter settings a new map gets: a snapshot made with others is refused.
    topological_map = TopologicalMap.restore(snapshot.map, labels, prior_of,
                                             settings=FilterSettings())
    if topological_map.node_count != count:
        raise SnapshotError(f"it holds {topological_map.node_count} poses for {count} "
                            "observations")
    if map_digest(topological_map) != snapshot.digest:
        raise SnapshotError("the restored map differs from the one snapshotted "
                            "(digest mismatch)")
    language = MapLanguage.replayed(labels, snapshot.language)
    return Restored(count, topological_map, language, snapshot.ontology_version, digest)
