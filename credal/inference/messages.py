"""The two messages of a node group, dispatched on its kernel (CPT or gate closed form)."""

from __future__ import annotations

from credal.inference.cpt_kernel import lambda_bounds, pi_bounds
from credal.inference.gate_kernel import gate_lambda_bounds, gate_pi_bounds
from credal.inference.plan import Group
from credal.network import FloatArray, Kind


def group_pi(group: Group, incoming: FloatArray) -> FloatArray:
    """(G, 2) bounds of π for the group, from the (G, k, 2) bounds of its incoming π."""
    if group.kind is Kind.CPT:
        assert group.rows is not None, "every CPT group has its rows"
        return pi_bounds(group.rows, incoming)
    return gate_pi_bounds(group.kind is Kind.OR, group.multiplicity, incoming)


def group_lambda(
    group: Group, log_lambda: FloatArray, pairs: FloatArray, incoming: FloatArray
) -> FloatArray:
    """(G, k, 2) log bounds of the λ messages to every parent slot.

    ``log_lambda`` is (G, 2): log Λ⁻, log Λ⁺ of each node, and ``pairs`` (2, G, 2) the
    same as ``likelihood.pairs``; ``incoming`` the (G, k, 2) bounds of its incoming π.
    """
    lam1, lam0 = pairs
    if group.kind is Kind.CPT:
        assert group.slot_rows is not None, "a CPT group with parents has its slot rows"
        return lambda_bounds(group.slot_rows, lam1, lam0, incoming)
    kind_or = group.kind is Kind.OR
    return gate_lambda_bounds(kind_or, group.multiplicity, group.others, lam1, lam0, incoming)
