"""The L2U message passing, compiled: a sweep is node-by-node loops over flat arrays.

The equations are those of docs/design.md §3, node by node in index order (a
topological order): a forward pass computes each node's π from its incoming π messages
and sends its own, a backward pass in reverse order computes each node's Λ from its
children's λ messages and sends λ messages to its parents. Every update reads the newest
messages (Gauss-Seidel), so one forward pass is the prior and news travels the whole
depth of the network in one sweep. An update whose inputs did not change since it last
ran would write the same messages again, so it is skipped: only a message that changed
makes its endpoints' updates due (``pi_due``, ``forward_due``, ``backward_due``), which
leaves every sweep's result exactly as it was and saves the work where the evidence has
settled. The arrays are ``plan.Plan``'s.

Messages and their extremes:
- CPT nodes (NOT nodes too, as the one-parent CPT with exact rows 1 and 0): both
  messages are multilinear (λ: linear-fractional) in every row, parent π and Λ, so they
  are extreme at vertices of that box. A product transform evaluates a multilinear
  polynomial Σ_u t(u) Π_i π_i(u_i) at all 2^k vertices of the π box in O(k 2^k)
  (``_transform``). For λ to parent i, a = P(X=1 | U_i=1, others) and
  b = P(X=1 | U_i=0, others) read disjoint rows, so (a at l, b at h) and (a at h, b at l)
  are both feasible: min and max over both pairs, both Λ endpoints and all vertices of
  the others are exact.
- AND / OR gates: closed forms in O(k) per gate. A gate reads m_i iid copies of parent i
  (lifting): OR = 1 - Π (1-π_i)^m_i, AND = Π π_i^m_i, as sums of logs. The λ message to
  one copy needs the product over every other copy: exclusive prefix and suffix sums of
  the log terms give it without a division, so π = 0 or 1 (log -inf) is safe.
- Λ is a likelihood ratio kept as log Λ; a node's Λ is a sum of its children's log
  messages (each weighted by the edge's fanout) and its soft evidence, with +inf and
  -inf terms counted apart (``terms``: finite part, +inf count, -inf count per bound),
  so the π message to one child can take that child's term back out exactly (∞ - ∞ never
  happens). A ratio enters a formula as the pair λ1 = Λ/(1+Λ), λ0 = 1/(1+Λ), so no
  formula multiplies 0 by ∞.

0/0 (a NaN) means the evidence has probability zero under some extreme point: it
propagates to the change and the beliefs, and the engine reports it.

Why the passes are long functions: numba counts the references of every array handed to
a compiled call, with an atomic instruction each way, and in these loops that costs more
than the arithmetic (tens of nanoseconds per array per call). So arrays cross a call only
once per pass (and one scratch array once per vertex transform); per-node work is
written out inside the pass, and the small functions take and return numbers only.
"""

from __future__ import annotations

import math

import numpy as np

from credal.inference.jit import compiled
from credal.inference.plan import CPT, FREE, OR

LOWS = 4
HIGHS = 5
"""Rows of the scratch array ``work`` that hold the parents' lower and upper π for
``_transform``; rows 0-3 hold the polynomials."""


@compiled
def _worse(change, candidate):
    """The larger of two changes; NaN wins (it marks impossible evidence)."""
    if candidate > change or candidate != candidate:
        return candidate
    return change


@compiled
def _lowest(smallest, value):
    """Running minimum; a NaN stays NaN for good."""
    if value != value or smallest != smallest:
        return math.nan
    return min(smallest, value)


@compiled
def _highest(largest, value):
    """Running maximum; a NaN stays NaN for good."""
    if value != value or largest != largest:
        return math.nan
    return max(largest, value)


@compiled
def _ratio(numerator, denominator):
    """numerator / denominator of two non-negative quantities (tiny negative rounding of
    either is 0): x/0 is ∞, 0/x is 0, 0/0 NaN."""
    if numerator < 0.0:
        numerator = 0.0
    if denominator < 0.0:
        denominator = 0.0
    return numerator / denominator


@compiled
def _share(log_ratio):
    """Λ/(1+Λ) of a log ratio: Λ as a number in [0, 1], so that 0 and ∞ compare."""
    return 1.0 / (1.0 + math.exp(-log_ratio))


@compiled
def _pair(log_ratio):
    """(λ1, λ0) = (Λ/(1+Λ), 1/(1+Λ)) from one exp that cannot overflow."""
    if log_ratio < 0.0:
        ratio = math.exp(log_ratio)
        return ratio / (1.0 + ratio), 1.0 / (1.0 + ratio)
    inverse = math.exp(-log_ratio)
    return 1.0 / (1.0 + inverse), inverse / (1.0 + inverse)


@compiled
def _assemble(finite, positive, negative):
    """log Λ from its finite part and its counts of +inf and -inf terms (both: NaN)."""
    value = finite
    if positive > 0.0:
        value += math.inf
    if negative > 0.0:
        value -= math.inf
    return value


@compiled
def _split(value):
    """A log term as (finite part, +inf count, -inf count); NaN stays in the finite part."""
    if value == math.inf:
        return 0.0, 1.0, 0.0
    if value == -math.inf:
        return 0.0, 0.0, 1.0
    return value, 0.0, 0.0


@compiled
def _belief(pi, log_lambda):
    """P(X=1 | e) = π / (π + (1-π)/Λ): increasing in π and Λ; Λ = 1 gives π itself,
    Λ = ∞ gives 1, Λ = 0 gives 0, and 0/0 (π rules the value out as well) NaN."""
    if log_lambda == 0.0:
        return pi
    return pi / (pi + (1.0 - pi) * math.exp(-log_lambda))


@compiled
def _transform(work, rows, size, count):
    """Multilinear polynomials to their values at every vertex, in place.

    ``work[:rows, :size]`` holds coefficients over the configurations of ``count``
    parents (size = 2^count, parent 0 most significant); afterwards entry v holds the
    polynomial at the vertex whose bit i picks parent i's ``work[LOWS, i]`` (0) or
    ``work[HIGHS, i]`` (1). Parent by parent, its value axis u_i = 0/1 becomes its
    endpoint axis π_i⁻/π_i⁺.
    """
    for i in range(count):
        rest = size >> (i + 1)
        low = work[LOWS, i]
        high = work[HIGHS, i]
        for block in range(0, size, 2 * rest):
            for r in range(block, block + rest):
                for row in range(rows):
                    off = work[row, r]
                    on = work[row, r + rest]
                    work[row, r] = off * (1.0 - low) + on * low
                    work[row, r + rest] = off * (1.0 - high) + on * high


@compiled
def _forward_pass(kernel, in_start, edge_child, multiplicity, out_start,
                  out_edges, row_start, lower, upper, observed, terms, pi, pi_msg, lam_msg,
                  pi_due, forward_due, backward_due, work):
    """Every due node in topological order: its π (when an incoming π message changed),
    then its π messages, the belief without the child's own λ (an observed node sends
    its value). Returns the largest change of a π message."""
    change = 0.0
    for node in range(kernel.size):
        if not forward_due[node]:
            continue
        forward_due[node] = False
        first = in_start[node]
        count = in_start[node + 1] - first
        if pi_due[node]:
            pi_due[node] = False
            if kernel[node] == CPT:  # every row at its lower (upper) end, extreme over the box
                size = 1 << count
                row = row_start[node]
                for i in range(count):
                    work[LOWS, i] = pi_msg[first + i, 0]
                    work[HIGHS, i] = pi_msg[first + i, 1]
                for r in range(size):
                    work[0, r] = lower[row + r]
                    work[1, r] = upper[row + r]
                _transform(work, 2, size, count)
                low = math.inf
                high = -math.inf
                for r in range(size):
                    low = _lowest(low, work[0, r])
                    high = _highest(high, work[1, r])
                pi[node, 0] = min(max(low, 0.0), 1.0) if low == low else low
                pi[node, 1] = min(max(high, 0.0), 1.0) if high == high else high
            else:  # the closed forms, each bound from its own ends
                kind_or = kernel[node] == OR
                for end in range(2):
                    total = 0.0
                    for edge in range(first, first + count):
                        p = pi_msg[edge, end]
                        term = math.log1p(-p) if kind_or else math.log(p)
                        total += multiplicity[edge] * term
                    pi[node, end] = -math.expm1(total) if kind_or else math.exp(total)
        value = observed[node]
        for position in range(out_start[node], out_start[node + 1]):
            edge = out_edges[position]
            moved = False
            for end in range(2):
                if value == FREE:
                    finite, positive, negative = _split(lam_msg[edge, end])
                    log_lambda = _assemble(
                        terms[node, 0, end] - finite,
                        terms[node, 1, end] - positive,
                        terms[node, 2, end] - negative,
                    )
                    message = _belief(pi[node, end], log_lambda)
                else:
                    message = float(value)
                if message != pi_msg[edge, end]:
                    moved = True
                    change = _worse(change, abs(message - pi_msg[edge, end]))
                    pi_msg[edge, end] = message
            if moved:
                child = edge_child[edge]
                pi_due[child] = True
                forward_due[child] = True
                backward_due[child] = True
    return change


@compiled
def _backward_pass(kernel, in_start, edge_parent, multiplicity, fanout, out_start,
                   out_edges, row_start, lower, upper, observed, base, terms, log_lambda,
                   pi_msg, lam_msg, lam_share, forward_due, backward_due, work, gate_work):
    """Every due node in reverse topological order: its Λ from its soft evidence and its
    children's λ messages (each counted once per fanout; ±inf when observed), then its λ
    messages to every parent. Returns the largest change of a λ message (as Λ/(1+Λ))."""
    change = 0.0
    for node in range(kernel.size - 1, -1, -1):
        if not backward_due[node]:
            continue
        backward_due[node] = False
        value = observed[node]
        for end in range(2):
            finite = 0.0
            positive = 0.0
            negative = 0.0
            for position in range(out_start[node], out_start[node + 1]):
                edge = out_edges[position]
                f, p, n = _split(lam_msg[edge, end])
                finite += fanout[edge] * f
                positive += fanout[edge] * p
                negative += fanout[edge] * n
            terms[node, 0, end] = base[node, 0, end] + finite
            terms[node, 1, end] = base[node, 1, end] + positive
            terms[node, 2, end] = base[node, 2, end] + negative
            if value == FREE:
                log_lambda[node, end] = _assemble(
                    terms[node, 0, end], terms[node, 1, end], terms[node, 2, end]
                )
            else:
                log_lambda[node, end] = math.inf if value == 1 else -math.inf
        first = in_start[node]
        count = in_start[node + 1] - first
        if count == 0:
            continue
        one_low, zero_low = _pair(log_lambda[node, 0])
        one_high, zero_high = _pair(log_lambda[node, 1])
        kind_or = kernel[node] == OR
        if kernel[node] != CPT:  # log terms of every parent and their suffix sums
            for end in range(2):
                gate_work[count, 2 + end] = 0.0
            for i in range(count - 1, -1, -1):
                for end in range(2):
                    p = pi_msg[first + i, end]
                    term = math.log1p(-p) if kind_or else math.log(p)
                    gate_work[i, end] = term
                    weighted = multiplicity[first + i] * term
                    gate_work[i, 2 + end] = gate_work[i + 1, 2 + end] + weighted
        prefix_low = 0.0
        prefix_high = 0.0
        for slot in range(count):
            smallest = math.inf
            largest = -math.inf
            if kernel[node] == CPT:
                # a and b at every vertex of the other parents, at both row ends
                others = count - 1
                half = 1 << others
                j = 0
                for i in range(count):
                    if i != slot:
                        work[LOWS, j] = pi_msg[first + i, 0]
                        work[HIGHS, j] = pi_msg[first + i, 1]
                        j += 1
                shift = others - slot  # the bit of the slot's parent in a row index
                below = (1 << shift) - 1
                row = row_start[node]
                for q in range(half):
                    rest = ((q >> shift) << (shift + 1)) | (q & below)
                    on = row + (rest | (1 << shift))
                    off = row + rest
                    work[0, q] = lower[on]  # a at l
                    work[1, q] = upper[on]  # a at h
                    work[2, q] = lower[off]  # b at l
                    work[3, q] = upper[off]  # b at h
                _transform(work, 4, half, others)
                for end in range(2):
                    one = one_low if end == 0 else one_high
                    zero = zero_low if end == 0 else zero_high
                    slope = one - zero
                    for q in range(half):
                        ratio = _ratio(zero + slope * work[0, q], zero + slope * work[3, q])
                        smallest = _lowest(smallest, ratio)
                        largest = _highest(largest, ratio)
                        ratio = _ratio(zero + slope * work[1, q], zero + slope * work[2, q])
                        smallest = _lowest(smallest, ratio)
                        largest = _highest(largest, ratio)
            else:
                # the other copies' log product Σ_{j≠i} m_j t_j + (m_i - 1) t_i; OR sends
                # λ1 / (λ1 q + λ0 (1-q)) with 1-q = exp(rest), AND (λ1 r + λ0 (1-r)) / λ0
                # with r = exp(rest); monotone in Λ and in rest: four corners bound them
                weight = multiplicity[first + slot]
                for end in range(2):
                    rest = (prefix_low if end == 0 else prefix_high) + gate_work[slot + 1, 2 + end]
                    if weight > 1.0:
                        rest += (weight - 1.0) * gate_work[slot, end]
                    keep = math.exp(rest)
                    flip = math.expm1(rest)
                    for lam in range(2):
                        one = one_low if lam == 0 else one_high
                        zero = zero_low if lam == 0 else zero_high
                        if kind_or:
                            ratio = _ratio(one, -one * flip + zero * keep)
                        else:
                            ratio = _ratio(one * keep - zero * flip, zero)
                        smallest = _lowest(smallest, ratio)
                        largest = _highest(largest, ratio)
                prefix_low += weight * gate_work[slot, 0]
                prefix_high += weight * gate_work[slot, 1]
            edge = first + slot
            low = math.log(smallest)
            high = math.log(largest)
            if low == lam_msg[edge, 0] and high == lam_msg[edge, 1]:
                continue
            for end in range(2):
                message = low if end == 0 else high
                share = _share(message)
                change = _worse(change, abs(share - lam_share[edge, end]))
                lam_share[edge, end] = share
                lam_msg[edge, end] = message
            parent = edge_parent[edge]
            forward_due[parent] = True
            backward_due[parent] = True
    return change


@compiled
def _widest(kernel, in_start, cpt):
    """The largest parent count among CPT nodes (``cpt``) or among gates (not ``cpt``)."""
    widest = 0
    for node in range(kernel.size):
        if (kernel[node] == CPT) == cpt:
            widest = max(widest, in_start[node + 1] - in_start[node])
    return widest


@compiled
def _edge_children(in_start, edges):
    children = np.empty(edges, dtype=np.int64)
    for node in range(in_start.size - 1):
        children[in_start[node]:in_start[node + 1]] = node
    return children


@compiled
def _initial(kernel, in_start, edges, observed, soft):
    """The arrays of one query at the initial messages: every π message 0, every Λ 1
    (times the soft evidence); every update due."""
    size = kernel.size
    work = np.empty((6, max(1 << _widest(kernel, in_start, True), 1)))
    gate_work = np.empty((_widest(kernel, in_start, False) + 1, 4))
    base = np.zeros((size, 3, 2))
    log_lambda = np.zeros((size, 2))
    for node in range(size):
        for end in range(2):
            f, p, n = _split(soft[node, end])
            base[node, 0, end] = f
            base[node, 1, end] = p
            base[node, 2, end] = n
            if observed[node] == FREE:
                log_lambda[node, end] = _assemble(f, p, n)
            else:
                log_lambda[node, end] = math.inf if observed[node] == 1 else -math.inf
    return (
        work, gate_work, _edge_children(in_start, edges), base, base.copy(), log_lambda,
        np.zeros((size, 2)), np.zeros((edges, 2)), np.zeros((edges, 2)),
        np.full((edges, 2), 0.5), np.ones(size, dtype=np.bool_),
        np.ones(size, dtype=np.bool_), np.ones(size, dtype=np.bool_),
    )


@compiled
def prior(kernel, in_start, edge_parent, multiplicity, fanout, out_start, out_edges,
          row_start, lower, upper):
    """(n, 2) bounds of P(X=1) per node: one forward pass, every π message the parent's π
    (Λ is 1 everywhere)."""
    observed = np.full(kernel.size, FREE, dtype=np.int8)
    (work, _, edge_child, _, terms, _, pi, pi_msg, lam_msg, _, pi_due, forward_due,
     backward_due) = _initial(kernel, in_start, edge_parent.size, observed,
                              np.zeros((kernel.size, 2)))
    _forward_pass(kernel, in_start, edge_child, multiplicity, out_start, out_edges, row_start,
                  lower, upper, observed, terms, pi, pi_msg, lam_msg, pi_due, forward_due,
                  backward_due, work)
    return pi


@compiled
def propagate(kernel, in_start, edge_parent, multiplicity, fanout, out_start, out_edges,
              row_start, lower, upper, observed, soft, tolerance, max_sweeps, min_sweeps):
    """Sweeps until the largest message change is below ``tolerance`` (after at least
    ``min_sweeps``) or ``max_sweeps`` ran; returns ((n, 2) beliefs, sweeps, change).

    ``observed`` holds each node's value or FREE; ``soft`` (n, 2) the log bounds of its
    soft-evidence likelihood ratio (0 where there is none). The change of a sweep is the
    largest change of any π message or of any λ message as Λ/(1+Λ).
    """
    (work, gate_work, edge_child, base, terms, log_lambda, pi, pi_msg, lam_msg, lam_share,
     pi_due, forward_due, backward_due) = _initial(kernel, in_start, edge_parent.size,
                                                   observed, soft)
    sweeps = 0
    change = math.inf
    while sweeps < max_sweeps and not (sweeps >= min_sweeps and change < tolerance):
        change = _forward_pass(
            kernel, in_start, edge_child, multiplicity, out_start, out_edges, row_start,
            lower, upper, observed, terms, pi, pi_msg, lam_msg, pi_due, forward_due,
            backward_due, work,
        )
        backward = _backward_pass(
            kernel, in_start, edge_parent, multiplicity, fanout, out_start, out_edges,
            row_start, lower, upper, observed, base, terms, log_lambda, pi_msg, lam_msg,
            lam_share, forward_due, backward_due, work, gate_work,
        )
        change = _worse(change, backward)
        sweeps += 1
        if change != change:
            break  # impossible evidence: the beliefs say where

    beliefs = np.empty((kernel.size, 2))
    for node in range(kernel.size):
        for end in range(2):
            if observed[node] == FREE:
                beliefs[node, end] = _belief(pi[node, end], log_lambda[node, end])
            else:
                beliefs[node, end] = float(observed[node])
    return beliefs, sweeps, change
