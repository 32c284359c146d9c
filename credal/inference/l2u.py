"""L2U: loopy 2U, interval message passing on binary credal networks.

Messages follow DESIGN.md section 3: π messages bound P(X=1 | evidence above), λ messages
are log likelihood-ratio intervals. Without evidence every Λ is 1 and a single forward
pass, level by level in topological order, is the fixed point.

With evidence, sweeps repeat until the largest change of any edge message in one sweep
(π, and λ as Λ/(1+Λ) so that 0 and ∞ compare) is below the tolerance, or ``max_sweeps``
is reached (and at least two sweeps ran); the result says whether it converged. The first
sweep goes level by level (π forward, then λ backward: each update sees the newest
messages), which puts every λ of a polytree in place and starts loopy networks close to
their fixed point. Later sweeps flood: each node group (one kernel and parent count,
whatever the level) updates at once, groups in order of their mean level and λ in the
reverse order, each reading the newest messages; that is a few numpy calls per group
however deep the network (a level sweep makes a few calls per level). Flooding iterates
the same equations, so it has the same fixed points, but it can oscillate, or crawl
around a loop, where the level schedule settles quickly; when ten flooding sweeps fail to
cut the change tenfold (``_flooding_pays``), the engine goes back to level sweeps for the
rest of the budget.
``Result.sweeps`` counts sweeps of both kinds.
Where a loopy network has several fixed points (deterministic rows), which one is reached
can depend on the schedule: on the 18 UAI benchmarks with evidence and the bundled
ontology's groundings this one reaches the level schedule's to within 3e-10.
"""

from __future__ import annotations

import numpy as np

from credal.inference.errors import ImpossibleEvidenceError, InferenceError
from credal.inference.likelihood import assemble, belief, pairs, parts, share
from credal.inference.messages import group_lambda, group_pi
from credal.inference.plan import (
    Group,
    Level,
    Plan,
    compile_plan,
    edge_counts,
    same_structure,
)
from credal.network import CredalNetwork, Evidence, ResolvedEvidence, Result

LEVEL_SWEEPS = 1
"""Level sweeps before flooding. At least one is needed: flooding from the initial
messages (every π message 0) passes through 0/0 states on groundings with observed gates
(of 1500 random networks it wrongly called the evidence impossible on two, this schedule
on one), and flooding from π = 0.5 instead settles on mastermind1-3 and xandes in other
fixed points (up to 0.93 away) than the level schedule; after one level sweep it reaches
the level schedule's fixed point on all 18 UAI benchmarks. More level sweeps did not
pay."""

MIN_SWEEPS = 2
"""Sweeps before a small change may stop the loop: the first one is measured against the
initial messages (π 0, Λ 1), which are no estimate of anything."""

FLOOD_WINDOW = 10
"""Flooding goes on while every window of this many sweeps cuts the change tenfold."""


class L2U:
    """Loopy 2U engine; construction compiles the network, ``query`` only does array work."""

    name = "l2u"

    def __init__(
        self, network: CredalNetwork, tolerance: float = 1e-10, max_sweeps: int = 1000
    ) -> None:
        if not tolerance > 0:
            raise InferenceError(f"L2U tolerance must be positive, got {tolerance}")
        if max_sweeps < 1:
            raise InferenceError(f"L2U max_sweeps must be at least 1, got {max_sweeps}")
        self.network = network
        self.tolerance = tolerance
        self.max_sweeps = max_sweeps
        self._plan = compile_plan(network)

    def with_counts(self, network: CredalNetwork) -> L2U:
        """An engine for ``network``, which differs from this one's at most in edge counts.

        Lifted groundings of one template differ only in multiplicities and fanouts, so
        the compiled plan is reused with its count arrays swapped (no recompiling).
        """
        if not same_structure(self.network, network):
            raise InferenceError(
                "with_counts needs a network with the same nodes, kinds, parents and CPT "
                "rows as the compiled one; compile a new L2U for a different network"
            )
        engine = object.__new__(L2U)
        engine.network = network
        engine.tolerance = self.tolerance
        engine.max_sweeps = self.max_sweeps
        engine._plan = self._plan.with_counts(*edge_counts(network))
        return engine

    def query(self, evidence: Evidence | None = None) -> Result:
        """Bounds of P(X=1 | evidence) for every node."""
        resolved = (evidence or Evidence()).resolved(self.network)
        with np.errstate(all="ignore"):
            if not resolved.hard and not resolved.soft:
                pi = self._prior()
                size = self._plan.size
                return Result(self.network, pi[:size, 0], pi[:size, 1], self.name, True, 1, 0.0)
            propagation = _Propagation(self._plan, resolved)
            sweeps, change = propagation.run(self.tolerance, self.max_sweeps)
            bounds = propagation.beliefs()
        undefined = np.flatnonzero(np.isnan(bounds).any(axis=1))
        if undefined.size or np.isnan(change):
            where = f"node {self.network.nodes[undefined[0]].name!r}: " if undefined.size else ""
            raise ImpossibleEvidenceError(
                f"{where}a message came out 0/0: the evidence has probability zero under "
                "some extreme point of the credal set, so conditional bounds are undefined"
            )
        converged = bool(change < self.tolerance)
        return Result(
            self.network, bounds[:, 0], bounds[:, 1], self.name, converged, sweeps, change
        )

    def _prior(self) -> np.ndarray:
        """One forward pass: with Λ ≡ 1 every π message to a child is the parent's π."""
        pi = _with_constants(np.empty((self._plan.size, 2)))
        for level in self._plan.levels:
            for group in level.groups:
                pi[group.nodes] = group_pi(group, pi[group.parents])
        return pi


def _flooding_pays(changes: list[float]) -> bool:
    """Whether flooding still converges fast enough: its last ``FLOOD_WINDOW`` sweeps cut the
    change at least tenfold (once it has not, level sweeps take over for good).

    A level sweep costs as much as a few up to a few dozen flooding sweeps, and converges
    like two to four of them; flooding that gains less than a decade in ten sweeps is
    oscillating or crawling around a loop, where the level schedule does better.
    """
    return len(changes) <= FLOOD_WINDOW or changes[-1] <= 0.1 * changes[-1 - FLOOD_WINDOW]


def _with_constants(values: np.ndarray) -> np.ndarray:
    """Append the rows π = 0 and π = 1 that dummy parents read (see ``plan``)."""
    return np.concatenate((values, [[0.0, 0.0], [1.0, 1.0]]))


class _Propagation:
    """The message arrays of one query and the sweeps over them.

    Λ of node X is kept as a finite log part plus counts of +inf and -inf terms (soft
    evidence and children's messages, each child counted once per fanout), so the π message
    to a child can take that child's term back out exactly.
    """

    def __init__(self, plan: Plan, evidence: ResolvedEvidence) -> None:
        self.plan = plan
        self.observed = np.full(plan.size, np.nan)
        for node, value in evidence.hard.items():
            self.observed[node] = value
        self.free = np.isnan(self.observed)[:, None]
        self.clamped = np.where(self.observed == 1, np.inf, -np.inf)[:, None]  # log Λ
        self.edge_free = self.free[plan.edge_parent]  # π messages from unobserved parents
        self.edge_observed = self.observed[plan.edge_parent, None]  # the others: the value
        soft = np.zeros((plan.size, 2))
        for node, (a, b) in evidence.soft.items():
            soft[node] = np.log(a), np.log(b)
        self.base = parts(soft)  # (n, 3, 2): see ``likelihood.parts``
        self.terms = self.base.copy()
        self.log_lambda = self._lambda(np.arange(plan.size))
        self.pairs = pairs(self.log_lambda)  # (2, n, 2): λ1 and λ0 of every Λ bound
        self.pi = np.zeros((plan.size, 2))
        for group in plan.roots:
            self.pi[group.nodes] = group_pi(group, np.zeros((group.nodes.size, 0, 2)))
        self.pi_msg = _with_constants(np.zeros((plan.edges, 2)))
        self.lambda_msg = np.zeros_like(self.pi_msg)

    def run(self, tolerance: float, max_sweeps: int) -> tuple[int, float]:
        """Sweep until the largest message change is below ``tolerance``; (sweeps, change)."""
        edges = self.plan.edges
        change = np.inf
        sweeps = 0
        flood_changes: list[float] = []  # of the flooding sweeps so far
        old_lambda = share(self.lambda_msg[:edges])
        while sweeps < max_sweeps and not (sweeps >= MIN_SWEEPS and change < tolerance):
            old_pi = self.pi_msg[:edges].copy()
            flooding = sweeps >= LEVEL_SWEEPS and _flooding_pays(flood_changes)
            if flooding:
                self._flood()
            else:
                self._level_sweep()
            sweeps += 1
            new_lambda = share(self.lambda_msg[:edges])
            change = max(
                float(np.abs(self.pi_msg[:edges] - old_pi).max(initial=0.0)),
                float(np.abs(new_lambda - old_lambda).max(initial=0.0)),
            )
            old_lambda = new_lambda
            if np.isnan(change):
                break  # impossible evidence: the beliefs say where
            if flooding:
                flood_changes.append(change)
        return sweeps, change

    def beliefs(self) -> np.ndarray:
        """(n, 2) bounds of P(X=1 | e); observed nodes get their value."""
        return np.where(self.free, belief(self.pi, self.log_lambda), self.observed[:, None])

    def _flood(self) -> None:
        """One flooding sweep: Λ of every node, then π group by group, then λ backwards.

        Λ of every node comes from the previous sweep's λ messages (one
        ``np.add.reduceat`` over the edges sorted by parent). Then, in the plan's group
        order (by mean level), each group's π is computed from the newest π messages and
        its own π messages are sent at once, so later groups read them in the same sweep;
        the λ messages follow in the reverse order, reading the new π messages. On the
        bundled ontology's groundings this takes about half the sweeps of a Jacobi flood
        for a few numpy calls more per sweep.
        """
        plan = self.plan
        own = parts(self.lambda_msg[: plan.edges])  # (E, 3, 2)
        weighted = (own * plan.edge_fanout[:, None, None])[plan.by_parent]
        self.terms = self.base.copy()
        self.terms[plan.senders] += np.add.reduceat(weighted, plan.starts, axis=0)
        self.log_lambda = np.where(self.free, assemble(self.terms), self.clamped)
        self.pairs = pairs(self.log_lambda)
        self._send_pi(plan.root_out, own[plan.root_out])
        for group, out_edges in zip(plan.groups, plan.group_out, strict=True):
            self.pi[group.nodes] = group_pi(group, self.pi_msg[group.in_edges])
            self._send_pi(out_edges, own[out_edges])
        for group in reversed(plan.groups):
            self._lambda_messages(group)

    def _send_pi(self, edges: np.ndarray, own: np.ndarray) -> None:
        """π messages along ``edges``: the parent's belief without that child's λ (``own``,
        its ``parts``); an observed parent sends its value."""
        source = self.plan.edge_parent[edges]
        message = belief(self.pi[source], assemble(self.terms[source] - own))
        self.pi_msg[edges] = np.where(self.edge_free[edges], message, self.edge_observed[edges])

    def _level_sweep(self) -> None:
        """π level by level in topological order, then λ level by level backwards."""
        for level in self.plan.levels:
            self._forward(level)
        for level in reversed(self.plan.levels):
            self._backward(level)

    def _forward(self, level: Level) -> None:
        """π of the level's nodes from their incoming messages, then their π messages."""
        for group in level.groups:
            if group.in_edges.shape[1]:
                self.pi[group.nodes] = group_pi(group, self.pi_msg[group.in_edges])
        if not level.out_edges.size:
            return
        self._send_pi(level.out_edges, parts(self.lambda_msg[level.out_edges]))

    def _backward(self, level: Level) -> None:
        """Λ of the level's nodes from their children's messages, then their λ messages."""
        nodes = level.nodes
        if level.out_edges.size:
            fanout = self.plan.edge_fanout[level.out_edges][:, None]
            terms = self.base[nodes]
            own = parts(self.lambda_msg[level.out_edges], fanout)
            terms[level.senders] += np.add.reduceat(own, level.starts, axis=0)
            self.terms[nodes] = terms
        self.log_lambda[nodes] = self._lambda(nodes)
        self.pairs[:, nodes] = pairs(self.log_lambda[nodes])
        for group in level.groups:
            if group.in_edges.shape[1]:
                self._lambda_messages(group)

    def _lambda_messages(self, group: Group) -> None:
        """λ messages from the nodes of ``group`` to all their parents."""
        nodes = group.nodes
        self.lambda_msg[group.in_edges] = group_lambda(
            group, self.log_lambda[nodes], self.pairs[:, nodes], self.pi_msg[group.in_edges]
        )

    def _lambda(self, nodes: np.ndarray) -> np.ndarray:
        """log Λ of ``nodes``: ±inf when observed, otherwise the product of its terms."""
        return np.where(self.free[nodes], assemble(self.terms[nodes]), self.clamped[nodes])
