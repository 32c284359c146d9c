"""SIFT features: the keypoint cap, and detection split from description
(``SiftParams.detection_scale``) checked against a blob of known position and scale
and against OpenCV's own descriptors."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from perception.features import (
    DOUBLING_OFFSET,
    SiftParams,
    compute_features,
    describe_on_own_grid,
)
from perception.synthetic.photos import photo


def test_max_features_keeps_a_subset_of_the_uncapped_keypoints() -> None:
    image = photo("camera")
    every = compute_features(image, SiftParams())
    capped = compute_features(image, SiftParams(max_features=200))
    assert len(every) > 400
    # OpenCV keeps keypoints tied with the 200th response, so a few more may stay.
    assert 200 <= len(capped) <= 210
    uncapped = {tuple(p) for p in np.round(every.points, 3)}
    assert all(tuple(p) in uncapped for p in np.round(capped.points, 3))


def test_the_cap_and_the_detection_scale_are_part_of_the_cache_key() -> None:
    assert SiftParams().as_key() != SiftParams(max_features=100).as_key()
    assert SiftParams().as_key() != SiftParams(detection_scale=0.5).as_key()
    assert SiftParams(detection_scale=0.5).as_key() != SiftParams(detection_scale=0.6).as_key()


@pytest.mark.parametrize("scale", [0.0, -0.5, 1.5])
def test_a_detection_scale_outside_zero_to_one_is_refused(scale: float) -> None:
    with pytest.raises(ValueError, match="detection_scale"):
        SiftParams(detection_scale=scale)


def _blob(centre: tuple[float, float], sigma: float) -> np.ndarray:
    """A dark Gaussian blob on grey, 200 x 160 pixels."""
    y, x = np.mgrid[0:160, 0:200]
    r2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2
    return np.round(200 - 150 * np.exp(-r2 / (2 * sigma**2))).astype(np.uint8)


@pytest.mark.parametrize(
    ("detection_scale", "shift"), [(None, DOUBLING_OFFSET), (1.0, 0.0), (0.6, 0.0), (0.5, 0.0)]
)
@pytest.mark.parametrize("centre", [(97.3, 81.6), (60.0, 50.5)])
def test_a_gaussian_blob_is_found_at_its_centre_and_scale(
    detection_scale: float | None, shift: float, centre: tuple[float, float]
) -> None:
    # The scale-normalised Laplacian of a Gaussian blob of width s peaks at its centre
    # at scale s, and DoG approximates it: whichever grid the keypoints are found on,
    # they must come back in the image's pixels with size / 2 close to s. Plain SIFT
    # keeps OpenCV's quarter-pixel shift; the split path removes it.
    sigma = 6.0
    features = compute_features(
        _blob(centre, sigma), SiftParams(detection_scale=detection_scale)
    )
    error = features.points - np.array(centre) - shift
    nearest = int(np.argmin(np.linalg.norm(error, axis=1)))
    np.testing.assert_allclose(error[nearest], 0.0, atol=0.06)
    assert features.sizes[nearest] / 2 == pytest.approx(sigma, rel=0.15)


@pytest.mark.slow
def test_descriptors_on_the_own_grid_resemble_opencvs() -> None:
    # OpenCV's own descriptors of the same keypoints are the oracle: each descriptor
    # computed without the doubled octave must be nearest to its own counterpart.
    image = photo("camera")
    sift = cv2.SIFT_create()
    keypoints, reference = sift.detectAndCompute(image, None)
    points = np.array([kp.pt for kp in keypoints])
    sizes = np.array([kp.size for kp in keypoints])
    angles = np.array([kp.angle for kp in keypoints])
    described, found = describe_on_own_grid(image, 1.0, points, sizes, angles)
    assert len(described) == len(keypoints)
    assert all((kp.octave & 255) < 128 for kp in described)  # no octave -1: no doubling
    np.testing.assert_allclose([kp.pt for kp in described], points, atol=1e-3)
    distances = np.linalg.norm(found[:, None, :] - reference[None, :, :], axis=2)
    own = np.arange(len(keypoints))
    # Keypoints at one position with two orientations are told apart by angle, so the
    # nearest reference must be the keypoint itself, not a twin at the same place.
    assert np.mean(np.argmin(distances, axis=1) == own) > 0.9
    cosine = np.sum(found * reference, axis=1) / (
        np.linalg.norm(found, axis=1) * np.linalg.norm(reference, axis=1)
    )
    assert np.median(cosine) > 0.9


def test_root_sift_is_the_hellinger_kernel_of_real_descriptors() -> None:
    """Oracle: the Hellinger kernel sum_i sqrt(p_i q_i) of the L1-normalised SIFT
    histograms p, q equals the dot product of their RootSIFT descriptors, and each
    RootSIFT descriptor has unit length."""
    image = photo("camera")[100:356, 100:356]
    plain = compute_features(image, SiftParams(max_side=256))
    rooted = compute_features(image, SiftParams(max_side=256, root=True))
    assert len(plain) == len(rooted) > 50
    np.testing.assert_array_equal(plain.points, rooted.points)
    assert np.allclose(np.linalg.norm(rooted.descriptors, axis=1), 1.0, atol=1e-5)
    p = plain.descriptors / plain.descriptors.sum(axis=1, keepdims=True)
    kernel = np.sqrt(p[:40, None, :] * p[None, :40, :]).sum(axis=2)
    assert np.allclose(rooted.descriptors[:40] @ rooted.descriptors[:40].T, kernel, atol=1e-5)
    assert SiftParams(root=True).as_key() != SiftParams().as_key()
