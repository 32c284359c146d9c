"""Rows whose best value is known in advance: fixed at one end of their interval.

**Claim.** Let X be a node such that no likelihood (evidence factor) has X or a
descendant of X in its scope, and such that the query q is a monotone function of X in
the sense below, increasing (sign +) or decreasing (sign -). Then, for every choice of
all other rows, P(q=1 | e) is non-decreasing (+) or non-increasing (-) in every row
θ_u = P(X=1 | parents = u). So the upper bound is attained with every row of X at its
upper end (+) or lower end (-), the lower bound with the opposite ends, and fixing them
changes neither bound. The rows of X are fixed for every such X at once: each claim
holds whatever the other rows are.

**Proof.** P(e) does not depend on the rows of X or of its descendants: summing the
joint over X's descendants from the leaves up, each conditional sums to one over its
child, since no likelihood involves them. So P(q=1 | e) = P(q=1, e) / P(e) with a
denominator free of θ_u, and P(q=1, e) = Σ_n P(n, e) · P(q=1 | n) over the states n of
the non-descendants of X. Write every descendant D as D = [U_D < p_D(parents of D)] with
U_D independent uniform noise (the standard coupling of a binary conditional), and X as
[U_X < θ_u] where the parents are in state u. If each p_D is monotone in each parent,
with a sign per edge, and every directed path from X to q has the same sign (the product
of its edge signs), then q is, for every value of n and of the noise, a monotone
function of X with that sign (a composition of monotone maps). Hence
P(q=1 | n) = E[f(X, n, U)] is monotone in θ_u with that sign, and so is the sum.

An edge P -> C has sign + when every row of C with P = 1 has a lower end at least the
upper end of the matching row with P = 0 (the other parents fixed): AND and OR gates,
and CPT rows such as (0, [0.2, 0.8]) of an inclusion; sign - the converse (NOT). A node
with no path to q has sign 0: its rows do not matter and take their lower ends.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from credal.inference.elimination.problem import Conditional, Problem
from credal.network import ancestors

UNKNOWN = 2
"""The sign of a node with paths of both signs, or an edge that is not monotone."""


def fix_monotone(problem: Problem, sense: str) -> Problem:
    """The problem with the rows of every node of the claim fixed for ``sense``."""
    touched = {v for f in problem.likelihoods for v in f.scope}
    evidence_above = ancestors(touched, lambda v: problem.conditionals[v].parents
                               if v in problem.conditionals else ())
    signs = _signs(problem)
    fixed = dict(problem.conditionals)
    for child, c in problem.conditionals.items():
        if child in evidence_above or not c.free_rows.size or signs[child] == UNKNOWN:
            continue
        upper = signs[child] != 0 and (signs[child] > 0) == (sense == "upper")
        end = c.upper if upper else c.lower
        fixed[child] = replace(c, lower=end, upper=end)
    return replace(problem, conditionals=fixed)


def _signs(problem: Problem) -> dict[int, int]:
    """The sign (+1, -1, 0, ``UNKNOWN``) of the query in every variable."""
    children: dict[int, list[Conditional]] = {v: [] for v in problem.variables()}
    for c in problem.conditionals.values():
        for p in c.parents:
            children[p].append(c)
    signs = {problem.query: 1}
    for v in reversed(_topological(problem)):
        if v == problem.query:
            continue
        sign = 0
        for c in children[v]:
            below = signs[c.child]
            if below == 0:
                continue
            edge = edge_sign(c, c.parents.index(v))
            path = UNKNOWN if UNKNOWN in (edge, below) else edge * below
            sign = path if sign in (0, path) else UNKNOWN
        signs[v] = sign
    return signs


def _topological(problem: Problem) -> list[int]:
    order: list[int] = []
    placed: set[int] = set()
    for start in sorted(problem.variables()):
        stack = [(start, False)]
        while stack:
            v, expanded = stack.pop()
            if v in placed:
                continue
            if expanded:
                placed.add(v)
                order.append(v)
                continue
            stack.append((v, True))
            if v in problem.conditionals:
                stack.extend((p, False) for p in problem.conditionals[v].parents
                             if p not in placed)
    return order


def edge_sign(c: Conditional, axis: int) -> int:
    """The sign of the edge from parent ``axis`` of ``c`` to its child (claim)."""
    k = len(c.parents)
    rows = np.arange(2**k)
    bit = 1 << (k - 1 - axis)
    on = rows[(rows & bit) != 0]
    off = on - bit
    if np.all(c.lower[on] >= c.upper[off]):
        return 1
    if np.all(c.upper[on] <= c.lower[off]):
        return -1
    return UNKNOWN
