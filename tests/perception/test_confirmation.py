"""Pixel confirmation of poses (perception.confirmation) and the texture-poor templates the
detector finds with it: real photographs, real SIFT, known homographies as the oracle."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.confirmation import (
    THUMBNAIL_SIDE,
    ConfirmParams,
    FramePyramid,
    confirm,
    thumbnail,
)
from perception.detector import Detection, Detector, DetectorParams
from perception.geometry import image_corners, project, quad_iou
from perception.library import TemplateLibrary
from perception.synthetic.photos import TEXTURE_POOR_GROUPS, photo
from perception.synthetic.scenes import make_template_set
from tests.support.pasting import background as _background
from tests.support.pasting import homography as _homography
from tests.support.pasting import paste as _paste
from tests.support.pasting import similarity as _similarity

PARAMS = ConfirmParams()


PHOTO = photo("camera")[40:296, 140:396].copy()  # a man with a camera, 256 x 256
TRUE_QUAD = np.array([[210.0, 120.0], [400.0, 140.0], [390.0, 330.0], [205.0, 310.0]])


def _start_off(template: np.ndarray, true_quad: np.ndarray) -> np.ndarray:
    """The true pose moved by a few percent of its size, turned 4 degrees, 8% larger:
    what two or three matches propose."""
    centre = true_quad.mean(axis=0)
    turned = _similarity(template, 1.0, 4.0, (0, 0))
    turned = turned / np.linalg.norm(turned[1] - turned[0]) * np.linalg.norm(
        true_quad[1] - true_quad[0]
    )
    return _homography(template, turned * 1.08 + centre + [7.0, -5.0])


def test_a_rough_pose_is_refined_onto_the_pasted_template() -> None:
    frame = _paste(_background(), PHOTO, TRUE_QUAD)
    start = _start_off(PHOTO, TRUE_QUAD)
    before, _ = project(start, image_corners(256, 256))
    assert np.abs(before - TRUE_QUAD).max() > 10  # the start is clearly off
    result = confirm(thumbnail(PHOTO), (256, 256), FramePyramid(frame), start, PARAMS)
    assert result is not None
    correlation, refined = result
    assert correlation > PARAMS.min_correlation
    after, _ = project(refined, image_corners(256, 256))
    # ECC aligns at the thumbnail's resolution: within about one of its pixels
    pixel = np.linalg.norm(TRUE_QUAD[1] - TRUE_QUAD[0]) / THUMBNAIL_SIDE
    assert np.abs(after - TRUE_QUAD).max() < 1.5 * pixel < np.abs(before - TRUE_QUAD).max() / 3


def test_the_same_pose_on_a_frame_without_the_template_is_not_confirmed() -> None:
    start = _start_off(PHOTO, TRUE_QUAD)
    result = confirm(thumbnail(PHOTO), (256, 256), FramePyramid(_background()), start, PARAMS)
    assert result is None or result[0] < PARAMS.min_correlation


def test_the_thumbnail_has_the_template_aspect_at_the_fixed_side() -> None:
    wide = photo("astronaut")[:100, :300]
    small = thumbnail(wide)
    assert small.shape == (16, THUMBNAIL_SIDE) and small.dtype == np.uint8


def test_pyramid_levels_keep_pixel_centres() -> None:
    frame = np.zeros((240, 320), np.uint8)
    frame[99:102, 199:202] = 255  # a dot centred on (200, 100)
    pyramid = FramePyramid(frame)
    assert len(pyramid.levels) == 5 and pyramid.levels[4].shape == (15, 20)
    for wanted, level_number in ((1.0, 0), (1.9, 0), (2.0, 1), (5.0, 2), (100.0, 4)):
        level, to_level = pyramid.level_for(wanted)
        assert level is pyramid.levels[level_number]
        if level_number <= 2:
            x, y, _ = to_level @ [200.0, 100.0, 1.0]
            rows, cols = np.indices(level.shape)  # the dot's centroid, level pixels
            weight = level.sum()
            centre = (cols * level).sum() / weight, (rows * level).sum() / weight
            assert centre == (pytest.approx(x, abs=0.05), pytest.approx(y, abs=0.05))


# -- the detector ----------------------------------------------------------------------

CLOCK = TEXTURE_POOR_GROUPS[0][0]


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> TemplateLibrary:
    """Two textured templates and the clock, a texture-poor one."""
    folder = make_template_set(["Chair", "Monitor"], seed=2).write(
        tmp_path_factory.mktemp("lib")
    )
    (folder / "Clock").mkdir()
    cv2.imwrite(str(folder / "Clock" / "clock.png"), CLOCK.image())
    return TemplateLibrary.load(folder, ("Chair", "Monitor", "Clock"))


def _clock_scene(library: TemplateLibrary) -> tuple[np.ndarray, np.ndarray]:
    clock = next(t for t in library.templates if t.concept == "Clock")
    image = cv2.imread(str(clock.path), cv2.IMREAD_GRAYSCALE)
    quad = _similarity(image, 0.6, 20.0, (330.0, 250.0))
    return _paste(_background(), image, quad), quad


def test_the_clock_is_texture_poor_and_warned_about(library: TemplateLibrary) -> None:
    (warning,) = library.warnings
    assert warning.path == Path(library.folder, "Clock", "clock.png")
    assert [t.concept for t in library.templates if t.texture_poor] == ["Clock"]


def test_a_texture_poor_template_is_found_by_pixel_confirmation(
    library: TemplateLibrary,
) -> None:
    frame, quad = _clock_scene(library)
    (found,) = [d for d in Detector(library).detect(frame) if d.concept == "Clock"]
    assert found.correlation is not None and found.correlation >= PARAMS.min_correlation
    assert quad_iou(found.corners, quad) > 0.85
    assert found.inliers < DetectorParams().min_inliers  # too few for the inlier test ...
    without = Detector(library, replace(DetectorParams(), confirm_budget=0))
    assert not [d for d in without.detect(frame) if d.concept == "Clock"]  # ... alone
    assert 0.0 < found.confidence < 0.7  # doubtful evidence (design §4.4)


def test_no_texture_poor_detection_without_the_template(library: TemplateLibrary) -> None:
    detector = Detector(library)
    for name in ("balbianello-1", "balbianello-4", "grass", "brick"):
        frame = cv2.resize(photo(name), (640, 480), interpolation=cv2.INTER_AREA)
        assert detector.detect(frame) == [], name


def test_only_confirmed_detections_report_a_correlation(library: TemplateLibrary) -> None:
    frame, _ = _clock_scene(library)
    detections = Detector(library).detect(frame)
    confirmed = [d.to_json() for d in detections if d.correlation is not None]
    assert confirmed and all("correlation" in d for d in confirmed)
    plain = Detection("Chair", Path("c.png"), image_corners(10, 10), 20, 0.9, 0.5)
    assert "correlation" not in plain.to_json()


def test_instances_smaller_than_the_minimum_side_are_not_confirmed(
    library: TemplateLibrary,
) -> None:
    frame, quad = _clock_scene(library)
    side = max(np.linalg.norm(quad[1] - quad[0]), np.linalg.norm(quad[3] - quad[0]))
    assert side > DetectorParams().confirm_min_side  # found by default (test above)
    strict = Detector(library, replace(DetectorParams(), confirm_min_side=side * 1.1))
    assert not [d for d in strict.detect(frame) if d.concept == "Clock"]


def test_a_pose_far_from_the_template_is_refused_before_alignment() -> None:
    frame = _paste(_background(), PHOTO, TRUE_QUAD)
    elsewhere = _homography(PHOTO, TRUE_QUAD - [150.0, 0.0])  # beside the template
    assert confirm(thumbnail(PHOTO), (256, 256), FramePyramid(frame), elsewhere, PARAMS) is None
    start = _start_off(PHOTO, TRUE_QUAD)  # close enough: aligned as before
    assert confirm(thumbnail(PHOTO), (256, 256), FramePyramid(frame), start, PARAMS) is not None


# -- single-match poses ---------------------------------------------------------------

SINGLES_ONLY = replace(DetectorParams(), confirm_votes=10_000)
"""No pose from agreeing matches: every confirmed pose is a single match's."""


def test_one_match_gives_the_similarity_of_a_real_rotated_scaled_copy() -> None:
    from perception.detector import _keypoint_similarity
    from perception.features import SiftParams, compute_features
    from perception.hough import MatchedKeypoints
    from perception.matching import ExactIndex, MatchParams

    params = SiftParams(root=True)
    quad = _similarity(PHOTO, 0.7, 35.0, (320.0, 240.0))
    frame = _paste(np.full((480, 640), 128, np.uint8), PHOTO, quad)
    truth = _homography(PHOTO, quad)
    template, seen = compute_features(PHOTO, params), compute_features(frame, params)
    queries, indexed = ExactIndex(template.descriptors, MatchParams(ratio=0.7)).ratio_matches(
        seen.descriptors)
    matches = MatchedKeypoints(seen.points[queries], seen.sizes[queries], seen.angles[queries],
                               template.points[indexed], template.sizes[indexed],
                               template.angles[indexed])
    moved, _ = project(truth, matches.template_points)
    right = np.flatnonzero(np.linalg.norm(moved - matches.frame_points, axis=1) < 2)
    assert len(right) > 20
    centre = np.array([[127.5, 127.5]])
    errors = [np.linalg.norm(project(_keypoint_similarity(matches, int(i)), centre)[0]
                             - project(truth, centre)[0]) for i in right]
    # the scale and orientation of one keypoint pair place the template's centre
    # within a few percent of its 180-pixel size, as ECC needs
    assert np.median(errors) < 0.05 * 180


def test_a_texture_poor_template_is_found_from_a_single_match(
    library: TemplateLibrary,
) -> None:
    frame, quad = _clock_scene(library)
    (found,) = [d for d in Detector(library, SINGLES_ONLY).detect(frame) if d.concept == "Clock"]
    assert found.inliers == 1 and found.correlation is not None
    assert found.correlation >= DetectorParams().confirm_single_correlation
    assert quad_iou(found.corners, quad) > 0.85
    none = replace(SINGLES_ONLY, confirm_singles=0)
    assert not [d for d in Detector(library, none).detect(frame) if d.concept == "Clock"]


def test_single_matches_find_no_texture_poor_template_in_look_alikes(
    library: TemplateLibrary,
) -> None:
    """Plain photos and plain objects (the dark helmet, the rocket on its sky, a blurred
    copy of the clock's own wall) pasted where the clock would be: no Clock."""
    detector = Detector(library, SINGLES_ONLY)
    helmet = TEXTURE_POOR_GROUPS[1][0].image()
    rocket = photo("rocket")[100:350, 300:550]
    wall = cv2.GaussianBlur(CLOCK.image(), (0, 0), 12)
    for name in ("balbianello-1", "balbianello-4", "grass", "brick", "moon"):
        background = cv2.resize(photo(name), (640, 480), interpolation=cv2.INTER_AREA)
        frames = [background] + [
            _paste(background, plain, _similarity(plain, 0.9, 15.0, (320.0, 240.0)))
            for plain in (helmet, rocket, wall)
        ]
        for number, frame in enumerate(frames):
            assert not [d for d in detector.detect(frame) if d.concept == "Clock"], (name, number)
