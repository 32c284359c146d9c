"""``infer``: one call for any engine, with an automatic choice between exact and L2U."""

from __future__ import annotations

from collections.abc import Iterable

from credal.inference.elimination import Elimination
from credal.inference.errors import InferenceError
from credal.inference.exact import MAX_NODES, free_rows
from credal.inference.l2u import L2U
from credal.network import CredalNetwork, Evidence, Result

AUTO_EXACT_CELLS = 2**20
"""``engine="auto"`` runs the exact engine when the network is not lifted and 2^(nodes + free
parameters) ≤ 2^20, i.e. at most about a million (vertex, state) cells: tens of
milliseconds. Free parameters are CPT rows with l < h and soft-evidence intervals a < b."""


def infer(
    network: CredalNetwork,
    evidence: Evidence | None = None,
    engine: str = "auto",
    time_limit: float | None = None,
    nodes: Iterable[int] | None = None,
) -> Result:
    """Bounds of P(X=1 | evidence) per node; ``Result.engine`` says which engine answered.

    ``exact`` is credal variable elimination (``Elimination``), which scales with the
    network's structure rather than its size; it raises ``OutOfTime`` once ``time_limit``
    CPU seconds pass, and bounds only ``nodes`` when given (the others are NaN); L2U
    bounds every node at once. Vertex enumeration (``Exact``) is the oracle of the tests.
    """
    if engine == "auto":
        engine = "exact" if exact_is_cheap(network, evidence) else "l2u"
    if engine == "exact":
        return Elimination(network, time_limit=time_limit).query(evidence, nodes)
    if engine == "l2u":
        return L2U(network).query(evidence)
    raise InferenceError(f"unknown inference engine {engine!r}: use 'l2u', 'exact' or 'auto'")


def exact_is_cheap(network: CredalNetwork, evidence: Evidence | None = None) -> bool:
    """Whether the network is within the ``AUTO_EXACT_CELLS`` budget, a size at which
    every exact method answers in milliseconds."""
    if network.is_lifted or len(network) > MAX_NODES:
        return False
    resolved = (evidence or Evidence()).resolved(network)
    free = free_rows(network) + sum(1 for a, b in resolved.soft.values() if a < b)
    return 1 << (len(network) + free) <= AUTO_EXACT_CELLS
