"""How far a speaker's word goes: a reliability learned from agreement with the map.

A speaker's report of a place's label is *informed* with probability ρ, and then true;
otherwise the label said is any of the K labels alike, so P(says X | label y) =
ρ [y = X] + (1 - ρ) / K. Against the map's own object evidence p_j (the view's label
distribution of region j, before language) a report of X about a referent grounded with
posterior π has likelihood ρ a + (1 - ρ) / K, a = Σ_j π_j p_j(X): reports the objects
bear out raise ρ, reports they contradict lower it, reports about places the map knows
nothing of (a = 1/K) leave it. ρ has a Beta prior; posterior means are integrals of
the prior times a polynomial in ρ, computed by Gauss-Jacobi quadrature, exact up to
``NODES`` reports and smooth beyond. Why, and the numbers: docs/design.md §7.5.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy.special import roots_jacobi

from mapping.language.errors import LanguageError

NODES = 64
"""Quadrature nodes: the posterior mean is exact for up to 2·NODES - 2 reports."""
MAX_PSEUDO_REPORTS = 1000.0
"""The largest Beta parameter the quadrature's weights stay finite for."""

@dataclass(frozen=True)
class ReliabilityPrior:
    """Beta(``informed``, ``uninformed``) over ρ: pseudo-reports of each kind."""

    informed: float = 3.0
    uninformed: float = 1.0

    def __post_init__(self) -> None:
        for name in ("informed", "uninformed"):
            value = getattr(self, name)
            if not 0.0 < value <= MAX_PSEUDO_REPORTS:
                raise LanguageError(f"the reliability prior's {name} pseudo-reports must be "
                                    f"in (0, {MAX_PSEUDO_REPORTS:g}], got {value}")

    @property
    def mean(self) -> float:
        return self.informed / (self.informed + self.uninformed)


def posterior_means(
    agreements: Sequence[float], label_count: int, prior: ReliabilityPrior
) -> tuple[float, np.ndarray]:
    """E[ρ | all reports], and per report E[ρ | the other reports] (its own weight must
    not judge itself: a report is weighed by what the speaker's other reports show)."""
    nodes, log_weights = _quadrature(prior.informed, prior.uninformed)
    a = np.asarray(agreements, dtype=float).reshape(-1, 1)
    per_report = np.log(nodes[None, :] * a + (1.0 - nodes[None, :]) / label_count)
    total = log_weights + per_report.sum(axis=0)
    return _mean(nodes, total), np.array([_mean(nodes, total - row) for row in per_report])


@cache
def _quadrature(informed: float, uninformed: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in (0, 1) and log weights integrating f(ρ) ρ^(a-1) (1-ρ)^(b-1)."""
    x, w = roots_jacobi(NODES, uninformed - 1.0, informed - 1.0)
    return (1.0 + x) / 2.0, np.log(w)


def _mean(nodes: np.ndarray, log_density: np.ndarray) -> float:
    weights = np.exp(log_density - log_density.max())
    return float((weights * nodes).sum() / weights.sum())


def informed_share(reliability: float, agreement: np.ndarray, label_count: int) -> np.ndarray:
    """P(informed | the speaker said X of region j) for p_j(X) = ``agreement``: the
    share of a report's weight that counts as a sure observation of X there."""
    informed = reliability * agreement
    return np.divide(informed, informed + (1.0 - reliability) / label_count,
                     out=np.zeros_like(informed), where=informed > 0.0)
