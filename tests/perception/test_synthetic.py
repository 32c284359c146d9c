"""The scene generator: deterministic under a seed, honest ground truth, ranges as asked.

The ground-truth oracle is independent of the generator's bookkeeping: the template is
warped with a plain OpenCV call onto the recorded outline and compared with the frame
by normalised cross-correlation, which ignores the random contrast/brightness change.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.geometry import image_corners, signed_area
from perception.library import TemplateLibrary
from perception.synthetic.photos import (
    BACKGROUNDS,
    DISTRACTOR_CROPS,
    HELD_OUT_GROUPS,
    NEW_PHOTO_GROUPS,
    TEXTURE_POOR_GROUPS,
    UNSEEN_GROUPS,
    Crop,
    photo,
)
from perception.synthetic.scenes import (
    CATALOGUE,
    EMPTY_SCENE_PARAMS,
    Instance,
    SceneParams,
    TemplateImage,
    make_empty_scene,
    make_scene,
    make_template_set,
)

CONCEPTS = ["Chair", "Monitor", "Table", "Cabinet"]
CLEAN = SceneParams(occlusion_probability=0.0, distractors=(0, 0))


@pytest.fixture(scope="module")
def templates():
    return make_template_set(CONCEPTS, seed=11)


def _template(templates, instance: Instance) -> TemplateImage:
    return next(t for t in templates.templates if t.name == instance.template)


def _ncc_on_outline(frame: np.ndarray, template: np.ndarray, corners: np.ndarray) -> float:
    """Correlation between the frame and the template warped onto ``corners``, over the
    outline's interior (eroded so that edge blur does not count)."""
    height, width = template.shape
    homography = cv2.getPerspectiveTransform(
        image_corners(width, height).astype(np.float32), corners.astype(np.float32)
    )
    size = (frame.shape[1], frame.shape[0])
    warped = cv2.warpPerspective(template.astype(np.float32), homography, size)
    mask = cv2.warpPerspective(np.ones_like(template, np.float32), homography, size) > 0.99
    mask = cv2.erode(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    a, b = frame[mask].astype(np.float64), warped[mask].astype(np.float64)
    a, b = a - a.mean(), b - b.mean()
    return float(a @ b / np.sqrt((a @ a) * (b @ b)))


def test_same_seed_same_scene_and_different_seed_different_scene(templates) -> None:
    first, again, other = (
        make_scene(templates, 5),
        make_scene(templates, 5),
        make_scene(templates, 6),
    )
    np.testing.assert_array_equal(first.image, again.image)
    assert [(i.concept, i.template, i.visible_fraction) for i in first.instances] == [
        (i.concept, i.template, i.visible_fraction) for i in again.instances
    ]
    for a, b in zip(first.instances, again.instances, strict=True):
        np.testing.assert_array_equal(a.corners, b.corners)
    assert not np.array_equal(first.image, other.image)


def test_template_sets_are_deterministic_and_distinct_per_concept(templates) -> None:
    again = make_template_set(CONCEPTS, seed=11)
    assert [(t.name, t.crop) for t in templates.templates] == [
        (t.name, t.crop) for t in again.templates
    ]
    per_concept = {c: [t for t in templates.templates if t.concept == c] for c in CONCEPTS}
    assert all(1 <= len(ts) <= 2 for ts in per_concept.values())
    photos = {c: {t.crop.photo for t in ts} for c, ts in per_concept.items()}
    for a in CONCEPTS:
        for b in CONCEPTS:
            if a != b:
                assert not photos[a] & photos[b], f"{a} and {b} share a photo"
    template_photos = set().union(*photos.values())
    assert not template_photos & {d.crop.photo for d in templates.distractors}
    assert not template_photos & set(BACKGROUNDS)
    assert all(max(t.image.shape) == 256 for t in templates.templates)


def test_bundled_photos_need_no_download() -> None:
    for name in BACKGROUNDS:
        image = photo(name)
        assert image.dtype == np.uint8 and image.ndim == 2 and min(image.shape) >= 400


@pytest.mark.slow
def test_ground_truth_outline_is_where_the_template_was_pasted(templates) -> None:
    checked = 0
    for seed in range(6):
        scene = make_scene(templates, seed, CLEAN)
        for instance in scene.instances:
            template = _template(templates, instance).image
            score = _ncc_on_outline(scene.image, template, instance.corners)
            assert score > 0.8, (seed, instance.template, score)
            # the oracle can fail: the outline shifted by a quarter of its size is wrong
            shift = (instance.corners.max(axis=0) - instance.corners.min(axis=0)) / 4
            assert _ncc_on_outline(scene.image, template, instance.corners + shift) < 0.5
            checked += 1
    assert checked >= 10


@pytest.mark.slow
def test_scale_and_rotation_follow_the_requested_ranges(templates) -> None:
    similar = replace(CLEAN, perspective=0.0)
    scales, angles = [], []
    for seed in range(12):
        for instance in make_scene(templates, seed, similar).instances:
            height, width = _template(templates, instance).image.shape
            corners = image_corners(width, height)
            scale = np.sqrt(signed_area(instance.corners) / signed_area(corners))
            top = instance.corners[1] - instance.corners[0]
            # without perspective the outline is a similarity of the template outline
            assert np.linalg.norm(top) / (width) == pytest.approx(scale, rel=1e-6)
            scales.append(scale)
            angles.append(np.degrees(np.arctan2(top[1], top[0])))
    assert min(scales) >= 0.3 and max(scales) <= 1.5
    assert max(scales) - min(scales) > 0.8  # the range is really used
    assert min(angles) < -90 and max(angles) > 90


def test_occlusion_hides_about_the_requested_fraction(templates) -> None:
    occluded = replace(CLEAN, occlusion_probability=1.0, occlusion=(0.25, 0.25), instances=(1, 1))
    for seed in range(8):
        (instance,) = make_scene(templates, seed, occluded).instances
        assert 0.65 <= instance.visible_fraction <= 0.75 + 1e-9, (seed, instance.visible_fraction)


@pytest.mark.slow
def test_default_scenes_have_repeats_occlusion_and_counts_in_range(templates) -> None:
    scenes = [make_scene(templates, seed) for seed in range(20)]
    assert all(1 <= len(s.instances) <= 5 for s in scenes)
    width, height = SceneParams().size
    for instance in (i for s in scenes for i in s.instances):
        x_min, y_min, x_max, y_max = instance.box
        assert -0.5 <= x_min < x_max <= width - 0.5 and -0.5 <= y_min < y_max <= height - 0.5
    assert any(max(s.counts().values()) >= 2 for s in scenes)
    fractions = [i.visible_fraction for s in scenes for i in s.instances]
    assert min(fractions) < 0.85 and max(fractions) == 1.0
    assert all(0.0 < f <= 1.0 for f in fractions)


def test_empty_scenes_hold_no_template(templates) -> None:
    for seed in range(3):
        scene = make_empty_scene(templates, seed)
        assert scene.instances == ()
        assert scene.image.shape == EMPTY_SCENE_PARAMS.size[::-1]


def test_written_templates_load_as_a_library(templates, tmp_path: Path) -> None:
    library = TemplateLibrary.load(templates.write(tmp_path), CONCEPTS)
    assert sorted(t.path.stem for t in library.templates) == sorted(
        t.name for t in templates.templates
    )


def test_too_many_concepts_is_an_error() -> None:
    with pytest.raises(ValueError, match="photo catalogue has"):
        make_template_set([f"C{i}" for i in range(50)], seed=0)


def _overlap_area(a: Crop, b: Crop) -> int:
    (ax, ay, aw, ah), (bx, by, bw, bh) = a.box, b.box
    width = min(ax + aw, bx + bw) - max(ax, bx)
    height = min(ay + ah, by + bh) - max(ay, by)
    return max(width, 0) * max(height, 0)


def test_catalogue_crops_are_disjoint_regions_inside_their_photos() -> None:
    crops = [c for group in CATALOGUE for c in group] + list(DISTRACTOR_CROPS)
    for crop in crops:
        x, y, width, height = crop.box
        rows, cols = photo(crop.photo).shape
        assert min(x, y) >= 0 and x + width <= cols and y + height <= rows, crop
        assert crop.image().shape == (height, width)
    for i, a in enumerate(crops):
        for b in crops[i + 1 :]:
            if a.photo == b.photo:
                assert _overlap_area(a, b) == 0, (a, b)
    # the check can fail: a crop overlaps itself moved by half its size
    x, y, width, height = crops[0].box
    moved = Crop(crops[0].photo, (x + width // 2, y, width, height))
    assert _overlap_area(crops[0], moved) == (width - width // 2) * height


def test_texture_poor_and_held_out_crops_are_disjoint_and_from_other_photos() -> None:
    catalogue = [c for group in CATALOGUE for c in group]
    extra = [c for group in TEXTURE_POOR_GROUPS + HELD_OUT_GROUPS for c in group]
    for crop in extra:
        x, y, width, height = crop.box
        rows, cols = photo(crop.photo).shape
        assert min(x, y) >= 0 and x + width <= cols and y + height <= rows, crop
    templates = catalogue + extra
    for i, a in enumerate(templates):
        for b in templates[i + 1 :]:
            if a.photo == b.photo:
                assert _overlap_area(a, b) == 0, (a, b)
    held_out = {c.photo for group in HELD_OUT_GROUPS for c in group}
    tuning = {c.photo for c in catalogue} | {c.photo for g in TEXTURE_POOR_GROUPS for c in g}
    assert not held_out & tuning
    assert not (held_out | tuning) & set(BACKGROUNDS)


def test_unseen_crops_are_inside_their_photos_and_disjoint_from_every_other_crop() -> None:
    others = [c for group in CATALOGUE + TEXTURE_POOR_GROUPS + HELD_OUT_GROUPS for c in group]
    others += list(DISTRACTOR_CROPS)
    unseen = [c for group in UNSEEN_GROUPS for c in group]
    for crop in unseen:
        x, y, width, height = crop.box
        rows, cols = photo(crop.photo).shape
        assert min(x, y) >= 0 and x + width <= cols and y + height <= rows, crop
        assert crop.image().std() > 5, crop  # a picture, not a blank margin
    for i, a in enumerate(unseen):
        for b in unseen[i + 1 :] + others:
            if a.photo == b.photo:
                assert _overlap_area(a, b) == 0, (a, b)
    assert not {c.photo for c in unseen} & set(BACKGROUNDS)
    templates = make_template_set([f"C{i}" for i in range(len(UNSEEN_GROUPS))], seed=1,
                                  groups=UNSEEN_GROUPS)
    template_photos = {t.crop.photo for t in templates.templates}
    assert template_photos.isdisjoint(d.crop.photo for d in templates.distractors)


def test_new_pictures_are_decoded_and_used_by_no_other_group() -> None:
    others = [c for group in CATALOGUE + TEXTURE_POOR_GROUPS + HELD_OUT_GROUPS + UNSEEN_GROUPS
              for c in group] + list(DISTRACTOR_CROPS)
    new = [c for group in NEW_PHOTO_GROUPS for c in group]
    assert not {c.photo for c in new} & ({c.photo for c in others} | set(BACKGROUNDS))
    for crop in new:
        x, y, width, height = crop.box
        image = photo(crop.photo)
        assert image.dtype == np.uint8 and image.ndim == 2
        assert min(x, y) >= 0 and x + width <= image.shape[1] and y + height <= image.shape[0]
        assert crop.image().std() > 5, crop  # a picture, not a blank margin
    for i, a in enumerate(new):
        for b in new[i + 1 :]:
            if a.photo == b.photo:
                assert _overlap_area(a, b) == 0, (a, b)
    # the MRI slice and the elevation model are data, decoded to their known sizes
    assert photo("mri_head").shape == (256, 256)
    assert photo("jacksboro_dem").shape == (344, 403)


@pytest.mark.parametrize("groups", [TEXTURE_POOR_GROUPS, HELD_OUT_GROUPS])
def test_a_template_photo_is_never_a_distractor_in_the_same_set(groups) -> None:
    # the clock, coffee and rocket photos are distractors of the catalogue's sets
    assert {c.photo for g in groups for c in g} & {c.photo for c in DISTRACTOR_CROPS}
    templates = make_template_set([f"C{i}" for i in range(len(groups))], seed=1, groups=groups)
    template_photos = {t.crop.photo for t in templates.templates}
    assert templates.distractors
    assert template_photos.isdisjoint(d.crop.photo for d in templates.distractors)


def test_ten_concepts_get_ten_distinct_templates_and_foreign_distractors() -> None:
    concepts = [f"C{i}" for i in range(10)]
    single = make_template_set(concepts, seed=3, crops_per_concept=1)
    assert sorted(t.concept for t in single.templates) == sorted(concepts)
    assert len({t.crop for t in single.templates}) == 10
    paired = make_template_set(concepts, seed=3, crops_per_concept=2)
    assert len(paired.templates) == sum(min(2, len(g)) for g in CATALOGUE[:10])
    for templates in (single, paired):
        template_photos = {t.crop.photo for t in templates.templates}
        assert template_photos.isdisjoint(d.crop.photo for d in templates.distractors)
        assert all(max(t.image.shape) == 256 for t in templates.templates)


def test_crops_per_concept_must_be_positive() -> None:
    with pytest.raises(ValueError, match="crops_per_concept"):
        make_template_set(CONCEPTS, seed=0, crops_per_concept=0)


def test_scenes_can_be_drawn_at_640x480(templates) -> None:
    small = SceneParams(size=(640, 480), scale=(0.3, 1.0))
    scenes = [make_scene(templates, seed, small) for seed in range(5)]
    assert all(s.image.shape == (480, 640) for s in scenes)
    for instance in (i for s in scenes for i in s.instances):
        x_min, y_min, x_max, y_max = instance.box
        assert -0.5 <= x_min < x_max <= 639.5 and -0.5 <= y_min < y_max <= 479.5
    assert sum(len(s.instances) for s in scenes) >= 5
