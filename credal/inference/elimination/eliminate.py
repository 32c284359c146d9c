"""Variable elimination over sets of tables: the bound of one query, exactly.

Every conditional becomes a factor with one table per vertex of its free rows, and
every likelihood keeps its versions. Variables other than the query are summed out one
at a time: the factors that mention it are multiplied (pruning after every product) and
summed over it, and the message is pruned again (``factors.prune``). What is left is a
set of messages over the query, each (P(q=0, e), P(q=1, e)) of some vertex up to scale;
the bound is the smallest or largest share of q=1 among them.

The order is greedy: next the variable whose message has the fewest variables, then
the fewest versions multiplied. A deadline is checked between steps.
"""

from __future__ import annotations

import numpy as np

from credal.inference.elimination.budget import check
from credal.inference.elimination.factors import Factor, factor, product, prune, sum_out
from credal.inference.elimination.problem import Problem
from credal.inference.errors import OutOfTime

MAX_ROW_VERSIONS_LOG = 8
"""A conditional with more free rows than this is one factor per free row (each row's
choice is independent, so the product of the row factors is the conditional)."""
MAX_CELLS = 2**23
"""A product of sets larger than this many table cells (64 MB) is out of the budget."""


def eliminate(problem: Problem, sense: str, deadline: float | None = None) -> float:
    """The lower (``sense`` "lower") or upper bound of P(query = 1 | e)."""
    factors = [prune(f, problem.query, sense, hull=False) for f in _factors(problem)]
    buckets = _Buckets(factors)
    while True:
        variable = buckets.cheapest(problem.query)
        if variable is None:
            break
        check(deadline)
        bucket = sorted(buckets.take(variable), key=lambda f: f.versions)
        message = _multiplied(bucket, problem.query, sense, deadline)
        buckets.add(prune(sum_out(message, variable), problem.query, sense, deadline=deadline))
    message = _multiplied(buckets.remaining(), problem.query, sense, deadline)
    share = message.tables[:, 1] / message.tables.sum(axis=1)
    return float(share.min() if sense == "lower" else share.max())


def _multiplied(
    factors: list[Factor], query: int, sense: str, deadline: float | None
) -> Factor:
    """The pruned product of ``factors``, pruning after each product."""
    message = factors[0]
    for f in factors[1:]:
        scope = set(message.scope) | set(f.scope)
        if message.versions * f.versions * 2 ** len(scope) > MAX_CELLS:
            raise OutOfTime(
                f"exact inference: {message.versions} x {f.versions} tables over "
                f"{len(scope)} variables exceed {MAX_CELLS} cells"
            )
        message = prune(product(message, f), query, sense, deadline=deadline)
    return message


def _factors(problem: Problem) -> list[Factor]:
    out = list(problem.likelihoods)
    for c in problem.conditionals.values():
        scope = (*c.parents, c.child)
        free = c.free_rows
        if free.size <= MAX_ROW_VERSIONS_LOG:
            out.append(factor(scope, c.tables()))
            continue
        base = np.stack([1.0 - c.lower, c.lower], axis=-1)
        base[free] = 1.0  # each free row comes from its own factor below
        out.append(factor(scope, base.reshape(1, -1)))
        for row in free:
            tables = np.ones((2, c.lower.size, 2))
            for version, p in enumerate((c.lower[row], c.upper[row])):
                tables[version, row] = (1.0 - p, p)
            out.append(factor(scope, tables.reshape(2, -1)))
    return out


class _Buckets:
    """The current factors, indexed by variable, with the elimination cost of each."""

    def __init__(self, factors: list[Factor]) -> None:
        self._factors: dict[int, Factor] = {}
        self._by_variable: dict[int, set[int]] = {}
        self._next = 0
        for f in factors:
            self.add(f)

    def add(self, f: Factor) -> None:
        if not f.scope:
            return  # a constant per vertex (checked positive by prune): it cancels
        key = self._next
        self._next += 1
        self._factors[key] = f
        for v in f.scope:
            self._by_variable.setdefault(v, set()).add(key)

    def take(self, variable: int) -> list[Factor]:
        keys = self._by_variable.pop(variable)
        taken = [self._factors.pop(k) for k in keys]
        for f in taken:
            for v in f.scope:
                if v != variable:
                    self._by_variable[v] -= keys
        return taken

    def cheapest(self, query: int) -> int | None:
        best: tuple[tuple[int, float], int] | None = None
        for v, keys in self._by_variable.items():
            if v == query:
                continue
            scope: set[int] = set()
            versions = 1.0
            for k in keys:
                scope.update(self._factors[k].scope)
                versions *= self._factors[k].versions
            cost = (len(scope) - 1, versions)
            if best is None or cost < best[0]:
                best = (cost, v)
        return None if best is None else best[1]

    def remaining(self) -> list[Factor]:
        return list(self._factors.values())
