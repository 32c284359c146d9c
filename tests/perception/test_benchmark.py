"""The warp measures of ``benchmarks/bench_detect.py``, against outlines built by hand,
and its template sets and splits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.bench_detect import (
    FRESH,
    HELD_OUT,
    HELD_OUT_BACKGROUNDS,
    TUNING,
    Run,
    hits_by,
    outline_perspective,
    outline_scale,
    split_templates,
    template_set,
)
from perception.detector import Detection
from perception.geometry import image_corners
from perception.synthetic.scenes import Instance, Scene

SIZE = (200, 100)


def _similar(scale: float, angle: float, shift: tuple[float, float]) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return image_corners(*SIZE) @ (scale * np.array([[c, -s], [s, c]])).T + shift


def test_a_similarity_view_has_its_scale_and_no_perspective() -> None:
    corners = _similar(0.4, 1.1, (300.0, 200.0))
    assert outline_scale(SIZE, corners) == pytest.approx(0.4)
    assert outline_perspective(SIZE, corners) == pytest.approx(0.0, abs=1e-12)


def test_perspective_is_the_largest_corner_residual_over_the_scaled_side() -> None:
    # Corners moved along x by +d, -d, +d, -d (a trapezoid): with the centred corners
    # z_k, sum(e_k) = 0 and sum(conj(z_k) e_k) = 0, so the least-squares similarity
    # fit does not change and every corner is off it by exactly d.
    d = 12.0
    jitter = np.array([[d, 0.0], [-d, 0.0], [d, 0.0], [-d, 0.0]])
    for scale in (0.5, 1.0):
        corners = _similar(scale, 0.7, (100.0, 100.0))
        moved = corners + jitter
        assert outline_scale(SIZE, moved) == pytest.approx(outline_scale(SIZE, corners))
        assert outline_perspective(SIZE, moved) == pytest.approx(d / (scale * max(SIZE)))


@pytest.mark.parametrize("count", [1, 10, 20])
def test_template_sets_hold_the_asked_number_of_distinct_templates(count: int) -> None:
    templates = template_set(count, seed=7).templates
    assert len(templates) == count
    assert len({t.crop for t in templates}) == count
    assert len({t.name for t in templates}) == count


def test_the_held_out_split_shares_no_photo_seed_or_background_with_tuning() -> None:
    tuning, held_out = split_templates(TUNING, seed=7), split_templates(HELD_OUT, seed=7)
    assert len(tuning.templates) == len(held_out.templates) == 10
    assert {t.crop.photo for t in tuning.templates}.isdisjoint(
        t.crop.photo for t in held_out.templates)
    seeds = [range(s, s + 100_000) for split in (TUNING, HELD_OUT, FRESH)
             for s in (split.scene_seed, split.empty_seed)]
    assert all(a[-1] < b[0] for a, b in zip(seeds, seeds[1:], strict=False))
    assert not set(TUNING.frames.backgrounds) & set(HELD_OUT_BACKGROUNDS)
    assert set(HELD_OUT_BACKGROUNDS) <= set(HELD_OUT.frames.backgrounds)
    assert FRESH.groups == HELD_OUT.groups


def _instance(concept: str, template: str) -> Instance:
    return Instance(concept, template, image_corners(*SIZE) + 10.0, 1.0)


def test_hits_by_counts_found_and_present_instances_per_key() -> None:
    a, b = _instance("Chair", "Chair-1"), _instance("Chair", "Chair-2")
    c = _instance("Door", "Door-1")
    found = Detection("Chair", Path("Chair-1.png"), a.corners, 20, 0.9, 0.5)
    blank = np.zeros((1, 1), np.uint8)
    scenes = (Scene(0, blank, (a, c)), Scene(1, blank, (b,)))
    result = Run(scenes, ((found,), ()), (0.1, 0.1), (0.1, 0.1))
    assert hits_by(result, lambda i: i.template) == {
        "Chair-1": (1, 1), "Chair-2": (0, 1), "Door-1": (0, 1)}
    assert hits_by(result, lambda i: i.concept) == {"Chair": (1, 2), "Door": (0, 1)}
