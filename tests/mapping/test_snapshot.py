"""Snapshots: JSON with a version, restore + replay equals a full replay, bad data refused."""

from __future__ import annotations

import base64
import hashlib
import json
from dataclasses import asdict, replace

import gtsam
import numpy as np
import pytest

from mapping.covariance import MAX_COLUMN_UPDATES
from mapping.filter import FilterSettings
from mapping.language import LabelEvidence
from mapping.particle import MapState, distinct_states
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.snapshot import VERSION, SnapshotError, _chain, _isams, _state_json
from mapping.solver import SYNC_EVERY, PoseSolver
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap
from mapping.update import PoseUpdate

SMALL = SimulationSettings(width=12.0, height=6.0, rooms=("Office", "Classroom", "Room"))
FAST = FilterSettings(particles=6)
SPLIT = 24
SEED = 1  # resamples before SPLIT, where some particles share a state and some not


@pytest.fixture(scope="module")
def tour():
    tour = simulate_tour(1, SMALL)
    # images of both kinds travel in the snapshot
    frames = tuple(replace(f, image=f"frame{f.index}.png" if f.index % 2 else bytes([f.index]))
                   for f in tour.frames)
    return replace(tour, frames=frames)


@pytest.fixture(scope="module")
def halfway(tour) -> tuple[TopologicalMap, bool]:
    """The map after ``SPLIT`` frames, and whether it has resampled by then."""
    topological_map = TopologicalMap(tour.labels, table_prior, seed=SEED, settings=FAST)
    resampled = False
    for frame in tour.frames[:SPLIT]:
        resampled |= topological_map.observe_frame(frame).resampled
    return topological_map, resampled


def test_snapshot_then_replay_equals_a_full_replay(tour, halfway) -> None:
    partial, resampled = halfway
    assert resampled and partial.loop_closures()  # copies and closures are in the state
    restored = TopologicalMap.restore(partial.snapshot(), tour.labels, table_prior)
    full = TopologicalMap(tour.labels, table_prior, seed=SEED, settings=FAST)
    for frame in tour.frames:
        full.observe_frame(frame)
    for frame in tour.frames[SPLIT:]:
        restored.observe_frame(frame)
    assert json.dumps(restored.to_json()) == json.dumps(full.to_json())
    assert restored.snapshot() == full.snapshot()
    assert restored.frames == full.frames  # images (paths and bytes) came back too


def test_particles_share_the_states_they_shared(halfway, tour) -> None:
    partial, _ = halfway
    restored = TopologicalMap.restore(partial.snapshot(), tour.labels, table_prior)

    def sharing(particles) -> list[int]:
        first: dict[int, int] = {}
        return [first.setdefault(id(p.state), i) for i, p in enumerate(particles)]

    assert 1 < len(set(sharing(partial.particles))) < len(partial.particles)
    assert sharing(restored.particles) == sharing(partial.particles)
    for original, copy in zip(partial.particles, restored.particles, strict=True):
        assert copy.pose_updates == original.pose_updates
        assert np.array_equal(copy.state.poses(), original.state.poses())


def test_the_format_is_versioned_json(halfway) -> None:
    document = json.loads(halfway[0].snapshot())
    assert document["format"] == "credalmap.topological-map"
    assert document["version"] == VERSION
    assert len(document["particles"]) == FAST.particles
    assert len(document["frames"]) == SPLIT


def _tampered(data: bytes, change) -> bytes:
    document = json.loads(data)
    change(document)
    return json.dumps(document).encode()


def _rehashed(gaussian: dict, name: str, change) -> None:
    """The stored Gaussian with one array changed and its SHA-256 made to match: a
    snapshot written wrongly rather than damaged."""
    raw = {key: base64.b64decode(gaussian[key]) for key in ("point", "delta", "marginals",
                                                           "jacobians")}
    raw[name] = change(np.frombuffer(raw[name], dtype="<f8")).astype("<f8").tobytes()
    gaussian.update({key: base64.b64encode(data).decode() for key, data in raw.items()})
    gaussian["sha256"] = hashlib.sha256(b"".join(raw.values())).hexdigest()


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d.update(version=VERSION + 1), "version"),
    (lambda d: d.update(format="something else"), "format"),
    (lambda d: d["particles"][2].update(log_weight="heavy"), r"particles\[2\]"),
    (lambda d: d["particles"][3].update(state=len(d["states"])), r"particles\[3\]"),
    (lambda d: d["states"][0]["first"].__setitem__(3, 10_000), r"states\[0\]"),
    (lambda d: d["states"][0]["has_initial"].__setitem__(4, 0), r"states"),
    (lambda d: d["states"][0]["measured"].pop(), r"states\[0\]"),
    (lambda d: d["regions"]["contents"][0][1][4].__setitem__(0, 1.0), "do not add up"),
    (lambda d: d["regions"]["contents"].pop(), "contents saved for"),
    (lambda d: d["frames"][4].update(odometry=[0.0, "x", 1.0]), r"frames\[4\]"),
    (lambda d: d["settings"].update(particles=7), "particles"),
    (lambda d: d.pop("rng"), "rng"),
    (lambda d: d["regions"].update(stack=[99]), "stacks name regions that hold no stop"),
    (lambda d: d["regions"].update(closures=[[5, [[9, 0.5]]]]), "stop 5: closures"),
    (lambda d: d["regions"]["region"].append(0), "regions for"),
    (lambda d: d["states"][0]["gaussian"].update(sha256="0" * 64), "SHA-256"),
    (lambda d: d["states"][0]["gaussian"].update(delta=d["states"][0]["gaussian"]["point"]),
     "SHA-256"),
    (lambda d: _rehashed(d["states"][0]["gaussian"], "marginals", lambda a: a[:-9]),
     "for 24 nodes"),
    (lambda d: _rehashed(d["states"][0]["gaussian"], "point", lambda a: a * np.nan),
     "finite"),
    (lambda d: d["states"][0]["gaussian"].update(synced=10_000), "synced"),
    (lambda d: d["states"][0]["gaussian"].update(synced=0), "sync iSAM2 up to update"),
])
def test_corrupt_or_foreign_snapshots_are_refused(tour, halfway, change, message) -> None:
    data = _tampered(halfway[0].snapshot(), change)
    with pytest.raises(SnapshotError, match=message):
        TopologicalMap.restore(data, tour.labels, table_prior)


def test_truncated_bytes_labels_or_settings_that_differ_are_refused(tour, halfway) -> None:
    data = halfway[0].snapshot()
    with pytest.raises(SnapshotError, match="JSON"):
        TopologicalMap.restore(data[: len(data) // 2], tour.labels, table_prior)
    with pytest.raises(SnapshotError, match="labels"):
        TopologicalMap.restore(data, tour.labels[::-1], table_prior)
    with pytest.raises(SnapshotError, match="made with"):
        TopologicalMap.restore(data, tour.labels, table_prior, settings=FilterSettings())
    restored = TopologicalMap.restore(data, tour.labels, table_prior, settings=FAST)
    assert restored.to_json() == halfway[0].to_json()


def test_language_evidence_is_in_the_snapshot(tour, halfway) -> None:
    source = TopologicalMap.restore(halfway[0].snapshot(), tour.labels, table_prior)
    first = source.regions()[0].id
    source.set_language_evidence([LabelEvidence(first, "Classroom", 4.0)])
    restored = TopologicalMap.restore(source.snapshot(), tour.labels, table_prior)
    assert restored.language_evidence == source.language_evidence
    assert restored.to_json() == source.to_json()
    for frame in tour.frames[SPLIT:]:
        source.observe_frame(frame)
        restored.observe_frame(frame)
    assert restored.snapshot() == source.snapshot()


def test_the_priors_answers_travel_with_the_snapshot(tour, halfway) -> None:
    """A source that now answers differently (a new ontology) must not change what the
    map already learnt: old object sets keep their first answer, as in a full replay."""

    class Switchable:
        def __init__(self) -> None:
            self.source = table_prior

        def __call__(self, objects):
            return self.source(objects)

    def vacuous(objects):
        return {}

    full_source = Switchable()
    full = TopologicalMap(tour.labels, full_source, seed=SEED, settings=FAST)
    for frame in tour.frames[:SPLIT]:
        full.observe_frame(frame)
    full_source.source = vacuous  # from now on both sources answer "nothing known"
    restored = TopologicalMap.restore(halfway[0].snapshot(), tour.labels, vacuous)
    for frame in tour.frames[SPLIT:]:
        full.observe_frame(frame)
        restored.observe_frame(frame)
    assert restored.snapshot() == full.snapshot()


def test_snapshots_of_earlier_versions_are_refused(tour, halfway) -> None:
    """Versions 1 and 2 hold per-particle regions, not the segmentation's state, and
    version 3 no contents' sums: refused with a SnapshotError, on which the service
    replays the map's log."""
    for version in (1, 2, 3):
        document = json.loads(halfway[0].snapshot())
        document["version"] = version
        with pytest.raises(SnapshotError, match="rebuild the map"):
            TopologicalMap.restore(json.dumps(document).encode(), tour.labels, table_prior)


def test_chains_that_share_prefixes_replay_as_each_alone(halfway) -> None:
    """A chain equal to an earlier one, a prefix of one, and one that goes on from a
    prefix: each iSAM2 as ``PoseSolver.replayed`` makes it from its chain alone."""
    state = halfway[0].particles[0].state
    full = _chain(_state_json(state), state.node_count)
    updates = full[0]
    chains = [updates[:30], updates, updates[:30], updates[:12], updates]
    rows = [full[1][: len(chain)] for chain in chains]
    isams = _isams(list(zip(chains, rows, strict=True)))
    for chain, (isam, synced) in zip(chains, isams, strict=True):
        alone = PoseSolver.replayed(chain)
        assert synced == alone.synced
        assert np.array_equal(isam.getDelta().vector(), alone.isam.getDelta().vector())
        assert np.array_equal(gtsam.utilities.extractPose2(isam.getLinearizationPoint()),
                              gtsam.utilities.extractPose2(alone.isam.getLinearizationPoint()))
    assert isams[1][0] is isams[4][0]  # an equal chain is not replayed again


def test_a_batch_isam2_refuses_is_skipped_as_the_live_solver_skips_it() -> None:
    """The in-place replay meets a batch gtsam refuses (a 10 km odometry jump next to
    millimetre noise) and replays the chain again a copy per batch: the iSAM2 the live
    solver has, which skipped that batch and every later one (each holds the jump)."""
    tiny = (1e-3, 1e-3, 1e-4)
    updates = [PoseUpdate(0, None, (0.0, 0.0, 0.0), tiny, (0.0, 0.0, 0.0)),
               PoseUpdate(0, 1, (1e4, 1e4, 0.0), (700.0, 700.0, 424.0), (1e4, 1e4, 0.0)),
               PoseUpdate(1, 2, (-1e4, -1e4, 0.0), (700.0, 700.0, 424.0), (0.0, 0.0, 0.0))]
    for node in range(3, 3 * SYNC_EVERY + 1):
        updates.append(PoseUpdate(node - 1, node, (1.0, 0.0, 0.0), (0.05, 0.05, 0.02),
                                  (node - 2.0, 0.0, 0.0)))
    live = PoseSolver.replayed(updates)
    prefix = PoseSolver.replayed(updates[:SYNC_EVERY + 1])
    assert prefix.synced == 1  # the first batch was refused
    chains = [tuple(updates[:SYNC_EVERY + 2]), tuple(updates)]
    rows = [np.arange(len(chain), dtype=float)[:, None] for chain in chains]
    (_, synced_prefix), (isam, synced) = _isams(list(zip(chains, rows, strict=True)))
    assert synced_prefix == synced == live.synced == 1
    assert isam.getFactorsUnsafe().size() == live.isam.getFactorsUnsafe().size() == 1
    assert np.array_equal(isam.getDelta().vector(), live.isam.getDelta().vector())


def test_the_maps_json_has_every_field_of_its_region_summaries(halfway) -> None:
    """``to_json`` (what the service's digests hash) builds each region's JSON by hand:
    it must hold what ``asdict`` gives, field for field."""
    partial, _ = halfway
    regions = json.loads(json.dumps(partial.to_json()["regions"]))
    assert regions == json.loads(json.dumps([asdict(r) for r in partial.regions()]))



def test_reading_a_map_changes_nothing_it_keeps() -> None:
    """A step can leave a region it changed unread (on this tour, at stop 30); reading
    it then, as the service does after every step, must not add the source's answer to
    the map's own, or the map would differ from its replay once the source answers
    differently (test above)."""
    tour = simulate_tour(0, SMALL)
    topological_map = TopologicalMap(tour.labels, table_prior, seed=2, settings=FAST)
    for frame in tour.frames[:31]:
        topological_map.observe_frame(frame)
        before = topological_map.snapshot()
        topological_map.to_json()
        for region in topological_map.regions():
            topological_map.dirichlet(region.id)
        assert topological_map.snapshot() == before, frame.index


LAPPED = SimulationSettings(laps=5)
LAPPED_SEED = 4


@pytest.mark.slow
def test_restores_at_points_of_a_lapped_tour_go_on_as_the_full_replay() -> None:
    """A tour of five laps, loop closures on every lap: snapshots taken at points spread
    over it (states whose covariance columns were factorised again and again, with loop
    closures among the links since, iSAM2 synced up to different updates) restore to
    maps that, fed the rest of the tour, end bit for bit where the full replay ends."""
    tour = simulate_tour(LAPPED_SEED, LAPPED)
    full = TopologicalMap(tour.labels, table_prior, seed=LAPPED_SEED, settings=FAST)
    count = len(tour.frames)
    points = {count // 2, 2 * count // 3, 5 * count // 6, count - 3}
    snapshots = {}
    for frame in tour.frames:
        full.observe_frame(frame)
        if full.node_count in points:
            snapshots[full.node_count] = full.snapshot()
    end = full.snapshot()
    linked_closures = 0
    for point, data in sorted(snapshots.items()):
        restored = TopologicalMap.restore(data, tour.labels, table_prior)
        for state in distinct_states(restored.particles):
            assert len(state.pose_updates) > 2 * MAX_COLUMN_UPDATES
            linked_closures += _closures_since_factorisation(state)
        for frame in tour.frames[point:]:
            restored.observe_frame(frame)
        assert restored.snapshot() == end, f"restored at {point} of {count} frames"
    assert linked_closures > 0
    assert len(full.loop_closures()) >= 6


def _closures_since_factorisation(state: MapState) -> int:
    """The loop closures between a state's covariance columns (before its trailing
    closures) and their factorisation: the links ``CovarianceColumns.rebuilt`` re-makes
    by column walks."""
    gaussian = state.gaussian.before_closures()
    made = len(gaussian.factors)
    linked = state.pose_updates[made - gaussian.columns.depth:made]
    return sum(update.new_node is None for update in linked)
