"""One query as a factor problem: the network cut down to what the query depends on.

Every step keeps P(q=1 | e) the same for every distribution of the credal set:

- Only ancestors of the query and of observed nodes are kept: the conditional of any
  other node sums to one out of the joint, whatever its rows are (barren nodes).
- n-ary gates become chains of binary gates over fresh variables: the same function,
  with factors of three variables at most.
- Values ruled out by the structure (gates, rows fixed at 0 or 1, hard evidence, soft
  evidence with ratio 0 or ∞) are propagated to a fixed point (arc consistency): a value
  v of X is impossible when every state with X = v has probability zero under every
  distribution of the credal set, so conditioning on X ≠ v changes nothing. A node left
  with one value is *forced* and treated as observed.
- A forced node's conditional becomes a likelihood of its unforced parents; a factor
  that depends on no unforced variable is a constant per vertex, which cancels in the
  ratio P(q, e) / P(e) (it is checked to be positive at every vertex: evidence of
  probability zero under some distribution leaves the bounds undefined).
- Only the factors connected to the query through unforced variables are kept: the
  others multiply P(q, e) and P(e) alike.

The result separates *conditionals* (the CPT or gate of one unforced node, rows still as
intervals) from *likelihoods* (evidence factors, as sets of tables): the monotonicity
argument of ``credal.inference.elimination.monotone`` needs to know which is which.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from credal.inference.elimination.factors import Factor, factor, restrict
from credal.inference.errors import ImpossibleEvidenceError, InferenceError
from credal.network import CredalNetwork, Kind, ResolvedEvidence, ancestors

MAX_VERSIONS_LOG = 10
"""A likelihood from a forced node with more free rows than this is refused (its vertex
set would be 2^rows tables)."""


@dataclass(frozen=True)
class Conditional:
    """P(child = 1 | parents) ∈ [lower[row], upper[row]], rows row-major over
    ``parents`` (the last fastest), each row chosen separately. Gates have 0/1 rows."""

    child: int
    parents: tuple[int, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def free_rows(self) -> np.ndarray:
        return np.flatnonzero(self.lower < self.upper)

    def tables(self) -> np.ndarray:
        """Every vertex of the rows as a (versions, 2**(parents+1)) table over
        (parents..., child)."""
        free = self.free_rows
        picks = (np.arange(2**free.size)[:, None] >> np.arange(free.size)) & 1
        p_one = np.broadcast_to(self.lower, (picks.shape[0], self.lower.size)).copy()
        p_one[:, free] = np.where(picks, self.upper[free], self.lower[free])
        return np.stack([1.0 - p_one, p_one], axis=-1).reshape(picks.shape[0], -1)


@dataclass(frozen=True)
class Problem:
    """The factors P(q=1 | e) depends on: variables are node indices, and fresh ones
    (beyond the network's nodes) for the links of gate chains."""

    query: int
    conditionals: dict[int, Conditional]
    likelihoods: tuple[Factor, ...]

    def variables(self) -> set[int]:
        found = set(self.conditionals)
        for c in self.conditionals.values():
            found.update(c.parents)
        for f in self.likelihoods:
            found.update(f.scope)
        return found

    def free_parameters(self) -> int:
        """CPT rows with l < h plus likelihoods with more than one version."""
        rows = sum(c.free_rows.size for c in self.conditionals.values())
        return rows + sum(1 for f in self.likelihoods if f.versions > 1)


@dataclass(frozen=True)
class Decided:
    """The query's value is forced by the evidence and the structure."""

    value: int


def problem(network: CredalNetwork, evidence: ResolvedEvidence, query: int) -> Problem | Decided:
    """The reduced problem of P(query = 1 | evidence) (module docstring)."""
    if query in evidence.hard:
        return Decided(evidence.hard[query])
    reduced = system(network, evidence, [query])
    if query in reduced.forced:
        return Decided(reduced.forced[query])
    return _connected(
        Problem(query, reduced.conditionals, reduced.likelihoods)
    )


@dataclass(frozen=True)
class System:
    """Every factor of the kept nodes once forced values are taken out."""

    conditionals: dict[int, Conditional]
    likelihoods: tuple[Factor, ...]
    forced: dict[int, int]


def system(network: CredalNetwork, evidence: ResolvedEvidence, queries: Iterable[int]) -> System:
    """The factors of the ancestors of ``queries`` and of the evidence, with the values
    the evidence forces taken out (module docstring)."""
    if network.is_lifted:
        raise InferenceError(
            "exact inference needs an unlifted network: an edge has multiplicity or "
            "fanout > 1 (expand the copies first)"
        )
    hard = dict(evidence.hard)
    kept = sorted(ancestors([*queries, *hard, *evidence.soft],
                            lambda i: network.nodes[i].parent_indices))
    conditionals = _conditionals(network, kept)
    likelihoods = [_soft_likelihood(i, ratio) for i, ratio in evidence.soft.items()]
    domains = _domains(conditionals, likelihoods, hard)
    forced = {v: d[0] for v, d in domains.items() if len(d) == 1}
    reduced, extra = _restricted(conditionals, forced)
    likelihoods = [*(_restrict_all(f, forced) for f in likelihoods), *extra]
    kept_likelihoods = tuple(f for f in likelihoods if not _constant(f))
    return System(reduced, kept_likelihoods, forced)


_GATE_ROWS = {Kind.AND: (0.0, 0.0, 0.0, 1.0), Kind.OR: (0.0, 1.0, 1.0, 1.0)}


def _conditionals(network: CredalNetwork, kept: list[int]) -> dict[int, Conditional]:
    """The conditional of every kept node, n-ary gates as chains over fresh variables."""
    out: dict[int, Conditional] = {}
    fresh = itertools.count(len(network))
    for index in kept:
        node = network.nodes[index]
        parents = node.parent_indices
        if node.kind is Kind.CPT:
            out[index] = Conditional(index, parents, *node.rows)
        elif node.kind is Kind.NOT:
            out[index] = _precise(index, parents, (1.0, 0.0))
        elif len(parents) == 1:
            out[index] = _precise(index, parents, (0.0, 1.0))
        else:
            inputs = parents[0]
            for position, parent in enumerate(parents[1:], start=2):
                child = index if position == len(parents) else next(fresh)
                out[child] = _precise(child, (inputs, parent), _GATE_ROWS[node.kind])
                inputs = child
    return out


def _precise(child: int, parents: tuple[int, ...], rows: tuple[float, ...]) -> Conditional:
    values = np.array(rows)
    return Conditional(child, parents, values, values)


def _soft_likelihood(node: int, ratio: tuple[float, float]) -> Factor:
    """P(observation | X=0), P(observation | X=1) up to scale, one version per end of the
    ratio interval; ratio ∞ is (0, 1)."""
    ends = sorted(set(ratio))
    return factor((node,), np.array([[0.0, 1.0] if np.isinf(r) else [1.0, r] for r in ends]))


def _support(c: Conditional) -> np.ndarray:
    """Whether each (parents..., child) entry is positive under some vertex."""
    return np.stack([c.lower < 1.0, c.upper > 0.0], axis=-1).reshape((2,) * (len(c.parents) + 1))


def _domains(
    conditionals: dict[int, Conditional], likelihoods: list[Factor], hard: dict[int, int]
) -> dict[int, tuple[int, ...]]:
    """The possible values of every variable, by arc consistency over the supports."""
    constraints = [((*c.parents, c.child), _support(c)) for c in conditionals.values()]
    constraints += [(f.scope, np.asarray((f.grid() > 0).any(axis=0))) for f in likelihoods]
    domains: dict[int, tuple[int, ...]] = {}
    for scope, _ in constraints:
        for v in scope:
            domains[v] = (hard[v],) if v in hard else (0, 1)
    watching: dict[int, list[int]] = {}
    for k, (scope, _) in enumerate(constraints):
        for v in scope:
            watching.setdefault(v, []).append(k)
    pending = set(range(len(constraints)))
    while pending:
        scope, support = constraints[pending.pop()]
        allowed = support.copy()
        for axis, v in enumerate(scope):
            for value in (0, 1):
                if value not in domains[v]:
                    allowed[(slice(None),) * axis + (value,)] = False
        for axis, v in enumerate(scope):
            others = tuple(a for a in range(len(scope)) if a != axis)
            possible = np.asarray(allowed.any(axis=others)) if others else allowed
            narrowed = tuple(value for value in domains[v] if possible[value])
            if not narrowed:
                raise ImpossibleEvidenceError(
                    "the evidence has probability zero under every distribution of the "
                    "credal set (a gate or a row fixed at 0 or 1 rules it out)"
                )
            if narrowed != domains[v]:
                domains[v] = narrowed
                pending.update(watching[v])
    return domains


def _restricted(
    conditionals: dict[int, Conditional], forced: dict[int, int]
) -> tuple[dict[int, Conditional], list[Factor]]:
    """Conditionals of unforced nodes over their unforced parents, and the likelihoods
    that the conditionals of forced nodes leave on their unforced parents."""
    kept: dict[int, Conditional] = {}
    likelihoods = []
    for c in conditionals.values():
        rows = np.arange(2 ** len(c.parents))
        select = np.ones(rows.size, dtype=bool)
        for axis, parent in enumerate(c.parents):
            if parent in forced:
                bit = (rows >> (len(c.parents) - 1 - axis)) & 1
                select &= bit == forced[parent]
        parents = tuple(p for p in c.parents if p not in forced)
        lower, upper = c.lower[select], c.upper[select]
        if c.child not in forced:
            kept[c.child] = Conditional(c.child, parents, lower, upper)
            continue
        if forced[c.child] == 0:
            lower, upper = 1.0 - upper, 1.0 - lower
        free = np.flatnonzero(lower < upper)
        if free.size > MAX_VERSIONS_LOG:
            raise InferenceError(
                f"exact inference: observed node {c.child} has {free.size} free rows "
                f"(more than {MAX_VERSIONS_LOG})"
            )
        picks = (np.arange(2**free.size)[:, None] >> np.arange(free.size)) & 1
        values = np.broadcast_to(lower, (picks.shape[0], lower.size)).copy()
        values[:, free] = np.where(picks, upper[free], lower[free])
        likelihoods.append(factor(parents, values))
    return kept, likelihoods


def _restrict_all(f: Factor, forced: dict[int, int]) -> Factor:
    for v in f.scope:
        if v in forced:
            f = restrict(f, v, forced[v])
    return f


def _constant(f: Factor) -> bool:
    """Whether every version of ``f`` is one number (which cancels); zero at some vertex
    is impossible evidence."""
    if np.any(f.tables.max(axis=1) <= 0):
        raise ImpossibleEvidenceError(
            "the evidence has probability zero under some extreme point of the credal "
            "set, so its conditional bounds are undefined"
        )
    return bool(np.all(f.tables == f.tables[:, :1]))


def _connected(p: Problem) -> Problem:
    """Only the factors connected to the query through unforced variables."""
    factors: list[tuple[int, ...]] = [(*c.parents, c.child) for c in p.conditionals.values()]
    factors += [f.scope for f in p.likelihoods]
    touching: dict[int, list[int]] = {}
    for k, scope in enumerate(factors):
        for v in scope:
            touching.setdefault(v, []).append(k)
    reached_factors: set[int] = set()
    reached = {p.query}
    stack = [p.query]
    while stack:
        for k in touching.get(stack.pop(), ()):
            if k not in reached_factors:
                reached_factors.add(k)
                for v in factors[k]:
                    if v not in reached:
                        reached.add(v)
                        stack.append(v)
    return replace(
        p,
        conditionals={v: c for v, c in p.conditionals.items() if v in reached},
        likelihoods=tuple(f for f in p.likelihoods if f.scope and f.scope[0] in reached),
    )
