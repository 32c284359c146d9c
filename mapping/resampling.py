"""Particle weights: normalisation in log space, effective sample size, systematic resampling."""

from __future__ import annotations

import numpy as np


def normalized(log_weights: np.ndarray) -> np.ndarray:
    """Weights summing to one from log weights, without underflow."""
    shifted = np.exp(log_weights - np.max(log_weights))
    return shifted / shifted.sum()


def effective_sample_size(weights: np.ndarray) -> float:
    """N_eff = 1 / Σ w² for normalised weights: N when uniform, 1 when one particle has all."""
    return float(1.0 / np.sum(np.square(weights)))


def needs_resampling(weights: np.ndarray) -> bool:
    """Resample when N_eff < N / 2 (docs/design.md §6.6)."""
    return effective_sample_size(weights) < len(weights) / 2.0


def systematic_indices(weights: np.ndarray, offset: float) -> np.ndarray:
    """Systematic resampling: N evenly spaced pointers (offset + i) / N into the CDF.

    ``offset`` in [0, 1) is the one random draw. Each particle i is copied either
    floor(N w_i) or ceil(N w_i) times, the lowest-variance scheme of the usual ones.
    """
    n = len(weights)
    pointers = (offset + np.arange(n)) / n
    cumulative = np.cumsum(weights)
    cumulative[-1] = 1.0
    return np.searchsorted(cumulative, pointers, side="right")
