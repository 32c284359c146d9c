"""Parts of the problem that meet the rest in one variable, solved on their own.

A *pendant* at a variable Y is a set of factors that shares no variable but Y with the
rest of the problem (Y is a cut vertex of the factor graph that separates it from the
query). Its factors multiply, summed over its own variables, into one message over Y;
over the vertices of its rows that message is a set of vectors (m0, m1), and by the
argument of ``credal.inference.elimination.factors`` only the rays of the smallest and
largest m1 / (m0 + m1) matter. Those two numbers are the bounds of P(Y=1) in the
pendant alone (with a uniform prior on Y when Y's own conditional is not part of it),
a query of the same kind, solved by the same engine.

So a pendant is replaced by one factor over Y with those two versions: Y's conditional,
as a root with interval [lower, upper], when the pendant held Y's conditional (the
scale of the message cancels in the ratio, so a normalised message is a prior); else a
likelihood of Y with ratio interval [lower/(1-lower), upper/(1-upper)]. The first case
matters beyond size: a node whose evidence lay in a pendant becomes a root without
evidence, and ``monotone`` can then fix its row.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from credal.inference.elimination.factors import Factor, factor
from credal.inference.elimination.problem import Conditional, Problem

Solver = Callable[[Problem], tuple[float, float]]
"""Bounds of P(query = 1) of a problem."""


def collapse_pendants(problem: Problem, solve: Solver) -> Problem:
    """The problem with every outermost pendant replaced by one factor (module docstring)."""
    graph = _FactorGraph(problem)
    conditionals = dict(problem.conditionals)
    likelihoods = list(problem.likelihoods)
    removed_likelihoods: set[int] = set()
    for variable, members in graph.pendants().items():
        held = [graph.factors[m] for m in members]
        own = ("conditional", variable) in held
        if len(held) == 1 and graph.scope(held[0]) == (variable,):
            continue  # one factor over Y alone: nothing to gain
        sub_conditionals = {key: conditionals[key] for kind, key in held if kind == "conditional"}
        if not own:
            half = np.array([0.5])
            sub_conditionals[variable] = Conditional(variable, (), half, half)
        sub_likelihoods = tuple(likelihoods[key] for kind, key in held if kind == "likelihood")
        lower, upper = solve(Problem(variable, sub_conditionals, sub_likelihoods))
        for kind, key in held:
            if kind == "conditional":
                del conditionals[key]
            else:
                removed_likelihoods.add(key)
        if own:
            conditionals[variable] = Conditional(
                variable, (), np.array([lower]), np.array([upper])
            )
        else:
            likelihoods.append(_ratio_likelihood(variable, lower, upper))
    kept = tuple(f for k, f in enumerate(likelihoods) if k not in removed_likelihoods)
    return replace(problem, conditionals=conditionals, likelihoods=kept)


def _ratio_likelihood(variable: int, lower: float, upper: float) -> Factor:
    return factor((variable,), np.unique([[1.0 - lower, lower], [1.0 - upper, upper]], axis=0))


class _FactorGraph:
    """The bipartite graph of variables and factors, searched from the query."""

    def __init__(self, problem: Problem) -> None:
        self.factors: list[tuple[str, int]] = [("conditional", v) for v in problem.conditionals]
        self.factors += [("likelihood", k) for k in range(len(problem.likelihoods))]
        self._problem = problem
        self.variables = sorted(problem.variables())
        self._index = {v: i for i, v in enumerate(self.variables)}
        size = len(self.variables) + len(self.factors)
        self.neighbours: list[list[int]] = [[] for _ in range(size)]
        for k, key in enumerate(self.factors):
            for v in self.scope(key):
                self.neighbours[len(self.variables) + k].append(self._index[v])
                self.neighbours[self._index[v]].append(len(self.variables) + k)

    def scope(self, key: tuple[str, int]) -> tuple[int, ...]:
        kind, item = key
        if kind == "conditional":
            c = self._problem.conditionals[item]
            return (*c.parents, c.child)
        return self._problem.likelihoods[item].scope

    def pendants(self) -> dict[int, list[int]]:
        """For each variable cutting off outermost pendants, their factors' indices."""
        order, first, last, low, children = self._search(self._index[self._problem.query])
        cuts = []
        for vertex in order[1:]:
            if vertex >= len(self.variables):
                continue
            for child in children[vertex]:
                if low[child] >= first[vertex]:
                    cuts.append((first[child], last[child], vertex))
        cuts.sort()
        out: dict[int, list[int]] = {}
        covered = -1
        for start, end, vertex in cuts:
            if start <= covered:
                continue  # inside a pendant already taken whole
            covered = max(covered, end)
            members = [w - len(self.variables) for w in order[start : end + 1]
                       if w >= len(self.variables)]
            out.setdefault(self.variables[vertex], []).extend(members)
        return out

    def _search(
        self, root: int
    ) -> tuple[list[int], dict[int, int], dict[int, int], dict[int, int], dict[int, list[int]]]:
        """Depth-first search (iterative Tarjan): vertices in discovery order, each
        vertex's discovery index, the last index of its subtree, its low point and
        its children in the search tree."""
        order: list[int] = []
        first: dict[int, int] = {}
        last: dict[int, int] = {}
        low: dict[int, int] = {}
        children: dict[int, list[int]] = {}
        first[root] = low[root] = 0
        order.append(root)
        children[root] = []
        stack = [(root, -1, iter(self.neighbours[root]))]
        while stack:
            vertex, parent, pending = stack[-1]
            advanced = False
            for w in pending:
                if w == parent:
                    continue
                if w in first:
                    low[vertex] = min(low[vertex], first[w])
                    continue
                first[w] = low[w] = len(order)
                order.append(w)
                children[w] = []
                children[vertex].append(w)
                stack.append((w, vertex, iter(self.neighbours[w])))
                advanced = True
                break
            if not advanced:
                stack.pop()
                last[vertex] = len(order) - 1
                if stack:
                    up = stack[-1][0]
                    low[up] = min(low[up], low[vertex])
        return order, first, last, low, children
