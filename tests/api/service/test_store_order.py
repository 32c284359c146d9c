"""The order a restarted service warms its maps in: the map written last first."""

from __future__ import annotations

from pathlib import Path

from api.service.store import Store, StoredObservation


def test_maps_are_warmed_the_one_written_last_first(tmp_path: Path) -> None:
    store = Store(tmp_path / "maps.sqlite3")
    version = store.add_ontology_version("Office ⊑ Place", "test").version
    for map_id in ("a", "b", "c", "empty_old", "empty_new"):
        assert store.create_map(map_id, private=False, read_token_hash=None, seed=0,
                                labels=("Office", "Hallway")) is not None
    writes = ["a", "b", "a", "c", "b", "a", "c"]  # a's last write is before c's
    seqs: dict[str, int] = {}
    for map_id in writes:
        seq = seqs.get(map_id, 0)
        store.append_observation(map_id, StoredObservation(seq, version, "{}", None, None))
        seqs[map_id] = seq + 1
    assert store.map_ids_by_last_write() == ["c", "a", "b", "empty_new", "empty_old"]
    assert store.delete_map("c")
    assert store.map_ids_by_last_write() == ["a", "b", "empty_new", "empty_old"]
