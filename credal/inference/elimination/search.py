"""An inner bracket: the lowest and highest P(q=1 | e) found at vertices of the credal set.

When exact elimination runs out of time, the bounds can still be bracketed from inside:
every vertex (each free row at one end, each likelihood at one of its versions) is a
distribution of the credal set, so the smallest and largest posterior found among
vertices are values that real members attain; the exact lower bound is at most the
first and the exact upper bound at least the second.

The search is coordinate ascent: the posterior is a ratio of two functions linear in
any one parameter, so the best value of one parameter, the others held, is one of its
ends; parameters are switched one at a time while that improves, from the all-lower and
all-upper vertices and then from random ones, until the deadline. Each vertex is
evaluated by plain variable elimination in an order compiled once.
"""

from __future__ import annotations

import itertools
import string
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from credal.inference.elimination.budget import now
from credal.inference.elimination.factors import Factor, factor
from credal.inference.elimination.problem import Problem
from credal.inference.errors import InferenceError

LETTERS = string.ascii_letters


@dataclass(frozen=True)
class Parameter:
    """A free row of a conditional (``row`` set) or a likelihood with several versions."""

    key: int
    row: int | None
    options: int


def inner_bound(problem: Problem, sense: str, deadline: float, seed: int = 0) -> float:
    """The lowest (``sense`` "lower") or highest posterior found at vertices before
    ``deadline`` (module docstring); the two starting vertices are searched from
    whatever the time."""
    vertices = Vertices(problem)
    parameters = vertices.parameters
    evaluate = vertices.posterior
    rng = np.random.default_rng(seed)
    starts = [np.zeros(len(parameters), dtype=int),
              np.array([p.options - 1 for p in parameters], dtype=int)]
    pick = min if sense == "lower" else max
    found: float | None = None
    while starts or (parameters and now() < deadline):
        start = starts.pop(0) if starts else np.array(
            [rng.integers(p.options) for p in parameters], dtype=int)
        value = _ascend(evaluate, parameters, start, sense, deadline)
        found = value if found is None else pick(found, value)
    assert found is not None
    return found


def _ascend(
    evaluate: Callable[[np.ndarray], float],
    parameters: list[Parameter],
    choice: np.ndarray,
    sense: str,
    deadline: float,
) -> float:
    sign = 1.0 if sense == "upper" else -1.0
    value = evaluate(choice)
    improved = True
    while improved and now() < deadline:
        improved = False
        for k, parameter in enumerate(parameters):
            for option in range(parameter.options):
                if option == choice[k]:
                    continue
                trial = choice.copy()
                trial[k] = option
                candidate = evaluate(trial)
                if sign * (candidate - value) > 1e-15:
                    choice, value, improved = trial, candidate, True
    return value


class Vertices:
    """The vertices of a problem, and P(q=1 | e) at each by plain variable elimination
    in an order fixed once (no sets of tables, no pruning)."""

    def __init__(self, problem: Problem) -> None:
        self._problem = problem
        self.parameters = [Parameter(child, int(row), 2)
                           for child, c in problem.conditionals.items() for row in c.free_rows]
        self.parameters += [Parameter(k, None, f.versions)
                            for k, f in enumerate(problem.likelihoods) if f.versions > 1]
        scopes = [(*c.parents, c.child) for c in problem.conditionals.values()]
        scopes += [f.scope for f in problem.likelihoods]
        self._steps, self._final = _plan(scopes, problem.query)

    def every(self) -> Iterator[np.ndarray]:
        """Every vertex, as one option per parameter."""
        for choice in itertools.product(*(range(p.options) for p in self.parameters)):
            yield np.array(choice, dtype=int)

    def posterior(self, choice: np.ndarray) -> float:
        tables = self._tables(choice)
        for inputs, subscripts in self._steps:
            tables.append(np.einsum(subscripts, *(tables[i] for i in inputs)))
        final = np.ones(2)
        for i in self._final:
            final = final * tables[i]
        return float(final[1] / final.sum())

    def _tables(self, choice: np.ndarray) -> list[np.ndarray]:
        problem = self._problem
        conditionals = dict(problem.conditionals)
        likelihoods = list(problem.likelihoods)
        for parameter, option in zip(self.parameters, choice, strict=True):
            if parameter.row is None:
                f = likelihoods[parameter.key]
                likelihoods[parameter.key] = Factor(f.scope, f.tables[option : option + 1])
            else:
                c = conditionals[parameter.key]
                end = c.upper if option else c.lower
                value = end[parameter.row]
                lower, upper = c.lower.copy(), c.upper.copy()
                lower[parameter.row] = upper[parameter.row] = value
                conditionals[parameter.key] = replace(c, lower=lower, upper=upper)
        out = [factor((*c.parents, c.child), c.tables()).grid()[0]
               for c in conditionals.values()]
        out += [f.grid()[0] for f in likelihoods]
        return out


def _plan(
    scopes: list[tuple[int, ...]], query: int
) -> tuple[list[tuple[list[int], str]], list[int]]:
    """Einsum steps summing out every variable but the query (fewest variables in each
    message first), and the indices of the tables left over the query."""
    live = {i: s for i, s in enumerate(scopes)}
    steps = []
    next_index = len(scopes)
    while True:
        variables = {v for s in live.values() for v in s} - {query}
        if not variables:
            break
        variable = min(variables, key=lambda v: len(
            {w for s in live.values() if v in s for w in s}))
        inputs = [i for i, s in live.items() if variable in s]
        merged = list(dict.fromkeys(w for i in inputs for w in live[i]))
        if len(merged) > len(LETTERS):
            raise InferenceError(
                f"a vertex of this problem needs a table over {len(merged)} variables: "
                "too wide to evaluate"
            )
        letter = {v: LETTERS[k] for k, v in enumerate(merged)}
        out = tuple(w for w in merged if w != variable)
        subscripts = ",".join("".join(letter[w] for w in live[i]) for i in inputs)
        steps.append((inputs, subscripts + "->" + "".join(letter[w] for w in out)))
        for i in inputs:
            del live[i]
        live[next_index] = out
        next_index += 1
    return steps, [i for i, s in live.items() if s]
