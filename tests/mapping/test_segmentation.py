"""The window decoder against brute force: every assignment of a short window's stops
to regions, scored by an independent implementation of the path model of
``mapping.segmentation`` (its module docstring), must not beat the decoder's path."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from mapping.evidence import Contents, StopEvidence
from mapping.label_prior import LabelPrior
from mapping.segmentation import (
    RETURN_THRESHOLD,
    Before,
    ContentRates,
    Decoder,
    SegmentationSettings,
    WindowStop,
    place_weight,
)
from mapping.sighting import Sighting
from mapping.table_prior import table_prior

LABELS = ("Office", "Classroom", "Hallway", "Room")
PRIOR = LabelPrior(LABELS, table_prior)
SIGHTINGS = [{}, {"Door": 1}, {"Sign": 1, "Extinguisher": 1}, {"Chair": 2, "Table": 1},
             {"Monitor": 1, "Chair": 1}, {"Board": 1, "Chair": 3}, {"Sign": 1}]
SETTINGS = SegmentationSettings()


def evidence(objects: dict[str, int]) -> StopEvidence:
    return StopEvidence.read(Sighting.of_counts(objects), PRIOR)


CONCEPTS = sorted({name for objects in SIGHTINGS for name in objects})
OVERALL = {name: {"Door": 0.4, "Sign": 0.3, "Chair": 0.35}.get(name, 0.2)
           for name in CONCEPTS}
BY_LABEL = {name: np.linspace(0.05, 0.6, len(LABELS))[np.roll(np.arange(len(LABELS)), i)]
            for i, name in enumerate(CONCEPTS)}
RATES = ContentRates(OVERALL, BY_LABEL)


# -- the oracle: the path model's score, written out from its definition --------------
def pooled(vectors: list[np.ndarray]) -> np.ndarray:
    mean = np.mean([np.log(v) for v in vectors], axis=0)
    p = np.exp(mean - mean.max())
    return p / p.sum()


def label_reading(stops: list[StopEvidence], prior: np.ndarray | None = None) -> np.ndarray:
    """Pooled credal points times pooled likelihoods of the informative stops, times the
    label prior of an area the window entered."""
    seen = [e for e in stops if e.sighting]
    if not seen:
        product = np.full(len(LABELS), 1 / len(LABELS))
    else:
        product = pooled([PRIOR.point(e.sighting) for e in seen]) * pooled(
            [PRIOR.likelihood(e.sighting) for e in seen])
        product /= product.sum()
    if prior is not None:
        product = product * prior
    return product / product.sum()


def content(stop: StopEvidence, area: list[StopEvidence], labels: np.ndarray) -> float:
    """Per concept of the map, Beta-Bernoulli with the area's label's rate as prior mean,
    against the map's rate; a stop that saw nothing may have been blind."""
    a, n, b = SETTINGS.content_strength, len(area), SETTINGS.blind_rate
    in_area = 0.0
    reference = 0.0
    for name in CONCEPTS:
        q = OVERALL[name]
        p = (sum(name in e.sighting.counts for e in area) + a * float(labels @ BY_LABEL[name])
             ) / (n + a)
        if name in stop.sighting.counts:
            in_area += math.log(p)
            reference += math.log(q)
        else:
            in_area += math.log(1 - p)
            reference += math.log(1 - q)
    if stop.sighting:
        return in_area - reference
    return math.log(b + (1 - b) * math.exp(in_area)) - math.log(b + (1 - b) * math.exp(reference))


def oracle_score(path: list[int], window: list[WindowStop], before_groups: dict[int, list[int]],
                 stops: dict[int, StopEvidence], stack: tuple[int, ...],
                 run: list[int]) -> float | None:
    """log P of ``path`` (a group per window stop, new groups negative), or None when the
    path model cannot take it."""
    s = SETTINGS
    groups = {g: list(nodes) for g, nodes in before_groups.items()}
    group_of = {n: g for g, nodes in groups.items() for n in nodes}
    score, run = 0.0, list(run)
    new_count = 0
    priors: dict[int, np.ndarray] = {}
    for stop, group in zip(window, path, strict=True):
        e = stop.evidence
        if not stack:
            if group != -1:
                return None
            new_count = 1
            kind = "new"
        else:
            current = stack[-1]
            returns = [stack[-2]] if len(stack) >= 2 else []
            place: dict[int, float] = {}
            for node, weight in stop.near:
                place[group_of[node]] = place.get(group_of[node], 0.0) + weight
            returns += [g for g, w in place.items() if math.log1p(w) > RETURN_THRESHOLD
                        and g not in returns]
            returns += [g for g in (group_of[node] for node, _ in stop.closures)
                        if g not in returns]
            returns = list(dict.fromkeys(g for g in returns if g != current))
            closed = {group_of[node] for node, _ in stop.closures}
            factor = {g: 1.0 if math.log1p(place.get(g, 0.0)) > RETURN_THRESHOLD
                      or g in closed else s.unplaced_return for g in returns}
            if group == current:
                kind, transition = "continue", math.log(1 - s.change_probability)
            elif group in returns:
                kind = "return"
                transition = math.log(s.change_probability * s.return_share * factor[group]
                                      / len(returns))
            elif group == -(new_count + 1):
                kind = "new"
                new_count += 1
                share = 1 - s.return_share * sum(factor.values()) / len(returns) \
                    if returns else 1.0
                transition = math.log(s.change_probability * share)
            else:
                return None
            score += transition
        if kind == "new":
            if stack:
                left = label_reading([stops[n] for n in groups[stack[-1]]],
                                     priors.get(stack[-1]))
                excluded = 1 - left + 1e-3
                excluded /= excluded.sum()
                priors[group] = excluded
                score += s.label_weight * math.log(len(LABELS) * float(excluded @ e.likelihood))
                score += s.content_weight * content(e, [], excluded)
            stack = (*stack, group)
            groups[group] = []
            run = []
        else:
            members = [stops[n] for n in groups[group]]
            reading = label_reading([stops[n] for n in run] if kind == "continue" and run
                                    else members, priors.get(group))
            score += s.label_weight * math.log(len(LABELS) * float(reading @ e.likelihood))
            score += s.content_weight * content(e, members, reading)
            score += math.log1p(sum(w for node, w in stop.near if group_of[node] == group))
            score += math.log1p(s.closure_strength * sum(
                m for node, m in stop.closures if group_of[node] == group))
            if kind == "return":
                stack = stack[:stack.index(group) + 1] if group in stack else (*stack, group)
                run = []
        groups[group].append(stop.node)
        group_of[stop.node] = group
        run.append(stop.node)
        stops[stop.node] = e
    return score


def all_paths(length: int, existing: list[int]) -> list[list[int]]:
    """Every sequence of existing groups and new ones numbered -1, -2, ... in order."""
    paths: list[list[int]] = [[]]
    for _ in range(length):
        grown = []
        for path in paths:
            used = [g for g in path if g < 0]
            fresh = -(max((-g for g in used), default=0) + 1)
            grown += [[*path, g] for g in [*existing, *sorted(set(used)), fresh]]
        paths = grown
    return paths


@pytest.mark.parametrize("seed", range(40))
def test_the_decoder_finds_the_best_path_of_the_window(seed: int) -> None:
    rng = np.random.default_rng(seed)
    fixed = int(rng.integers(0, 6))
    window_length = int(rng.integers(1, 4))
    nodes = fixed + window_length
    stops = {n: evidence(SIGHTINGS[int(rng.integers(len(SIGHTINGS)))]) for n in range(nodes)}
    # the fixed stops: three regions at most, the path ending in one of them
    before_groups: dict[int, list[int]] = {}
    region_of = [int(rng.integers(3)) for _ in range(fixed)]
    for n, g in enumerate(region_of):
        before_groups.setdefault(g + 10, []).append(n)
    stack = tuple(dict.fromkeys(g + 10 for g in region_of))
    run_start = fixed
    while run_start > 0 and region_of[run_start - 1] == region_of[-1]:
        run_start -= 1
    run = list(range(run_start, fixed))
    window = []
    for n in range(fixed, nodes):
        near = tuple((m, float(rng.uniform(0, 6))) for m in range(n) if rng.random() < 0.5)
        closures = tuple((m, float(rng.uniform(0.2, 1))) for m in range(fixed)
                         if rng.random() < 0.2)
        window.append(WindowStop(n, stops[n], near, closures))
    contents = {}
    for g, members in before_groups.items():
        c = Contents(len(LABELS))
        for n in members:
            c = c.plus(stops[n])
        contents[g] = c
    run_contents = None
    if run:
        run_contents = Contents(len(LABELS))
        for n in run:
            run_contents = run_contents.plus(stops[n])
    group_of = {n: g for g, members in before_groups.items() for n in members}
    before = Before(group_of.__getitem__, contents, stack, run_contents)

    decoder = Decoder(PRIOR, SETTINGS, RATES)
    steps = decoder.decode(window, before)
    found = [step.group for step in steps]

    scores = {}
    for path in all_paths(window_length, sorted(before_groups)):
        score = oracle_score(path, window, before_groups, dict(stops), stack, run)
        if score is not None:
            scores[tuple(path)] = score
    best = max(scores.values())
    assert tuple(found) in scores, f"the decoder's path {found} is not a path of the model"
    assert scores[tuple(found)] == pytest.approx(best, abs=1e-9)
    assert decoder.score == pytest.approx(best, abs=1e-9)
    # the stacks the decoder reports follow the path
    assert steps[-1].stack[-1] == found[-1]


def test_place_weight_is_the_scaled_gaussian_density() -> None:
    offset = np.array([0.3, -0.4])
    variance = 2 * SETTINGS.stop_spread ** 2 + (SETTINGS.odometry_error * 10.0) ** 2
    density = math.exp(-0.25 / (2 * variance)) / (2 * math.pi * variance)
    assert place_weight(offset, 10.0, SETTINGS) == pytest.approx(
        SETTINGS.revisit_prior * SETTINGS.proximity_area * density)
    # far along the path the same offset says less
    assert place_weight(offset, 100.0, SETTINGS) < place_weight(offset, 10.0, SETTINGS)


def test_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="change_probability"):
        SegmentationSettings(change_probability=1.0)
    with pytest.raises(ValueError, match="lag"):
        SegmentationSettings(lag=0)
    assert list(itertools.islice(all_paths(2, [7]), 5)) == [[7, 7], [7, -1], [-1, 7],
                                                            [-1, -1], [-1, -2]]
