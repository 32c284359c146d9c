"""Weights: N_eff, the N/2 rule, systematic resampling counts; the filter applies the rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.filter import FilterSettings, ParticleFilter
from mapping.frame import Frame
from mapping.label_prior import LabelPrior
from mapping.resampling import (
    effective_sample_size,
    needs_resampling,
    normalized,
    systematic_indices,
)
from mapping.table_prior import table_prior


def test_effective_sample_size_closed_forms() -> None:
    assert effective_sample_size(np.full(8, 1 / 8)) == pytest.approx(8.0)
    assert effective_sample_size(np.array([1.0, 0.0, 0.0])) == pytest.approx(1.0)
    # two equal halves of the mass
    assert effective_sample_size(np.array([0.5, 0.5, 0.0, 0.0])) == pytest.approx(2.0)


def test_resampling_rule_is_n_eff_below_half() -> None:
    # N = 4: N_eff = 1 / (0.5² + 3 (1/6)²) = 3 >= 2: keep; 1/(0.7² + 3 * 0.1²) = 1.92: resample
    assert not needs_resampling(np.array([0.5, 1 / 6, 1 / 6, 1 / 6]))
    assert needs_resampling(np.array([0.7, 0.1, 0.1, 0.1]))


def test_normalized_survives_huge_log_weights() -> None:
    np.testing.assert_allclose(normalized(np.array([1000.0, 1000.0 + math.log(3.0)])),
                               [0.25, 0.75])


@settings(max_examples=80, deadline=None)
@given(
    raw=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=12).filter(lambda w: sum(w) > 0.01),
    offset=st.floats(0.0, 0.999999),
)
def test_systematic_copies_each_particle_floor_or_ceil_of_n_w(raw: list[float],
                                                              offset: float) -> None:
    weights = np.asarray(raw) / sum(raw)
    n = len(weights)
    counts = np.bincount(systematic_indices(weights, offset), minlength=n)
    assert counts.sum() == n
    expected = n * weights
    assert np.all(counts >= np.floor(expected - 1e-9))
    assert np.all(counts <= np.ceil(expected + 1e-9))


def still_frame(index: int) -> Frame:
    return Frame(index, float(index), (float(index), 0.0, 0.0), {})


@pytest.mark.parametrize(("log_weights", "resampled"), [
    ([0.0, 0.0, 0.0, 0.0], False),
    ([math.log(0.5), math.log(1 / 6), math.log(1 / 6), math.log(1 / 6)], False),
    ([math.log(0.7), math.log(0.1), math.log(0.1), math.log(0.1)], True),
])
def test_filter_resamples_exactly_when_the_rule_says(log_weights: list[float],
                                                     resampled: bool) -> None:
    """A step without measurements leaves weights alone, so only the rule decides."""
    particle_filter = ParticleFilter(
        LabelPrior(("Office", "Hallway"), table_prior), FilterSettings(particles=4), seed=1)
    particle_filter.step(still_frame(0))
    mark: dict[int, int] = {}  # a state of its own per particle, marked by its id
    for tag, (particle, log_weight) in enumerate(zip(particle_filter.particles, log_weights,
                                                     strict=True)):
        marked = particle.copy()
        mark[id(marked.state)] = 100 + tag
        marked.log_weight = log_weight
        particle_filter.particles[tag] = marked
    info = particle_filter.step(still_frame(1))
    assert info.resampled is resampled
    if resampled:
        assert info.effective_sample_size == pytest.approx(1 / (0.49 + 0.03))
        assert [p.log_weight for p in particle_filter.particles] == [0.0] * 4
        # systematic: the 0.7 particle gets floor or ceil of 4 * 0.7 = 2.8 copies
        tags = [mark[id(p.state)] for p in particle_filter.particles]
        assert tags.count(100) in (2, 3)
        # copies share their parent's state (copy-on-write): one state per parent
        assert len({id(p.state) for p in particle_filter.particles}) == len(set(tags))
