"""Region and place measures (``mapping.region_metrics``) on hand-worked cases, with the
adjusted Rand index checked against the pair-counting definition."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.frame import Frame, FrameTruth, RelativeMeasurement
from mapping.metrics import true_topology
from mapping.posterior import UNKNOWN
from mapping.posterior import most_probable_label as predicted_label
from mapping.region_metrics import (
    PairCounts,
    accuracy_by_label,
    adjusted_rand_index,
    contingency,
    reachable_topology,
    same_place_pairs,
    score_regions,
)
from tests.support.simulated_maps import mapped_start


def pair_counting_ari(a: list[int], b: list[int]) -> float:
    """Hubert and Arabie's index from the four pair counts, by enumerating pairs."""
    both = only_a = only_b = neither = 0
    for i, j in itertools.combinations(range(len(a)), 2):
        same_a, same_b = a[i] == a[j], b[i] == b[j]
        both += same_a and same_b
        only_a += same_a and not same_b
        only_b += same_b and not same_a
        neither += not same_a and not same_b
    denominator = (both + only_a) * (only_a + neither) + (both + only_b) * (only_b + neither)
    if denominator == 0:
        return 1.0
    return 2.0 * (both * neither - only_a * only_b) / denominator


def test_ari_of_a_hand_worked_split() -> None:
    # truth {0,1,2} {3,4,5}; found {0,1} {2,3} {4,5}: Σ C(n_ij,2) = 2, rows 6, columns 3,
    # expected 6·3/15 = 1.2, maximum 4.5, so (2 - 1.2) / (4.5 - 1.2) = 8/33
    assert adjusted_rand_index([0, 0, 0, 1, 1, 1], [0, 0, 1, 1, 2, 2]) == \
        pytest.approx(8 / 33)


def test_ari_below_chance_is_negative() -> None:
    # every pair split differently: index 0, expected 2·2/6, maximum 2: -0.5
    assert adjusted_rand_index([0, 0, 1, 1], [0, 1, 0, 1]) == pytest.approx(-0.5)


def test_ari_of_identical_partitions_and_degenerate_ones() -> None:
    assert adjusted_rand_index([3, 3, 7, 9, 9], [3, 3, 7, 9, 9]) == 1.0
    assert adjusted_rand_index([1, 1, 1], [5, 5, 5]) == 1.0  # both one class
    assert adjusted_rand_index([0, 1, 2], [2, 0, 1]) == 1.0  # both singletons
    assert adjusted_rand_index([0, 1, 2, 3], [0, 0, 0, 0]) == 0.0


def test_contingency_counts_items_per_class_pair() -> None:
    assert contingency(["b", "a", "a"], [1, 1, 2]).tolist() == [[1, 1], [1, 0]]
    with pytest.raises(ValueError, match="3 and 2 items"):
        contingency([0, 1, 2], [0, 1])


partitions = st.integers(2, 12).flatmap(lambda n: st.tuples(
    st.lists(st.integers(0, 4), min_size=n, max_size=n),
    st.lists(st.integers(0, 4), min_size=n, max_size=n)))


@settings(max_examples=150, deadline=None)
@given(partitions, st.permutations(range(5)))
def test_ari_matches_pair_counting_and_ignores_class_names(pair, renaming) -> None:
    a, b = pair
    expected = pair_counting_ari(a, b)
    assert adjusted_rand_index(a, b) == pytest.approx(expected, abs=1e-12)
    assert adjusted_rand_index(b, a) == pytest.approx(expected, abs=1e-12)
    renamed = [renaming[x] * 10 + 1 for x in a]
    assert adjusted_rand_index(renamed, b) == pytest.approx(expected, abs=1e-12)
    assert adjusted_rand_index(a, a) == 1.0


def test_same_place_pairs_by_hand() -> None:
    # map places {0,2} {1,4} {3}; true places {0,2,3} {1} {4}
    pairs = same_place_pairs((0, 1, 0, 3, 1), (0, 1, 0, 0, 4))
    assert pairs == PairCounts(correct=1, joined=2, same_place=3)
    assert pairs.precision == pytest.approx(0.5) and pairs.recall == pytest.approx(1 / 3)
    pooled = pairs + PairCounts(2, 2, 5)
    assert (pooled.precision, pooled.recall) == (pytest.approx(3 / 4), pytest.approx(3 / 8))


def test_pair_ratios_without_pairs_are_undefined() -> None:
    nothing = same_place_pairs((0, 1, 2), (0, 1, 2))
    assert nothing == PairCounts(0, 0, 0)
    assert math.isnan(nothing.precision) and math.isnan(nothing.recall)


def test_accuracy_by_label_and_the_unknown_label() -> None:
    counts = accuracy_by_label(["Office", "Hallway", "Office", UNKNOWN],
                               ["Office", "Office", "Classroom", "Hallway"])
    assert counts == {"Office": (1, 2), "Classroom": (0, 1), "Hallway": (0, 1)}
    assert predicted_label({"Office": 1 / 3, "Classroom": 1 / 3, "Hallway": 1 / 3}) == UNKNOWN
    assert predicted_label({"Office": 0.4, "Classroom": 0.2, "Hallway": 0.4}) == UNKNOWN  # a tie
    assert predicted_label({"Office": 0.1, "Classroom": 0.2, "Hallway": 0.7}) == "Hallway"


def _frames(places: list[int], relative: dict[int, list[int]]) -> list[Frame]:
    return [Frame(i, float(i), (0.0, 0.0, 0.0),
                  relative=tuple(RelativeMeasurement(t, (0.0, 0.0, 0.0))
                                 for t in relative.get(i, [])),
                  truth=FrameTruth(0, "Hallway", p)) for i, p in enumerate(places)]


def test_reachable_topology_follows_true_measurements_only() -> None:
    # stop 2 measures stop 0 (same place); 3 measures 1 (another place: a false match);
    # 4 revisits place 6 unmeasured; 5 measures 2, which measured 0: joined transitively
    frames = _frames([5, 6, 5, 5, 6, 5], {2: [0], 3: [1], 5: [2]})
    assert reachable_topology(frames) == (0, 1, 0, 3, 4, 0)
    assert true_topology(frames) == (0, 1, 0, 0, 1, 0)
    assert reachable_topology(_frames([1, 2, 1], {})) == (0, 1, 2)


def test_score_regions_of_a_real_map() -> None:
    tour, topological_map = mapped_start("identical_offices", 4, 30)
    frames = tour.frames
    score = score_regions(topological_map, frames)
    assert sum(total for _, total in score.by_label.values()) == 30
    right = sum(r for r, _ in score.by_label.values())
    assert score.label_accuracy == pytest.approx(right / 30)
    assert score.regions_true == len({f.truth.region for f in frames})
    assert score.regions_predicted == len(topological_map.regions())
    assert score.pairs.same_place == same_place_pairs(true_topology(frames),
                                                      true_topology(frames)).joined
    mass = topological_map.topology_mass()
    assert score.mass_on_reachable_topology == mass.get(reachable_topology(frames), 0.0)
    with pytest.raises(ValueError, match="no ground truth"):
        score_regions(topological_map, [Frame(0, 0.0, (0.0, 0.0, 0.0))])
