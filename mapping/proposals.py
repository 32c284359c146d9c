"""Which older nodes a particle tries to close a loop with (DESIGN.md section 6, step 1).

Spatial: p(j) ∝ E[1 / (1 + γ d²)], d the distance between node j and the new node, the
expectation over the Gaussian of their relative position (``expected_spatial_kernel``).

Semantic: a region is proposed with p ∝ its frequency-discounted cosine similarity to
the new node's labels, and a node inside it by the spatial kernel. The similarity is
``Σ_k a_k b_k (1 - f_k) / (|a| |b|)``, f_k the share of the map's nodes whose region is
label k: two hallways are alike but say little, because most of a building is hallway,
while two offices with printers are worth trying.

The proposal is the mixture ``(1 - β) spatial + β semantic``; β = 0 is the baseline
without semantic proposals.

Cost: the spatial kernel needs every candidate's marginal covariance; those are cached
per map state (``mapping.particle``), kept when a step only adds odometry and updated by
a rank-3 Woodbury step after a loop closure (``mapping.covariance``), so a step calls
``marginalCovariance`` for every node only after iSAM2 relinearised. The kernel and the
proposal are computed once per state, not per particle. Candidates are not pruned by
distance: a far node has a small spatial kernel but its region may be the semantically
best match, which is what the semantic part is for, so dropping it would change the
proposal by more than the kernel suggests.
"""

from __future__ import annotations

import gtsam
import numpy as np

from mapping.geometry import GAMMA, expected_spatial_kernel, relative_positions
from mapping.particle import MapState


def spatial_kernel(
    state: MapState, new_node: int, candidates: np.ndarray, standard_normals: np.ndarray,
    gamma: float = GAMMA,
) -> np.ndarray:
    """E[1/(1 + γ d²)] of each candidate, from the particle's pose marginals.

    It depends on the solver state only (the filter's ``standard_normals`` are fixed), so
    it is computed once per state and candidate set (``MapState.derived``).
    """

    def compute() -> np.ndarray:
        poses = gtsam.utilities.extractPose2(state.isam.calculateEstimate())
        covariances = state.marginal_covariances(new_node + 1)
        offsets, relative = relative_positions(
            poses[candidates], covariances[candidates], poses[new_node], covariances[new_node],
        )
        kernel = expected_spatial_kernel(offsets, relative, standard_normals, gamma)
        kernel.flags.writeable = False  # shared by the particles in this state
        return kernel

    key = ("spatial", new_node, candidates.tobytes(), standard_normals.tobytes(), gamma)
    return state.derived(key, compute)


def label_frequencies(state: MapState) -> np.ndarray:
    """Share of nodes per label, each node counted by its region's label distribution,
    with one pseudo-node per label (Laplace) so that no label is ever impossible
    (cached per state)."""

    def compute() -> np.ndarray:
        regions = list(state.regions.values())
        dirichlets = np.array([r.dirichlet for r in regions])
        sizes = np.array([len(r.nodes) for r in regions], dtype=float)
        total = sizes @ (dirichlets / dirichlets.sum(axis=1, keepdims=True))
        return (total + 1.0) / (state.node_count + len(total))

    return state.derived(("label_frequencies",), compute)


def proposal_distribution(
    state: MapState,
    new_node: int,
    node_labels: np.ndarray,
    candidates: np.ndarray,
    standard_normals: np.ndarray,
    semantic_weight: float,
) -> np.ndarray:
    """Probability of proposing each candidate (sums to one)."""
    spatial = spatial_kernel(state, new_node, candidates, standard_normals)
    mixture = spatial / spatial.sum()
    if semantic_weight > 0.0:
        semantic = _semantic(state, node_labels, candidates, spatial)
        if semantic.sum() > 0.0:
            mixture = (1.0 - semantic_weight) * mixture + semantic_weight * semantic
    return mixture / mixture.sum()


def _semantic(
    state: MapState, node_labels: np.ndarray, candidates: np.ndarray, spatial: np.ndarray
) -> np.ndarray:
    """Each region's similarity, shared among its candidates by their spatial kernel."""
    frequencies = label_frequencies(state)
    region_ids = np.asarray(state.node_region)[candidates]
    regions, region_of_candidate = np.unique(region_ids, return_inverse=True)
    distributions = np.array([state.regions[int(rid)].label_distribution
                              for rid in regions])
    norms = np.linalg.norm(node_labels) * np.linalg.norm(distributions, axis=1)
    weighted = distributions @ (node_labels * (1.0 - frequencies))
    similarity = np.divide(weighted, norms, out=np.zeros(len(regions)), where=norms > 0.0)
    spatial_per_region = np.bincount(region_of_candidate, weights=spatial,
                                     minlength=len(regions))
    scores = similarity[region_of_candidate] * spatial / spatial_per_region[region_of_candidate]
    total = scores.sum()
    return scores / total if total > 0.0 else scores
