"""The warp measures of ``benchmarks/bench_detect.py``, against outlines built by hand,
and its template sets."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.bench_detect import outline_perspective, outline_scale, template_set
from perception.geometry import image_corners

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
