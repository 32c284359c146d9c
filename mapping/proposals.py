"""Which older nodes a particle tries to close a loop with (docs/design.md section 6, step 1).

Spatial: ``S_j ∝ E[1 / (1 + γ d²)]``, d the distance between node j and the new node,
the expectation over the Gaussian of their relative position (``expected_spatial_kernel``).

Semantic: the same kernel reweighted by how well the new stop's label likelihood fits j's
region, ``T_j ∝ E[1 / (1 + γ d²)] · ρ_j`` with ρ_j = ``semantic_ratio``: the predictive
of the stop's likelihood a (relative to the empty sighting, ``mapping.label_prior``)
under the region's label distribution against its predictive under the map's label
frequencies f, ``Σ_k a_k m_jk / Σ_k a_k f_k``; a stop that saw nothing has a uniform a
and ratio 1 everywhere. It is the likelihood ratio the
filter weighs a closure with (``mapping.filter``), so T is proportional to the filter's own
posterior of "node n is the place of j" given the poses and the labels: agreeing on a frequent label
(two hallway stops) says little, agreeing on a rare one (two offices) much; a region of
another kind is tried less. The similarity is the one the closure is judged by, not a
second, unrelated score.

The semantic part comes beside the spatial one, never in its place: a particle draws
its ``proposals`` from S exactly as the spatial-only filter does, then up to
``semantic_proposals`` more from T at places none of its spatial draws is at
(``semantic_extras``; ``mapping.filter`` judges them after the spatial ones, with a
generator of their own). T only covers the candidates whose kernel is at least
``PLAUSIBLE`` of the largest: the labels choose among the places the poses allow, so
a same-label look-alike far along a corridor is not proposed. Misleading labels (a
missed cabinet, a look-alike room) can thus waste an extra validation but never take
the spatially likely closure's draw.

Why not a semantic part of its own: proposing a region by label similarity alone, anywhere
on the map, and a node inside it by the kernel, spends the semantic budget far from the
robot, mostly on small regions (a lone room stop takes a whole region's share), where all
a validator can return is perceptual aliasing. Why not a mixture (1 - β) S + β T: it
takes β of the draws from the spatial proposal, and on long corridors that cost the true
topology the spatial proposals kept (docs/design.md §6.3).

The filter's weights do not use these probabilities: a pair that is not proposed is the
hypothesis "no loop here", whose likelihood ratio is 1, and a proposed pair's closure is
sampled from its exact posterior (``mapping.filter``). The proposal only decides which
pairs are worth a (costly) validation, so it may use any information the particle has.
The price of not correcting for it: a true loop proposed with probability q and
likelihood ratio r gets mass q (r - 1) / (1 + q (r - 1)) that step instead of its
posterior (r - 1) / r, until later measurements confirm it, so how often the proposals
hit true revisits is what decides how fast the filter finds loops.

Cost: the spatial kernel needs every candidate's marginal covariance; the state's
Gaussian keeps them all (``mapping.gaussian``: a new node adds one, a loop closure
updates all in one vectorised rank-3 step). The kernel and the proposal are computed
once per state, not per particle; the semantic ratios read the map's regions, which the
particles share, so they are computed once per step (``SemanticRatios``). Candidates are
not pruned by
distance: when drift has made the poses uncertain the kernel is flat and a far node of a
matching region is what the semantic part should find.
"""

from __future__ import annotations

import numpy as np

from mapping.gaussian import read_only
from mapping.geometry import GAMMA, expected_spatial_kernel, relative_positions
from mapping.particle import MapState
from mapping.regions import Regions
from ontology.errors import InternalError

PLAUSIBLE = 0.5
"""The semantic part proposes only candidates whose spatial kernel is at least this share
of the largest: the labels choose among the places the poses allow, never far ones."""


def spatial_kernel(
    state: MapState, new_node: int, candidates: np.ndarray, standard_normals: np.ndarray,
    gamma: float = GAMMA,
) -> np.ndarray:
    """E[1/(1 + γ d²)] of each candidate, from the particle's pose marginals.

    It depends on the solver state only (the filter's ``standard_normals`` are fixed), so
    it is computed once per state and candidate set (``MapState.derived``).
    """

    def compute() -> np.ndarray:
        poses = state.poses()
        covariances = state.marginal_covariances(new_node + 1)
        offsets, relative = relative_positions(
            poses[candidates], covariances[candidates], poses[new_node], covariances[new_node],
        )
        kernel = expected_spatial_kernel(offsets, relative, standard_normals, gamma)
        kernel.flags.writeable = False  # shared by the particles in this state
        return kernel

    key = ("spatial", new_node, candidates.tobytes(), standard_normals.tobytes(), gamma)
    return state.derived(key, compute)


class SemanticRatios:
    """``semantic_ratio`` of a new stop's likelihood for every older node's region, from
    the map's regions as they are during the step (shared by every particle)."""

    def __init__(self, regions: Regions, likelihood: np.ndarray) -> None:
        self.likelihood = likelihood
        ids = regions.ids
        if not ids:
            self.of_node = np.zeros(0)
            return
        table = np.array([regions.label_distribution(r) for r in ids])
        sizes = np.array([len(regions.nodes(r)) for r in ids], dtype=float)
        self.frequencies = label_frequencies(table, sizes)
        ratios = _predictive_ratio(table @ likelihood, float(likelihood @ self.frequencies))
        self.of_node = read_only(ratios[np.searchsorted(ids, regions.region)])


def label_frequencies(distributions: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Share of nodes per label, each region's nodes counted by its label distribution,
    with one pseudo-node per label (Laplace) so that no label is ever impossible."""
    total = sizes @ distributions
    return (total + 1.0) / (sizes.sum() + len(total))


def semantic_ratio(likelihood: np.ndarray, region: np.ndarray,
                   frequencies: np.ndarray) -> float:
    """P(the stop's reading | same region as j) / P(... | some other place).

    ``likelihood`` (the stop's label likelihood) acts as a soft label observation; its
    predictive under the region's label distribution is Σ_k a_k m_k, against Σ_k a_k f_k
    for another place, drawn with the map's label frequencies f. So two hallway stops
    agreeing says little (most places are hallway), two offices more.
    """
    return float(_predictive_ratio(likelihood @ region, float(likelihood @ frequencies)))


def _predictive_ratio(same: np.ndarray, other: float) -> np.ndarray:
    """same / other, each floored at 1e-12 so that no label is ruled out by rounding."""
    return np.maximum(same, 1e-12) / max(other, 1e-12)


def spatial_distribution(
    state: MapState, new_node: int, candidates: np.ndarray, standard_normals: np.ndarray,
) -> np.ndarray:
    """S: the probability of proposing each candidate from the poses alone (module
    docstring); it sums to one."""
    kernel = spatial_kernel(state, new_node, candidates, standard_normals)
    return kernel / kernel.sum()


def semantic_distribution(
    state: MapState, new_node: int, semantic: SemanticRatios, candidates: np.ndarray,
    standard_normals: np.ndarray,
) -> np.ndarray:
    """T: the spatial kernel reweighted by the semantic ratios (module docstring); it
    sums to one."""
    kernel = spatial_kernel(state, new_node, candidates, standard_normals)
    reweighted = np.where(kernel >= PLAUSIBLE * kernel.max(),
                          kernel * semantic.of_node[candidates], 0.0)
    return reweighted / reweighted.sum()


def semantic_extras(proposal: Proposal, drawn: np.ndarray, places: np.ndarray,
                    rng: np.random.Generator, count: int) -> np.ndarray:
    """Up to ``count`` candidates drawn from the semantic ``proposal`` whose places
    (``places``, per candidate) none of the spatial draws ``drawn`` is at, in the order
    drawn: what the semantic part adds to the spatial proposals, never in their place."""
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    taken = set(places[drawn].tolist())
    found: list[int] = []
    for j in proposal.draw(rng, min(count + len(drawn), proposal.support)).tolist():
        if places[j] not in taken:
            found.append(j)
            taken.add(int(places[j]))
            if len(found) == count:
                break
    return np.array(found, dtype=np.int64)


class Proposal:
    """A proposal distribution with what drawing from it needs, computed once per state
    (its particles draw from it one by one)."""

    def __init__(self, probabilities: np.ndarray) -> None:
        self.probabilities = read_only(probabilities)
        cumulative = np.cumsum(probabilities)
        cumulative /= cumulative[-1]
        self.cumulative = read_only(cumulative)
        """The normalised cumulative sum, as ``Generator.choice`` computes it per call."""
        self.support = int(np.count_nonzero(probabilities))
        """How many candidates have a positive probability."""

    def draw(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` distinct candidate indices (at most ``support``): the draws of
        ``rng.choice(len, count, replace=False, p=probabilities)``, bit for bit (rounds
        of uniforms against the cumulative sum, drawn ones removed after each round),
        without recomputing the cumulative sum in the first round."""
        if not 0 <= count <= self.support:
            raise InternalError(f"cannot draw {count} distinct candidates from "
                                f"{self.support} with a positive probability")
        found = np.zeros(0, dtype=np.int64)
        cumulative = self.cumulative
        while len(found) < count:
            uniforms = rng.random(count - len(found))
            if len(found):
                remaining = self.probabilities.copy()
                remaining[found] = 0.0
                cumulative = np.cumsum(remaining)
                cumulative /= cumulative[-1]
            new = cumulative.searchsorted(uniforms, side="right")
            if len(set(new.tolist())) < len(new):  # keep the first of each repeat
                _, first = np.unique(new, return_index=True)
                new = new[np.sort(first)]
            found = np.concatenate([found, new])
        return found
