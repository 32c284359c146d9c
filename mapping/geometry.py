"""Relative poses between nodes with their uncertainty, and the spatial proposal kernel.

Poses are ``gtsam.Pose2`` with gtsam's right (body-frame) tangent convention. The
relative pose of node n seen from node j is ``z = x_j^{-1} x_n``; to first order its
error is ``-Ad(z^{-1}) ξ_j + ξ_n``, so with the joint covariance Σ of (ξ_j, ξ_n)

    Σ_rel = J Σ J^T,   J = [-Ad(z^{-1}), I].
"""

from __future__ import annotations

import gtsam
import numpy as np

GAMMA = 0.2
"""γ of the spatial proposal p ∝ 1 / (1 + γ d²) (docs/design.md §6.3)."""


def relative_jacobian(relative: gtsam.Pose2) -> np.ndarray:
    """J (3x6) mapping the stacked errors of (x_j, x_n) to the error of x_j^{-1} x_n."""
    return np.hstack([-relative.inverse().AdjointMap(), np.eye(3)])


def relative_covariance(relative: gtsam.Pose2, joint_covariance: np.ndarray) -> np.ndarray:
    """Σ_rel of ``relative`` = x_j^{-1} x_n from the 6x6 joint covariance of (x_j, x_n)."""
    jac = relative_jacobian(relative)
    return jac @ joint_covariance @ jac.T


def relative_positions(
    poses_j: np.ndarray, covariances_j: np.ndarray, pose_n: np.ndarray,
    covariance_n: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Position of node n in the frame of each node j, with its 2x2 covariance, for
    many j at once, ignoring the correlation of the two poses.

    ``poses_j`` is (m, 3) of (x, y, theta), ``covariances_j`` (m, 3, 3). Dropping the
    cross term overstates the relative uncertainty (poses along one trajectory are
    positively correlated) and flattens the kernel as drift grows; what that costs and
    why the cross term is not used: docs/design.md §6.3. The first two rows of
    J = [-Ad(z^{-1}), I] give the position block: with z = (R, t), z^{-1} has rotation
    R^T and translation t' = -R^T t, and Ad(z^{-1})[:2] = [R^T | (t'_y, -t'_x)].
    """
    cos, sin = np.cos(poses_j[:, 2]), np.sin(poses_j[:, 2])
    dx, dy = pose_n[0] - poses_j[:, 0], pose_n[1] - poses_j[:, 1]
    offset_x, offset_y = cos * dx + sin * dy, -sin * dx + cos * dy
    theta = pose_n[2] - poses_j[:, 2]
    c, s = np.cos(theta), np.sin(theta)
    inverse_x = -(c * offset_x + s * offset_y)
    inverse_y = -(-s * offset_x + c * offset_y)
    # the two rows r0 = (c, s, inverse_y), r1 = (-s, c, -inverse_x) of J; r Σ rᵀ per
    # entry on (m,) arrays, cheaper than batched (m, 2, 3) products
    rows = ((c, s, inverse_y), (-s, c, -inverse_x))
    row_sigma = [[sum(row[i] * covariances_j[:, i, k] for i in range(3)) for k in range(3)]
                 for row in rows]
    covariances = np.empty((len(poses_j), 2, 2))
    for a, b in ((0, 0), (0, 1), (1, 1)):
        covariances[:, a, b] = sum(row_sigma[a][k] * rows[b][k] for k in range(3))
    covariances[:, 1, 0] = covariances[:, 0, 1]
    return np.column_stack([offset_x, offset_y]), covariances + covariance_n[:2, :2]


def expected_spatial_kernel(
    offsets: np.ndarray,
    covariances: np.ndarray,
    standard_normals: np.ndarray,
    gamma: float = GAMMA,
) -> np.ndarray:
    """E[1 / (1 + γ d²)] for d = |δ|, δ ~ N(offset_j, Σ_j), one value per candidate j.

    d is the norm of a 2-D Gaussian (the folded Gaussian of docs/design.md §6.3, in two
    dimensions), whose law has no convenient closed form; the expectation is a Monte
    Carlo average over the fixed ``standard_normals`` (M x 2), shared by all candidates
    so that their ranking is not blurred by independent sampling noise.

    ``offsets`` is (m, 2), ``covariances`` (m, 2, 2). The 2x2 Cholesky factors are
    written out (l11 = √a, l21 = b / l11, l22 = √(c - l21²)), so the (m, M) sample grid
    is a handful of array operations, done in blocks of candidates: a temporary of
    128 KB or more is a fresh mapping of memory for glibc, whose page faults cost more
    than the arithmetic (measured: 1000 x 32 in one block 630 µs, in blocks of 256 about 300 µs).
    """
    rows = max(1, KERNEL_BLOCK_VALUES // len(standard_normals))
    return np.concatenate([
        _kernel_block(offsets[i:i + rows], covariances[i:i + rows], standard_normals, gamma)
        for i in range(0, len(offsets), rows)]) if len(offsets) else np.zeros(0)


KERNEL_BLOCK_VALUES = 8192
"""Values per temporary of ``expected_spatial_kernel`` (64 KB of doubles)."""


def _kernel_block(offsets: np.ndarray, covariances: np.ndarray,
                  standard_normals: np.ndarray, gamma: float) -> np.ndarray:
    a = covariances[:, 0, 0] + 1e-12
    l11 = np.sqrt(a)
    l21 = covariances[:, 1, 0] / l11
    l22 = np.sqrt(np.maximum(covariances[:, 1, 1] + 1e-12 - l21**2, 0.0))
    z1, z2 = standard_normals[:, 0], standard_normals[:, 1]
    x = offsets[:, 0, None] + l11[:, None] * z1
    y = offsets[:, 1, None] + l21[:, None] * z1 + l22[:, None] * z2
    return np.mean(1.0 / (1.0 + gamma * (x * x + y * y)), axis=1)


def error_vector(predicted: gtsam.Pose2, measured: gtsam.Pose2) -> np.ndarray:
    """Tangent-space error of a measurement against the prediction (x, y, theta)."""
    return np.asarray(predicted.localCoordinates(measured))


def gaussian_log_density(error: np.ndarray, covariance: np.ndarray) -> tuple[float, float]:
    """(log N(error; 0, covariance), squared Mahalanobis distance)."""
    sign, logdet = np.linalg.slogdet(covariance)
    if sign <= 0:
        raise np.linalg.LinAlgError("covariance is not positive definite")
    mahalanobis2 = float(error @ np.linalg.solve(covariance, error))
    log_density = -0.5 * (mahalanobis2 + logdet + len(error) * np.log(2.0 * np.pi))
    return log_density, mahalanobis2


def retract(points: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    """(n, 3) poses ``point ∘ Exp(δ)`` row by row: ``gtsam.Pose2.retract`` vectorised.

    With δ = (v, ω): Exp(δ) has rotation ω and translation V(ω) v, V(ω) = [[s, -c],
    [c, s]] with s = sin ω / ω and c = (1 - cos ω) / ω (s = 1, c = ω / 2 near ω = 0,
    where the series error is below rounding); the heading is wrapped to (-π, π].
    """
    v_x, v_y, omega = deltas[:, 0], deltas[:, 1], deltas[:, 2]
    small = np.abs(omega) < 1e-8
    safe = np.where(small, 1.0, omega)
    s = np.where(small, 1.0 - omega**2 / 6.0, np.sin(safe) / safe)
    c = np.where(small, omega / 2.0, (1.0 - np.cos(safe)) / safe)
    t_x, t_y = s * v_x - c * v_y, c * v_x + s * v_y
    cos, sin = np.cos(points[:, 2]), np.sin(points[:, 2])
    heading = points[:, 2] + omega
    return np.column_stack([points[:, 0] + cos * t_x - sin * t_y,
                            points[:, 1] + sin * t_x + cos * t_y,
                            np.arctan2(np.sin(heading), np.cos(heading))])


def pose2(pose: tuple[float, float, float]) -> gtsam.Pose2:
    return gtsam.Pose2(*pose)


def noise_from_sigmas(sigmas: tuple[float, float, float]) -> gtsam.noiseModel.Diagonal:
    return gtsam.noiseModel.Diagonal.Sigmas(np.asarray(sigmas, dtype=float))
