"""The correlation search for texture-poor templates (perception.plain_search) and the
detector's use of it: real photographs pasted with known homographies as the oracle,
real SIFT and ECC; generated empty scenes and plain look-alikes for what it must not
find."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from perception.confirmation import ConfirmParams, FramePyramid
from perception.detector import Detector, DetectorParams
from perception.geometry import points_in_convex_quad, project, quad_iou
from perception.library import TemplateLibrary
from perception.plain_search import PlainTemplate, SearchParams, explained_by
from perception.synthetic.photos import TEMPLATE_GROUPS, TEXTURE_POOR_GROUPS, photo
from perception.synthetic.scenes import SceneParams, make_empty_scene, make_template_set
from tests.support.pasting import background, homography, paste, similarity

SEARCH_ONLY = replace(DetectorParams(), confirm_budget=0)
"""No pose from keypoints is confirmed: a texture-poor detection is the search's."""
NO_SEARCH = replace(SEARCH_ONLY, search=SearchParams(candidates=0))


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> TemplateLibrary:
    """Two textured templates (an astronaut, a cat) and the clock, a texture-poor one."""
    templates = make_template_set(
        ["Chair", "Monitor", "Clock"], seed=2,
        groups=(TEMPLATE_GROUPS[0][:1], TEMPLATE_GROUPS[1], TEXTURE_POOR_GROUPS[0]))
    return TemplateLibrary.load(templates.write(tmp_path_factory.mktemp("lib")),
                                ("Chair", "Monitor", "Clock"))


def _clock(library: TemplateLibrary):
    (clock,) = [t for t in library.templates if t.texture_poor]
    return clock, cv2.imread(str(clock.path), cv2.IMREAD_GRAYSCALE)


def _found(detector: Detector, frame: np.ndarray, concept: str) -> list:
    return [d for d in detector.detect(frame) if d.concept == concept]


@pytest.mark.parametrize(("scale", "angle"), [(0.45, 130.0), (0.55, 215.0)])
def test_the_search_finds_a_turned_scaled_clock_on_a_photo(
    library: TemplateLibrary, scale: float, angle: float
) -> None:
    clock, image = _clock(library)
    quad = similarity(image, scale, angle, (330.0, 250.0))
    frame = paste(background(), image, quad)
    (found,) = _found(Detector(library, SEARCH_ONLY), frame, clock.concept)
    assert found.inliers == 0 and found.correlation is not None  # no keypoint proposed it
    assert found.correlation >= SearchParams().min_correlation
    assert quad_iou(found.corners, quad) > 0.85
    assert 0.0 < found.confidence < 0.1  # doubtful evidence, as a single match's pose
    assert not _found(Detector(library, NO_SEARCH), frame, clock.concept)  # the search's


@pytest.mark.parametrize("angle", [20.0, 100.0, 250.0])
def test_the_best_pose_of_the_search_is_the_pasted_clock(
    library: TemplateLibrary, angle: float
) -> None:
    clock, image = _clock(library)
    quad = similarity(image, 0.6, angle, (300.0, 220.0))
    frame = paste(cv2.resize(photo("grass"), (640, 480), interpolation=cv2.INTER_AREA),
                  image, quad)
    size = clock.size
    search = PlainTemplate(clock.thumbnail, size, SearchParams())
    (pose,) = search.poses(FramePyramid(frame), [])
    # where and how large, within the reach of the alignment (it may move by its margin,
    # a quarter of the thumbnail): the place within that share of the clock's size, the
    # scale within a step of the search's (the orientation of a round clock is ambiguous)
    middle = np.array([[(size[0] - 1) / 2, (size[1] - 1) / 2]])
    centre, _ = project(pose, middle)
    assert np.linalg.norm(centre[0] - quad.mean(axis=0)) < ConfirmParams().margin * 0.6 * max(size)
    assert 0.6 / 1.3 < np.sqrt(abs(np.linalg.det(pose[:2, :2]))) < 0.6 * 1.3
    # a region detections explain is not searched again
    (elsewhere,) = search.poses(FramePyramid(frame), [quad])
    moved, _ = project(elsewhere, middle)
    assert not points_in_convex_quad(moved, quad)[0]


def _hidden(frame: np.ndarray, quad: np.ndarray, share: float) -> np.ndarray:
    """``frame`` with text pasted over the left ``share`` of the quad's bounding box."""
    left, right = int(quad[:, 0].min()), int(quad[:, 0].max())
    top, bottom = int(quad[:, 1].min()), int(quad[:, 1].max())
    width = int(share * (right - left))
    out = frame.copy()
    out[top:bottom, left : left + width] = cv2.resize(photo("text"), (width, bottom - top))
    return out


def test_a_partly_hidden_clock_is_explained_by_its_visible_pixels(
    library: TemplateLibrary,
) -> None:
    clock, image = _clock(library)
    quad = similarity(image, 0.8, 0.0, (320.0, 240.0))
    truth = homography(image, quad)
    size = clock.size
    params = SearchParams()
    whole = explained_by(clock.thumbnail, size, FramePyramid(paste(background(), image, quad)),
                         truth, params)
    assert whole.accepted(params) and whole.correlation > 0.99 and whole.visible > 0.9
    hidden = _hidden(paste(background(), image, quad), quad, 0.3)
    seen = explained_by(clock.thumbnail, size, FramePyramid(hidden), truth, params)
    assert seen.accepted(params)
    assert 0.5 < seen.visible < 0.85  # the text is found out as hidden
    # without the clock, the frame there is not explained, hidden or not
    for frame in (background(), _hidden(background(), quad, 0.3)):
        assert not explained_by(clock.thumbnail, size, FramePyramid(frame), truth,
                                params).accepted(params)


def test_a_smooth_patch_is_not_explained_by_a_plain_template(
    library: TemplateLibrary,
) -> None:
    """The clock blurred until only its coarsest shading is left (sigma 30 pixels)
    still correlates well with it, but a smooth surface explains it nearly as well:
    refused. (Blurred by 12 pixels, its shapes are kept: a defocused clock, found.)"""
    clock, image = _clock(library)
    quad = similarity(image, 0.8, 0.0, (320.0, 240.0))
    size = clock.size
    params = SearchParams()

    def explained(sigma: float):
        frame = paste(background(), cv2.GaussianBlur(image, (0, 0), sigma), quad)
        return explained_by(clock.thumbnail, size, FramePyramid(frame),
                            homography(image, quad), params)

    smooth = explained(30.0)
    assert smooth.correlation > 0.9 and smooth.smooth_share > params.max_smooth_share
    assert not smooth.accepted(params)
    assert explained(12.0).accepted(params)


def test_the_search_finds_nothing_in_generated_empty_scenes(library: TemplateLibrary) -> None:
    templates = make_template_set(["Chair", "Monitor", "Clock"], seed=2,
                                  groups=(TEMPLATE_GROUPS[0][:1], TEMPLATE_GROUPS[1],
                                          TEXTURE_POOR_GROUPS[0]))
    detector = Detector(library, SEARCH_ONLY)
    frames = SceneParams(size=(640, 480), instances=(0, 0), distractors=(2, 5))
    for seed in range(8):
        scene = make_empty_scene(templates, 50 + seed, frames)
        assert not [d for d in detector.detect(scene.image) if d.inliers == 0], seed


@pytest.mark.slow
def test_the_search_finds_no_clock_in_plain_look_alikes(library: TemplateLibrary) -> None:
    """Plain objects (the dark helmet, the rocket on its sky, a cup, the clock blurred
    to its coarsest shading) pasted where the clock would be, turned and scaled: no
    Clock."""
    clock, image = _clock(library)
    detector = Detector(library, SEARCH_ONLY)
    look_alikes = (
        TEXTURE_POOR_GROUPS[1][0].image(),
        photo("rocket")[100:350, 300:550],
        photo("coffee")[10:200, 120:350],
        cv2.GaussianBlur(image, (0, 0), 30),
    )
    for name in ("balbianello-1", "grass", "moon"):
        ground = cv2.resize(photo(name), (640, 480), interpolation=cv2.INTER_AREA)
        for number, plain in enumerate(look_alikes):
            for scale, angle in ((0.9, 15.0), (0.6, 200.0)):
                frame = paste(ground, plain, similarity(plain, scale, angle, (320.0, 240.0)))
                assert not _found(detector, frame, clock.concept), (name, number, angle)
