"""Likelihood ratios in log space: Λ = P(e⁻ | X=1) / P(e⁻ | X=0) stored as log Λ.

Hard evidence makes Λ exactly 0 or ∞, and products of many children's messages overflow,
so ratios are added as logs and infinities are counted rather than added (∞ - ∞ would be
NaN when one message is taken back out of a product). Whenever a ratio enters a formula it
is split into the pair (λ1, λ0) = (Λ/(1+Λ), 1/(1+Λ)), both accurate for any log Λ,
so no formula multiplies 0 by ∞.

0, ∞ and log 0 are ordinary values here: callers run these functions under
``np.errstate(all="ignore")`` (the engine does so once per query, not once per call).
"""

from __future__ import annotations

import numpy as np

from credal.network import FloatArray


def share(log_ratio: FloatArray) -> FloatArray:
    """λ1 = Λ/(1+Λ) of log-ratios (±inf allowed): Λ as a number in [0, 1]."""
    return 1.0 / (1.0 + np.exp(-log_ratio))


def pairs(log_ratio: FloatArray) -> FloatArray:
    """(λ1, λ0), the likelihood pair normalised to sum one, of log-ratios (±inf allowed),
    as one (2, ...) array in one exp call."""
    return 1.0 / (1.0 + np.exp(np.multiply.outer((-1.0, 1.0), log_ratio)))


def log_ratio(numerator: FloatArray, denominator: FloatArray) -> FloatArray:
    """log(numerator / denominator) of non-negative arrays; x/0 is +inf, 0/x is -inf."""
    return np.log(numerator) - np.log(denominator)


def parts(log_values: FloatArray, weights: FloatArray | float = 1.0) -> FloatArray:
    """Weighted log terms as (..., 3, 2): finite part, +inf count, -inf count.

    The input is (..., 2) (log Λ⁻, log Λ⁺). A NaN term (a message that came out 0/0)
    stays in the finite part, so it poisons the product instead of vanishing, and the
    engine reports the evidence as impossible. Written into one preallocated array: the
    engine calls this a few times per level on small arrays, where each numpy call's
    overhead, not the arithmetic, is the cost.
    """
    terms = np.empty(log_values.shape[:-1] + (3, 2))
    finite = terms[..., 0, :]
    np.copyto(finite, log_values)
    np.copyto(finite, 0.0, where=np.isinf(log_values))
    np.equal(log_values, np.inf, out=terms[..., 1, :])
    np.equal(log_values, -np.inf, out=terms[..., 2, :])
    if isinstance(weights, np.ndarray):
        terms *= weights[..., None]
    elif weights != 1.0:
        terms *= weights
    return terms


def assemble(terms: FloatArray) -> FloatArray:
    """log Λ (..., 2) from summed ``parts``; +inf and -inf terms together give NaN."""
    finite, positive, negative = terms[..., 0, :], terms[..., 1, :], terms[..., 2, :]
    return finite + np.where(positive > 0, np.inf, 0.0) + np.where(negative > 0, -np.inf, 0.0)


def belief(pi: FloatArray, log_lambda: FloatArray) -> FloatArray:
    """P(X=1 | e) = π Λ / (π Λ + 1 - π), written π / (π + (1-π)/Λ): increasing in both π
    and Λ, and one exp; Λ = ∞ gives 1 and Λ = 0 gives 0 (0/0, NaN, where π rules the
    value out as well: impossible evidence)."""
    return pi / (pi + (1.0 - pi) * np.exp(-log_lambda))
