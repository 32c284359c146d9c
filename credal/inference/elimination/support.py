"""Whether some distribution of the credal set gives the evidence probability zero.

Conditional bounds are defined only when every extreme point gives the evidence a
positive probability (``ImpossibleEvidenceError``), and the bounds themselves never need
to look at a vertex that the pruning of ``factors`` has shown to be no better than
others, so this is checked once per evidence, on its own.

A vertex gives P(e) = 0 exactly when the supports of its tables (where they are
positive) leave no state: a question about supports alone. Elimination over sets of
supports (AND for products, OR for sums) answers it; a support that contains another is
never needed (it reaches zero only where the smaller one does). Without a table entry
that is zero at some vertex and positive at another, every vertex has the same support,
and structural impossibility is found by the elimination of the bounds itself.
"""

from __future__ import annotations

import numpy as np

from credal.inference.elimination.budget import check
from credal.inference.elimination.factors import Factor, factor, product
from credal.inference.elimination.problem import system
from credal.inference.errors import ImpossibleEvidenceError
from credal.network import CredalNetwork, ResolvedEvidence


def check_evidence(
    network: CredalNetwork, evidence: ResolvedEvidence, deadline: float | None = None
) -> None:
    """Raise ``ImpossibleEvidenceError`` if some vertex gives P(evidence) = 0
    (``OutOfTime`` past ``deadline``)."""
    if not evidence.hard and not evidence.soft:
        return
    reduced = system(network, evidence, [])
    supports = [factor((*c.parents, c.child), c.tables() > 0)
                for c in reduced.conditionals.values()]
    supports += [factor(f.scope, f.tables > 0) for f in reduced.likelihoods]
    if not any(_varies(f) for f in supports) or not _zero_reachable(supports, deadline):
        return
    raise ImpossibleEvidenceError(
        "the evidence has probability zero under some extreme point of the credal set, "
        "so its conditional bounds are undefined"
    )


def _varies(f: Factor) -> bool:
    return bool(np.any(f.tables.min(axis=0) != f.tables.max(axis=0)))


def _zero_reachable(factors: list[Factor], deadline: float | None) -> bool:
    """Whether some choice of one support per factor leaves no state."""
    pool = [_minimal(f) for f in factors]
    while True:
        check(deadline)
        variables = {v for f in pool for v in f.scope}
        if not variables:
            return any(bool(np.any(f.tables == 0)) for f in pool)
        variable = min(variables, key=lambda v: len(
            {w for f in pool if v in f.scope for w in f.scope}))
        bucket = [f for f in pool if variable in f.scope]
        pool = [f for f in pool if variable not in f.scope]
        message = bucket[0]
        for f in bucket[1:]:
            message = _minimal(product(message, f))
        axis = message.scope.index(variable)
        summed = message.grid().any(axis=axis + 1).reshape(message.versions, -1)
        pool.append(_minimal(Factor(message.scope[:axis] + message.scope[axis + 1:],
                                    summed.astype(float))))


def _minimal(f: Factor) -> Factor:
    """The inclusion-minimal supports of ``f``, without repeats."""
    tables = np.unique(f.tables > 0, axis=0)
    inside = np.asarray((tables[:, None, :] <= tables[None, :, :]).all(axis=2))  # i ⊆ j
    np.fill_diagonal(inside, False)
    keep = ~inside.T.any(axis=1)  # drop j when some other i ⊆ j
    return Factor(f.scope, tables[keep].astype(float))
