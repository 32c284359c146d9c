"""Relative-pose covariance and the spatial proposal kernel against independent oracles."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from mapping.geometry import expected_spatial_kernel, relative_covariance, relative_positions


def test_relative_covariance_matches_monte_carlo_on_the_manifold() -> None:
    rng = np.random.default_rng(3)
    mean_j, mean_n = gtsam.Pose2(1.0, 2.0, 0.4), gtsam.Pose2(4.0, 1.0, -0.8)
    a = rng.normal(size=(6, 6)) * 0.03
    joint = a @ a.T + np.diag([0.01, 0.01, 0.002, 0.02, 0.01, 0.003])
    predicted = mean_j.between(mean_n)
    samples = rng.multivariate_normal(np.zeros(6), joint, size=40000)
    errors = np.array([
        predicted.localCoordinates(
            mean_j.retract(s[:3]).between(mean_n.retract(s[3:])))
        for s in samples
    ])
    np.testing.assert_allclose(relative_covariance(predicted, joint), np.cov(errors.T),
                               atol=2e-3, rtol=0.05)


def test_expected_kernel_of_a_point_mass_is_the_kernel() -> None:
    offsets = np.array([[0.0, 0.0], [3.0, 4.0]])
    covariances = np.zeros((2, 2, 2))
    value = expected_spatial_kernel(offsets, covariances, np.zeros((4, 2)), gamma=0.2)
    np.testing.assert_allclose(value, [1.0, 1.0 / (1.0 + 0.2 * 25.0)])


def test_expected_kernel_matches_quadrature() -> None:
    """E[1/(1+γ|δ|²)], δ ~ N(μ, σ² I): Monte Carlo against a dense grid integral."""
    mu, sigma, gamma = np.array([2.0, -1.0]), 0.8, 0.2
    grid = np.linspace(-6, 6, 801)
    x, y = np.meshgrid(grid + mu[0], grid + mu[1])
    density = np.exp(-((x - mu[0]) ** 2 + (y - mu[1]) ** 2) / (2 * sigma**2))
    density /= density.sum()
    exact = float(np.sum(density / (1 + gamma * (x**2 + y**2))))
    normals = np.random.default_rng(0).standard_normal((20000, 2))
    value = expected_spatial_kernel(mu[None, :], np.array([np.eye(2) * sigma**2]), normals,
                                    gamma)
    assert value[0] == pytest.approx(exact, rel=5e-3)


def test_batched_relative_positions_match_the_gtsam_jacobian() -> None:
    """The vectorised proposal path against gtsam's AdjointMap with no cross term."""
    rng = np.random.default_rng(8)
    poses = rng.normal(size=(5, 3)) * [4.0, 4.0, 2.0]
    covariances = np.array([a @ a.T for a in rng.normal(size=(5, 3, 3)) * 0.2])
    pose_n, covariance_n = np.array([1.0, -2.0, 2.5]), np.diag([0.3, 0.2, 0.05])
    offsets, relative = relative_positions(poses, covariances, pose_n, covariance_n)
    for k in range(5):
        z = gtsam.Pose2(*poses[k]).between(gtsam.Pose2(*pose_n))
        joint = np.zeros((6, 6))
        joint[:3, :3], joint[3:, 3:] = covariances[k], covariance_n
        np.testing.assert_allclose(offsets[k], [z.x(), z.y()], atol=1e-12)
        np.testing.assert_allclose(relative[k], relative_covariance(z, joint)[:2, :2],
                                   atol=1e-12)
