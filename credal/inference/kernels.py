"""The L2U message passing, compiled: a sweep is node-by-node loops over flat arrays.

The equations are those of DESIGN.md section 3, node by node in index order (a
topological order): a forward pass computes each node's π from its incoming π messages
and sends its own, a backward pass in reverse order computes each node's Λ from its
children's λ messages and sends λ messages to its parents. Every update reads the newest
messages (Gauss-Seidel), so one forward pass is the prior and one sweep is exact on a
polytree's π side. The arrays are ``plan.Plan``'s; this module only computes.

Messages and their extremes:
- CPT nodes (NOT nodes too, as the one-parent CPT with exact rows 1 and 0): both
  messages are multilinear (λ: linear-fractional) in every row, parent π and Λ, so they
  are extreme at vertices of that box. A product transform evaluates a multilinear
  polynomial Σ_u t(u) Π_i π_i(u_i) at all 2^k vertices of the π box in O(k 2^k):
  parent by parent, the value axis u_i = 0/1 becomes the endpoint axis π_i⁻/π_i⁺.
  For λ to parent i, a = P(X=1 | U_i=1, others) and b = P(X=1 | U_i=0, others) read
  disjoint rows, so (a at l, b at h) and (a at h, b at l) are both feasible: min and max
  over both pairs, both Λ endpoints and all vertices of the others are exact.
- AND / OR gates: closed forms in O(k) per gate. A gate reads m_i iid copies of parent i
  (lifting): OR = 1 - Π (1-π_i)^m_i, AND = Π π_i^m_i, as sums of logs. The λ message to
  one copy needs the product over every other copy: exclusive prefix and suffix sums of
  the log terms give it without a division, so π = 0 or 1 (log -inf) is safe.
- Λ is a likelihood ratio kept as log Λ; a node's Λ is a sum of its children's log
  messages (each weighted by the edge's fanout) and its soft evidence, with +inf and
  -inf terms counted apart (``_Terms``), so the π message to one child can take that
  child's term back out exactly (∞ - ∞ never happens). A ratio enters a formula as the
  pair λ1 = Λ/(1+Λ), λ0 = 1/(1+Λ), so no formula multiplies 0 by ∞.

0/0 (a NaN) means the evidence has probability zero under some extreme point: it
propagates to the change and the beliefs, and the engine reports it.
"""

from __future__ import annotations

import math

import numpy as np

from credal.inference.jit import compiled, inlined
from credal.inference.plan import CPT, FREE, OR


@inlined
def _worse(change, candidate):
    """The larger of two changes; NaN wins (it marks impossible evidence)."""
    if candidate > change or candidate != candidate:
        return candidate
    return change


@inlined
def _transform(values, size, lows, highs, count):
    """Multilinear polynomials to their values at every vertex, in place.

    ``values[:size]`` holds coefficients over the configurations of ``count`` parents
    (size = 2^count, parent 0 most significant); afterwards entry v holds the polynomial
    at the vertex whose bit i picks parent i's ``lows[i]`` (0) or ``highs[i]`` (1).
    """
    for i in range(count):
        rest = size >> (i + 1)
        low = lows[i]
        high = highs[i]
        for block in range(0, size, 2 * rest):
            for r in range(block, block + rest):
                off = values[r]
                on = values[r + rest]
                values[r] = off * (1.0 - low) + on * low
                values[r + rest] = off * (1.0 - high) + on * high


@inlined
def _cpt_pi(node, in_start, row_start, lower, upper, incoming, out, scratch, lows, highs):
    """π bounds of a CPT node: every row at its lower (upper) end, extreme over the box."""
    first = in_start[node]
    count = in_start[node + 1] - first
    size = 1 << count
    row = row_start[node]
    for i in range(count):
        lows[i] = incoming[first + i, 0]
        highs[i] = incoming[first + i, 1]
    for end in range(2):
        rows = lower if end == 0 else upper
        for r in range(size):
            scratch[r] = rows[row + r]
        _transform(scratch, size, lows, highs, count)
        best = scratch[0]
        for r in range(1, size):
            value = scratch[r]
            if value != value:
                best = value
                break
            if (value < best) if end == 0 else (value > best):
                best = value
        out[node, end] = min(max(best, 0.0), 1.0) if best == best else best


@inlined
def _gate_pi(node, kernel, in_start, multiplicity, incoming, out):
    """π bounds of an AND / OR gate from the closed forms (each bound from its own end)."""
    for end in range(2):
        total = 0.0
        for edge in range(in_start[node], in_start[node + 1]):
            p = incoming[edge, end]
            total += multiplicity[edge] * (math.log1p(-p) if kernel == OR else math.log(p))
        out[node, end] = -math.expm1(total) if kernel == OR else math.exp(total)


@inlined
def _node_pi(node, kernel, in_start, multiplicity, row_start, lower, upper, incoming, out,
             scratch, lows, highs):
    if kernel == CPT:
        _cpt_pi(node, in_start, row_start, lower, upper, incoming, out, scratch, lows, highs)
    else:
        _gate_pi(node, kernel, in_start, multiplicity, incoming, out)


@inlined
def _log_extremes(low, high, seen_nan):
    """log of the smallest and largest ratio seen; NaN for both when a 0/0 was seen."""
    if seen_nan:
        return math.nan, math.nan
    return math.log(low), math.log(high)


@inlined
def _ratio(numerator, denominator):
    """numerator / denominator of two non-negative quantities (tiny negative rounding of
    either is 0): x/0 is ∞, 0/x is 0, 0/0 NaN."""
    if numerator < 0.0:
        numerator = 0.0
    if denominator < 0.0:
        denominator = 0.0
    return numerator / denominator


@inlined
def _cpt_lambda(node, in_start, row_start, lower, upper, pi_msg, lam1, lam0, lam_msg,
                a_low, a_high, b_low, b_high, lows, highs):
    """Log λ bounds from a CPT node to each parent slot; returns the largest change."""
    first = in_start[node]
    count = in_start[node + 1] - first
    others = count - 1
    half = 1 << others
    row = row_start[node]
    change = 0.0
    for slot in range(count):
        j = 0
        for i in range(count):
            if i != slot:
                lows[j] = pi_msg[first + i, 0]
                highs[j] = pi_msg[first + i, 1]
                j += 1
        shift = others - slot  # the bit of the slot's parent in a row index
        below = (1 << shift) - 1
        for q in range(half):
            base = ((q >> shift) << (shift + 1)) | (q & below)
            on = row + (base | (1 << shift))
            off = row + base
            a_low[q] = lower[on]
            a_high[q] = upper[on]
            b_low[q] = lower[off]
            b_high[q] = upper[off]
        _transform(a_low, half, lows, highs, others)
        _transform(a_high, half, lows, highs, others)
        _transform(b_low, half, lows, highs, others)
        _transform(b_high, half, lows, highs, others)
        smallest = math.inf
        largest = -math.inf
        seen_nan = False
        for end in range(2):
            one = lam1[end]
            zero = lam0[end]
            slope = one - zero
            for q in range(half):
                for a, b in ((a_low[q], b_high[q]), (a_high[q], b_low[q])):
                    ratio = _ratio(zero + slope * a, zero + slope * b)
                    if ratio != ratio:
                        seen_nan = True
                    smallest = min(smallest, ratio)
                    largest = max(largest, ratio)
        low, high = _log_extremes(smallest, largest, seen_nan)
        change = _write_lambda(lam_msg, first + slot, low, high, change)
    return change


@inlined
def _gate_lambda(node, kernel, in_start, multiplicity, pi_msg, lam1, lam0, lam_msg,
                 terms, suffix):
    """Log λ bounds from an AND / OR gate to one copy of each parent; the largest change.

    For slot i, ``rest`` is the log of the other copies' product, Σ_{j≠i} m_j t_j +
    (m_i - 1) t_i, from exclusive prefix and suffix sums; then OR sends
    λ1 / (λ1 q + λ0 (1-q)) with 1-q = exp(rest), AND (λ1 r + λ0 (1-r)) / λ0 with
    r = exp(rest). Both are monotone in Λ and in rest, so four corners bound them.
    """
    first = in_start[node]
    count = in_start[node + 1] - first
    for end in range(2):
        suffix[count, end] = 0.0
    for i in range(count - 1, -1, -1):
        for end in range(2):
            p = pi_msg[first + i, end]
            t = math.log1p(-p) if kernel == OR else math.log(p)
            terms[i, end] = t
            suffix[i, end] = suffix[i + 1, end] + multiplicity[first + i] * t
    change = 0.0
    prefix_low = 0.0
    prefix_high = 0.0
    for i in range(count):
        extra = multiplicity[first + i] - 1.0
        smallest = math.inf
        largest = -math.inf
        seen_nan = False
        for end in range(2):
            prefix = prefix_low if end == 0 else prefix_high
            rest = prefix + suffix[i + 1, end]
            if extra > 0.0:
                rest += extra * terms[i, end]
            keep = math.exp(rest)
            flip = math.expm1(rest)
            for lam in range(2):
                one = lam1[lam]
                zero = lam0[lam]
                if kernel == OR:
                    ratio = _ratio(one, -one * flip + zero * keep)
                else:
                    ratio = _ratio(one * keep - zero * flip, zero)
                if ratio != ratio:
                    seen_nan = True
                smallest = min(smallest, ratio)
                largest = max(largest, ratio)
        low, high = _log_extremes(smallest, largest, seen_nan)
        change = _write_lambda(lam_msg, first + i, low, high, change)
        prefix_low += multiplicity[first + i] * terms[i, 0]
        prefix_high += multiplicity[first + i] * terms[i, 1]
    return change


@inlined
def _share(log_ratio):
    """Λ/(1+Λ) of a log ratio: Λ as a number in [0, 1], so that 0 and ∞ compare."""
    return 1.0 / (1.0 + math.exp(-log_ratio))


@inlined
def _write_lambda(lam_msg, edge, low, high, change):
    """Store a λ message; the change is measured on Λ/(1+Λ)."""
    change = _worse(change, abs(_share(low) - _share(lam_msg[edge, 0])))
    change = _worse(change, abs(_share(high) - _share(lam_msg[edge, 1])))
    lam_msg[edge, 0] = low
    lam_msg[edge, 1] = high
    return change


@inlined
def _assemble(finite, positive, negative):
    """log Λ from its finite part and its counts of +inf and -inf terms (both: NaN)."""
    value = finite
    if positive > 0.0:
        value += math.inf
    if negative > 0.0:
        value -= math.inf
    return value


@inlined
def _belief(pi, log_lambda):
    """P(X=1 | e) = π / (π + (1-π)/Λ): increasing in π and Λ; Λ = ∞ gives 1, Λ = 0 gives
    0, and 0/0 (π rules the value out as well) NaN."""
    return pi / (pi + (1.0 - pi) * math.exp(-log_lambda))


@inlined
def _split(value):
    """A log term as (finite part, +inf count, -inf count); NaN stays in the finite part."""
    if value == math.inf:
        return 0.0, 1.0, 0.0
    if value == -math.inf:
        return 0.0, 0.0, 1.0
    return value, 0.0, 0.0


@inlined
def _send_pi(node, observed, out_start, out_edges, pi, terms, lam_msg, pi_msg):
    """π messages to every child: the belief without that child's λ (an observed node
    sends its value); returns the largest change."""
    change = 0.0
    for position in range(out_start[node], out_start[node + 1]):
        edge = out_edges[position]
        for end in range(2):
            if observed[node] == FREE:
                finite, positive, negative = _split(lam_msg[edge, end])
                log_lambda = _assemble(
                    terms[node, 0, end] - finite,
                    terms[node, 1, end] - positive,
                    terms[node, 2, end] - negative,
                )
                message = _belief(pi[node, end], log_lambda)
            else:
                message = float(observed[node])
            change = _worse(change, abs(message - pi_msg[edge, end]))
            pi_msg[edge, end] = message
    return change


@inlined
def _gather_lambda(node, observed, out_start, out_edges, fanout, base, terms, lam_msg,
                   log_lambda):
    """Λ of a node from its soft evidence and its children's messages (each counted once
    per fanout); an observed node's log Λ is ±inf."""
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
        if observed[node] == FREE:
            log_lambda[node, end] = _assemble(
                terms[node, 0, end], terms[node, 1, end], terms[node, 2, end]
            )
        else:
            log_lambda[node, end] = math.inf if observed[node] == 1 else -math.inf


@inlined
def _widest(in_start, kernel, which):
    """The largest parent count among nodes whose kernel is (``which`` = CPT) or is not
    (``which`` = -1) a CPT."""
    widest = 0
    for node in range(kernel.size):
        if (kernel[node] == CPT) == (which == CPT):
            widest = max(widest, in_start[node + 1] - in_start[node])
    return widest


@compiled
def prior(kernel, in_start, edge_parent, multiplicity, row_start, lower, upper):
    """(n, 2) bounds of P(X=1) per node: one forward pass, every π message the parent's π."""
    size = kernel.size
    cpt_width = _widest(in_start, kernel, CPT)
    scratch = np.empty(1 << cpt_width)
    lows = np.empty(cpt_width)
    highs = np.empty(cpt_width)
    pi = np.empty((size, 2))
    incoming = np.empty((edge_parent.size, 2))
    for node in range(size):
        for edge in range(in_start[node], in_start[node + 1]):
            incoming[edge, 0] = pi[edge_parent[edge], 0]
            incoming[edge, 1] = pi[edge_parent[edge], 1]
        _node_pi(node, kernel[node], in_start, multiplicity, row_start, lower, upper,
                 incoming, pi, scratch, lows, highs)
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
    size = kernel.size
    edges = edge_parent.size
    cpt_width = _widest(in_start, kernel, CPT)
    gate_width = _widest(in_start, kernel, -1)
    scratch = np.empty(1 << cpt_width)
    half = 1 << max(cpt_width - 1, 0)
    a_low = np.empty(half)
    a_high = np.empty(half)
    b_low = np.empty(half)
    b_high = np.empty(half)
    lows = np.empty(cpt_width)
    highs = np.empty(cpt_width)
    gate_terms = np.empty((gate_width, 2))
    suffix = np.empty((gate_width + 1, 2))
    lam1 = np.empty(2)
    lam0 = np.empty(2)

    base = np.zeros((size, 3, 2))
    for node in range(size):
        for end in range(2):
            base[node, 0, end], base[node, 1, end], base[node, 2, end] = _split(soft[node, end])
    terms = base.copy()
    log_lambda = np.zeros((size, 2))
    pi = np.zeros((size, 2))
    pi_msg = np.zeros((edges, 2))  # every π message starts at 0, every Λ at 1
    lam_msg = np.zeros((edges, 2))
    for node in range(size):
        if in_start[node + 1] == in_start[node]:
            _node_pi(node, kernel[node], in_start, multiplicity, row_start, lower, upper,
                     pi_msg, pi, scratch, lows, highs)
        for end in range(2):
            if observed[node] == FREE:
                log_lambda[node, end] = _assemble(base[node, 0, end], base[node, 1, end],
                                                  base[node, 2, end])
            else:
                log_lambda[node, end] = math.inf if observed[node] == 1 else -math.inf

    sweeps = 0
    change = math.inf
    while sweeps < max_sweeps and not (sweeps >= min_sweeps and change < tolerance):
        change = 0.0
        for node in range(size):
            if in_start[node + 1] > in_start[node]:
                _node_pi(node, kernel[node], in_start, multiplicity, row_start, lower,
                         upper, pi_msg, pi, scratch, lows, highs)
            change = _worse(
                change, _send_pi(node, observed, out_start, out_edges, pi, terms, lam_msg,
                                 pi_msg)
            )
        for node in range(size - 1, -1, -1):
            _gather_lambda(node, observed, out_start, out_edges, fanout, base, terms,
                           lam_msg, log_lambda)
            if in_start[node + 1] == in_start[node]:
                continue
            for end in range(2):
                lam1[end] = 1.0 / (1.0 + math.exp(-log_lambda[node, end]))
                lam0[end] = 1.0 / (1.0 + math.exp(log_lambda[node, end]))
            if kernel[node] == CPT:
                sent = _cpt_lambda(node, in_start, row_start, lower, upper, pi_msg, lam1,
                                   lam0, lam_msg, a_low, a_high, b_low, b_high, lows, highs)
            else:
                sent = _gate_lambda(node, kernel[node], in_start, multiplicity, pi_msg,
                                    lam1, lam0, lam_msg, gate_terms, suffix)
            change = _worse(change, sent)
        sweeps += 1
        if change != change:
            break  # impossible evidence: the beliefs say where

    beliefs = np.empty((size, 2))
    for node in range(size):
        for end in range(2):
            if observed[node] == FREE:
                beliefs[node, end] = _belief(pi[node, end], log_lambda[node, end])
            else:
                beliefs[node, end] = float(observed[node])
    return beliefs, sweeps, change
