"""The tour families of ``mapping.simulation``: deterministic per seed, truth consistent
with the floor plan, and sensing at the rates asked (measured over many stops)."""

from __future__ import annotations

import itertools
import json
from dataclasses import fields

import numpy as np
import pytest

from mapping.dataset import iter_frames, read_info, write_folder
from mapping.simulation import (
    DEFAULT_FURNISHING,
    FAMILIES,
    HELD_OUT_FAMILIES,
    Furnishing,
    SensingModel,
    simulate,
)
from mapping.simulation.__main__ import main as write_dataset
from mapping.simulation.floorplan import DEPTHS, HALLWAY_REGION, MIN_SEPARATION
from mapping.simulation.furnishing import furnish
from mapping.simulator import MEASUREMENT_SIGMAS, Tour

SEEDS = (0, 1, 2, 3)
TOURS = [(family, seed) for family in FAMILIES for seed in SEEDS]


@pytest.fixture(scope="module")
def tours() -> dict[tuple[str, int], Tour]:
    return {(family, seed): simulate(family, seed) for family, seed in TOURS}


def _distance(a, b) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def test_a_seed_gives_the_same_tour_and_seeds_differ(tours) -> None:
    for family in FAMILIES:
        assert simulate(family, 2) == tours[family, 2]
        assert simulate(family, 3).frames != tours[family, 2].frames


def test_unknown_family_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown family 'ring'; families are twin_corridors"):
        simulate("ring", 0)


def test_families_include_a_held_out_one_and_sense_at_least_as_hard_as_asked() -> None:
    assert len(FAMILIES) >= 5 and set(HELD_OUT_FAMILIES) < set(FAMILIES)
    for family in FAMILIES.values():
        s = family.sensing
        assert s.detection_rate <= 0.75 and s.spurious_rate >= 0.05 and s.blind_rate > 0
        assert s.match_radius <= 1.5 and s.match_rate <= 0.6 and s.false_match_rate >= 0.05
    assert FAMILIES["long_corridor"].sensing.heading_drift > SensingModel().heading_drift


def test_every_stop_is_at_a_place_of_its_plan(tours) -> None:
    for tour in tours.values():
        assert tour.labels == ("Office", "Classroom", "Hallway")
        for frame in tour.frames:
            place = tour.places[frame.truth.place]
            assert (frame.truth.region, frame.truth.label) == (place.region, place.label)
            assert _distance(frame.truth.pose, place.position) < 1.5  # jitter 0.3 m
        assert {p.label for p in tour.places if p.region == HALLWAY_REGION} == {"Hallway"}
        assert all(p.label != "Hallway" for p in tour.places if p.region != HALLWAY_REGION)


def test_places_are_apart_and_stops_a_few_metres_apart(tours) -> None:
    for tour in tours.values():
        positions = np.array([p.position for p in tour.places])
        gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2)
        np.fill_diagonal(gaps, np.inf)
        assert gaps.min() >= MIN_SEPARATION
        steps = [_distance(a.truth.pose, b.truth.pose)
                 for a, b in itertools.pairwise(tour.frames)]
        assert min(steps) > 1.0 and max(steps) < 6.0  # under the filter's region gap


def test_revisits_share_their_place_and_every_tour_has_many(tours) -> None:
    for tour in tours.values():
        by_place: dict[int, list] = {}
        for frame in tour.frames:
            by_place.setdefault(frame.truth.place, []).append(frame.truth.pose)
        revisited = [poses for poses in by_place.values() if len(poses) > 1]
        assert len(revisited) >= 8
        for poses in revisited:
            assert max(_distance(a, b) for a, b in itertools.combinations(poses, 2)) < 2.5


def test_rooms_are_one_to_three_stops_deep_and_corridor_places_show_one_or_two(tours) -> None:
    for (family, _), tour in tours.items():
        depth: dict[int, int] = {}
        for place in tour.places:
            depth[place.region] = depth.get(place.region, 0) + 1
            if place.region == HALLWAY_REGION:
                assert 1 <= sum(place.objects.values()) <= 2
        rooms = [n for region, n in depth.items() if region != HALLWAY_REGION]
        open_plan = 1 if family in ("suites_open_plan", "atrium_ring") else 0
        assert sum(n not in DEPTHS for n in rooms) <= open_plan
        assert len(rooms) >= 4


def test_identical_offices_have_the_same_furniture(tours) -> None:
    for seed in SEEDS:
        tour = tours["identical_offices", seed]
        kinds: dict[int, set[str]] = {}
        for place in tour.places:
            if place.region != HALLWAY_REGION:
                kinds.setdefault(place.region, set()).update(place.objects)
        assert len({frozenset(k) for k in kinds.values()}) == 1
        assert {p.label for p in tour.places if p.region != HALLWAY_REGION} == {"Office"}


def test_a_room_seen_whole_is_what_its_label_says(tours) -> None:
    """The furnishing follows the bundled ontology: all the objects in view anywhere in
    a region (largest count per place) classify as the region's label."""
    from credal.labels import label_intervals
    from mapping.dirichlet import interval_point
    from ontology import default_ontology

    ontology = default_ontology()
    for family in FAMILIES:
        tour = tours[family, 0]
        whole: dict[int, dict[str, int]] = {}
        for place in tour.places:
            region = whole.setdefault(place.region, {})
            for concept, n in place.objects.items():
                region[concept] = max(region.get(concept, 0), n)
        for region, objects in whole.items():
            intervals = label_intervals(ontology, objects).intervals
            bounds = np.array([intervals[label] for label in tour.labels])
            best = tour.labels[int(np.argmax(interval_point(bounds[:, 0], bounds[:, 1])))]
            label = next(p.label for p in tour.places if p.region == region)
            assert best == label, (family, region, objects)


def test_relative_measurements_point_back_and_true_ones_are_near_revisits(tours) -> None:
    for tour in tours.values():
        frames = tour.frames
        for frame in frames:
            for m in frame.relative:
                assert 0 <= m.target <= frame.index - 2
                if frames[m.target].truth.place != frame.truth.place:
                    continue  # a false match
                old, new = frames[m.target].truth.pose, frame.truth.pose
                assert _distance(old, new) <= 1.5
                c, s = np.cos(old[2]), np.sin(old[2])
                dx, dy = new[0] - old[0], new[1] - old[1]
                truth = (c * dx + s * dy, -s * dx + c * dy)
                assert np.allclose(m.pose[:2], truth, atol=6 * MEASUREMENT_SIGMAS[0] + 0.05)


def _pooled(sensing: SensingModel, seeds=range(12)) -> list[Tour]:
    return [simulate(family, seed, sensing) for family in FAMILIES for seed in seeds]


@pytest.mark.slow
def test_each_instance_in_view_is_detected_three_times_in_four() -> None:
    tours = _pooled(SensingModel(blind_rate=0.0, spurious_rate=0.0))
    seen = in_view = 0
    for tour in tours:
        for frame in tour.frames:
            objects = tour.places[frame.truth.place].objects
            assert all(frame.objects[c] <= objects.get(c, 0) for c in frame.objects)
            seen += sum(frame.objects.values())
            in_view += sum(objects.values())
    assert in_view > 5000
    assert seen / in_view == pytest.approx(0.75, abs=0.015)


@pytest.mark.slow
def test_spurious_objects_and_blind_stops_come_at_their_rates() -> None:
    tours = _pooled(SensingModel(detection_rate=1.0))
    stops = spurious = blind = 0
    for tour in tours:
        for frame in tour.frames:
            objects = tour.places[frame.truth.place].objects
            stops += 1
            blind += not frame.objects
            spurious += any(n > objects.get(c, 0) for c, n in frame.objects.items())
    assert stops > 3000
    # a spurious object is only drawn at a stop that is not blind
    assert blind / stops == pytest.approx(0.04, abs=0.01)
    assert spurious / (stops - blind) == pytest.approx(0.05, abs=0.012)


def test_default_sensing_leaves_stops_with_nothing_seen(tours) -> None:
    for tour in tours.values():
        assert any(not frame.objects for frame in tour.frames)


def test_revisits_are_matched_at_the_match_rate_and_false_matches_at_theirs() -> None:
    tours = _pooled(SensingModel())
    pairs = matched = false = stops = 0
    unmatched_revisits = 0
    for tour in tours:
        frames = tour.frames
        for frame in frames:
            stops += 1
            targets = {m.target for m in frame.relative}
            earlier = [f for f in frames[:max(frame.index - 1, 0)]
                       if f.truth.place == frame.truth.place
                       and _distance(f.truth.pose, frame.truth.pose) <= 1.5]
            pairs += len(earlier)
            matched += sum(f.index in targets for f in earlier)
            false += sum(frames[t].truth.place != frame.truth.place for t in targets)
            unmatched_revisits += bool(earlier) and not targets & {f.index for f in earlier}
    assert pairs > 2000
    assert matched / pairs == pytest.approx(0.6, abs=0.03)
    assert false / stops == pytest.approx(0.05, abs=0.012)
    assert unmatched_revisits > 100  # some revisits have no measurement at all


def test_every_revisit_is_matched_at_match_rate_one() -> None:
    tour = simulate("lobby_wings", 0, SensingModel(match_rate=1.0, false_match_rate=0.0))
    frames = tour.frames
    for frame in frames:
        targets = {m.target for m in frame.relative}
        for old in frames[:max(frame.index - 1, 0)]:
            if (old.truth.place == frame.truth.place
                    and _distance(old.truth.pose, frame.truth.pose) <= 1.5):
                assert old.index in targets
        assert all(frames[t].truth.place == frame.truth.place for t in targets)


def test_furnish_draws_counts_at_their_probabilities_within_bounds() -> None:
    rng = np.random.default_rng(3)
    furnishing = Furnishing({"Sign": (0.5, 0.5), "Chair": (0.2, 0.3, 0.5)}, at_least=1,
                            at_most=2)
    draws = [furnish(furnishing, rng) for _ in range(4000)]
    assert all(1 <= sum(d.values()) <= 2 for d in draws)
    office = [furnish(DEFAULT_FURNISHING["Office"], rng) for _ in range(4000)]
    printers = np.mean([d.get("Printer", 0) for d in office])
    assert printers == pytest.approx(0.3, abs=0.03)
    assert all(d.get("Cabinet", 0) >= 1 and d.get("Monitor", 0) >= 1 for d in office)


@pytest.mark.parametrize("counts, at_least, at_most, message", [
    ({"Chair": (0.5, 0.6)}, 0, None, "sum to 1"),
    ({"Chair": (-0.5, 1.5)}, 0, None, "non-negative"),
    ({"Chair": (0.5, 0.5)}, 2, None, "can never be drawn"),
    ({"Chair": (0.5, 0.5)}, 1, 0, "below at_least"),
])
def test_a_bad_furnishing_is_refused(counts, at_least, at_most, message) -> None:
    with pytest.raises(ValueError, match=message):
        Furnishing(counts, at_least, at_most)


def test_a_bad_sensing_model_is_refused() -> None:
    with pytest.raises(ValueError, match="detection_rate must be in"):
        SensingModel(detection_rate=1.5)


def test_a_tour_written_as_a_dataset_reads_back(tmp_path, capsys) -> None:
    folder = tmp_path / "tour"
    assert write_dataset(["suites_open_plan", "5", str(folder)]) == 0
    assert "frames of suites_open_plan seed 5" in capsys.readouterr().out
    tour = simulate("suites_open_plan", 5)
    assert tuple(iter_frames(folder)) == tour.frames
    assert read_info(folder).labels == tour.labels
    assert json.loads((folder / "meta.json").read_text())["format"] == "credalmap-tour"
    assert {f.name for f in fields(tour.frames[0].truth)} >= {"region", "label", "place"}


@pytest.mark.slow
def test_credalmap_label_reads_a_written_tour(tmp_path, capsys) -> None:
    from api.cli import main as credalmap

    folder, out = tmp_path / "tour", tmp_path / "out"
    tour = simulate("identical_offices", 4)
    write_folder(folder, tour.frames[:20], tour.labels)  # a short tour: a quick test
    assert credalmap(["label", str(folder), "--out", str(out)]) == 0
    assert "label_accuracy" in capsys.readouterr().out
    assert len((out / "labels.csv").read_text().splitlines()) == 1 + 20
    assert 0.0 <= json.loads((out / "accuracy.json").read_text())["label_accuracy"] <= 1.0


def test_the_families_picture_is_a_png(tmp_path) -> None:
    from mapping.simulation.picture import main as picture

    path = tmp_path / "families.png"
    assert picture([str(path), "1"]) == 0
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 20_000
