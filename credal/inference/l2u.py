"""L2U: loopy 2U, interval message passing on binary credal networks.

Messages follow docs/design.md §3: π messages bound P(X=1 | evidence above), λ messages
are log likelihood-ratio intervals. Without evidence every Λ is 1 and a single forward
pass in topological order is the fixed point.

With evidence, sweeps repeat until the largest change of any edge message in one sweep
(π, and λ as Λ/(1+Λ) so that 0 and ∞ compare) is below the tolerance, or ``max_sweeps``
is reached (and at least two sweeps ran); the result says whether it converged. A sweep
is a forward pass over the nodes in topological order (π, and π messages to the
children) and a backward pass in reverse order (Λ, and λ messages to the parents), each
update reading the newest messages, so news travels the whole depth of the network in
one sweep and the UAI benchmarks settle in 3 to 40 sweeps. Where a loopy network has several
fixed points (deterministic rows), which one is reached can depend on the schedule;
``tests/credal/data/l2u_fixed_points.json`` holds the engine to the fixed points that an
independent, vectorised implementation of these equations reached.

The sweeps run compiled (``kernels``, numba): the loops over nodes and parent vertices
are machine code: a query with evidence costs 0.05 to 10 ms on the UAI benchmarks.
The kernels are imported on first use: numba itself takes a few tenths of a second to
import, which commands that never infer should not pay.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from credal.inference.errors import ImpossibleEvidenceError, InferenceError
from credal.inference.plan import FREE, Plan, compile_plan, edge_counts, same_structure
from credal.network import CredalNetwork, Evidence, Result

if TYPE_CHECKING:
    from types import ModuleType

MIN_SWEEPS = 2
"""Sweeps before a small change may stop the loop: the first one is measured against the
initial messages (π 0, Λ 1), which are no estimate of anything."""


def _kernels() -> ModuleType:
    """The compiled kernels (numba imported, machine code loaded from cache, on first use)."""
    from credal.inference import kernels

    return kernels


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
        self._plan: Plan = compile_plan(network)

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
        plan = self._plan
        if not resolved.hard and not resolved.soft:
            pi = _kernels().prior(*plan.arrays)
            return Result(self.network, pi[:, 0], pi[:, 1], self.name, True, 1, 0.0)
        observed = np.full(plan.size, FREE, dtype=np.int8)
        observed[list(resolved.hard)] = list(resolved.hard.values())
        soft = np.zeros((plan.size, 2))
        if resolved.soft:
            with np.errstate(divide="ignore"):  # a ratio bound of 0 is log 0 = -inf
                soft[list(resolved.soft)] = np.log(list(resolved.soft.values()))
        bounds, sweeps, change = _kernels().propagate(
            *plan.arrays, observed, soft, float(self.tolerance), int(self.max_sweeps), MIN_SWEEPS
        )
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
