"""The exact engine: lower and upper bounds over the whole credal set, query by query.

For each queried node the network is cut down to what the query depends on
(``problem``), parts that meet the rest in one variable are solved on their own and
replaced by an interval (``pendants``), rows whose best end is known are fixed
(``monotone``), and variable elimination over sets of tables does the rest
(``eliminate``). Every step keeps both bounds exactly as they are over the unlifted,
separately specified credal set with strong independence; the modules' docstrings give
the arguments, and the tests check them against enumeration of every vertex.

Identical copies (the objects of one label in a grounding) are solved once: a part of
the problem is keyed by its content with variables renamed in order, so the pendant of
the second chair is the first chair's, already solved. Their combinations are counted,
not enumerated: messages equal up to scale are one version (``factors.prune``), so k
copies with two choices each leave k + 1 messages where a product of choices would
leave 2^k, wherever the copies enter the rest symmetrically (an OR over them, as in an
existential restriction).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from credal.inference.elimination.budget import now
from credal.inference.elimination.eliminate import eliminate
from credal.inference.elimination.monotone import fix_monotone
from credal.inference.elimination.pendants import collapse_pendants
from credal.inference.elimination.problem import Decided, Problem, problem
from credal.inference.elimination.search import inner_bound
from credal.inference.elimination.support import check_evidence
from credal.network import CredalNetwork, Evidence, Result

__all__ = ["Bracket", "Elimination"]

SEARCH_SECONDS = 1.0
"""Time of the vertex search for one query whose exact bounds ran out of time."""


@dataclass(frozen=True)
class Bracket:
    """Bounds of one query: exact, or (``exact`` False) an inner bracket found at
    vertices, which the exact interval contains."""

    lower: float
    upper: float
    exact: bool


class Elimination:
    """Exact bounds of P(X=1 | evidence) on unlifted networks.

    ``solved`` may be shared between engines (say, one per grounding): it holds the
    bounds of every part solved so far, keyed by content.
    """

    name = "exact"

    def __init__(
        self,
        network: CredalNetwork,
        time_limit: float | None = None,
        solved: dict[tuple[object, ...], tuple[float, float]] | None = None,
    ) -> None:
        self.network = network
        self.time_limit = time_limit
        self._solved = {} if solved is None else solved
        self._checked: set[tuple[object, ...]] = set()

    def bounds(
        self, evidence: Evidence | None, node: int, deadline: float | None = None
    ) -> tuple[float, float]:
        """[lower, upper] of P(node = 1 | evidence); ``OutOfTime`` past ``deadline``
        (a ``budget.now()`` value: CPU seconds of this thread)."""
        reduced = self._problem(evidence, node, deadline)
        if isinstance(reduced, Decided):
            return float(reduced.value), float(reduced.value)
        return self.solve(reduced, deadline)

    def inner(
        self, evidence: Evidence | None, node: int, seconds: float = SEARCH_SECONDS
    ) -> Bracket:
        """An inner bracket of P(node = 1 | evidence) from a search of ``seconds`` over
        vertices (``search``), for when ``bounds`` runs out of time."""
        reduced = self._problem(evidence, node)
        if isinstance(reduced, Decided):
            return Bracket(float(reduced.value), float(reduced.value), exact=True)
        half = seconds / 2
        lower = inner_bound(fix_monotone(reduced, "lower"), "lower", now() + half)
        upper = inner_bound(fix_monotone(reduced, "upper"), "upper", now() + half)
        return Bracket(lower, upper, exact=False)

    def query(self, evidence: Evidence | None = None, nodes: Iterable[int] | None = None) -> Result:
        """Bounds of every node in ``nodes`` (default: all); nodes not asked are NaN.
        Raises ``OutOfTime`` when ``time_limit`` seconds pass before all are done."""
        deadline = None if self.time_limit is None else now() + self.time_limit
        lower = np.full(len(self.network), np.nan)
        upper = np.full(len(self.network), np.nan)
        for node in range(len(self.network)) if nodes is None else nodes:
            lower[node], upper[node] = self.bounds(evidence, node, deadline)
        return Result(self.network, lower, upper, self.name)

    def _problem(
        self, evidence: Evidence | None, node: int, deadline: float | None = None
    ) -> Problem | Decided:
        resolved = (evidence or Evidence()).resolved(self.network)
        key = (tuple(sorted(resolved.hard.items())), tuple(sorted(resolved.soft.items())))
        if key not in self._checked:
            check_evidence(self.network, resolved, deadline)
            self._checked.add(key)
        return problem(self.network, resolved, node)

    def solve(self, p: Problem, deadline: float | None = None) -> tuple[float, float]:
        """[lower, upper] of P(query = 1) of a reduced problem (``problem.problem``)."""
        key = _signature(p)
        if key not in self._solved:
            collapsed = collapse_pendants(p, lambda part: self.solve(part, deadline))
            low, high = (
                eliminate(fix_monotone(collapsed, sense), sense, deadline)
                for sense in ("lower", "upper")
            )
            self._solved[key] = (min(max(low, 0.0), 1.0), min(max(high, 0.0), 1.0))
        return self._solved[key]


def _signature(p: Problem) -> tuple[object, ...]:
    """The problem's content with variables renamed 0, 1, ... in order of their ids."""
    rename = {v: i for i, v in enumerate(sorted(p.variables()))}
    conditionals = tuple(
        (rename[c.child], tuple(rename[v] for v in c.parents), c.lower.tobytes(),
         c.upper.tobytes())
        for _, c in sorted(p.conditionals.items())
    )
    likelihoods = tuple(sorted(
        (tuple(rename[v] for v in f.scope), f.tables.tobytes()) for f in p.likelihoods
    ))
    return rename[p.query], conditionals, likelihoods

