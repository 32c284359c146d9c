"""Small textured instances on scenes made from photographs: the frames' and templates'
contrast threshold (docs/design.md §4.2) is what finds them. Real SIFT on real photos,
the generator's ground truth as the oracle; the scenes are the benchmark's tuning split
(seeds from 1 000 000, ``benchmarks/bench_detect.py``), the empty ones its seeds from
2 000 000."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from benchmarks.bench_detect import TUNING, outline_scale, split_templates
from perception.detector import Detector
from perception.geometry import quad_iou
from perception.library import TemplateLibrary
from perception.synthetic.scenes import TemplateSet, make_empty_scene, make_scene
from perception.synthetic.scoring import score_scene

#: a library of ten templates and a few scenes: several seconds.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def templates() -> TemplateSet:
    return split_templates(TUNING, 7)


@pytest.fixture(scope="module")
def detector(templates: TemplateSet, tmp_path_factory) -> Detector:
    concepts = sorted({t.concept for t in templates.templates})
    folder = templates.write(tmp_path_factory.mktemp("lib"))
    return Detector(TemplateLibrary.load(folder, concepts))


@pytest.mark.parametrize(("seed", "index"), [(1_000_057, 1), (1_000_177, 2)])
def test_a_small_textured_instance_is_found(
    templates: TemplateSet, detector: Detector, seed: int, index: int
) -> None:
    scene = make_scene(templates, seed, TUNING.frames)
    instance = scene.instances[index]
    template = next(t for t in detector.library.templates if t.path.stem == instance.template)
    assert not template.texture_poor
    assert outline_scale(template.size, instance.corners) < 0.45  # under 115 of 256 pixels
    assert instance.visible_fraction > 0.99
    found = detector.detect(scene.image)
    assert any(d.concept == instance.concept and quad_iou(d.corners, instance.corners) >= 0.5
               and d.correlation is None  # found by its keypoints' inliers
               for d in found)
    assert score_scene(scene.instances, found).false_positives == 0


def test_scenes_without_templates_give_no_detection(
    templates: TemplateSet, detector: Detector
) -> None:
    empty = replace(TUNING.frames, instances=(0, 0), distractors=(2, 5))
    for seed in range(2_000_000, 2_000_010):
        image = make_empty_scene(templates, seed, empty).image
        assert detector.detect(image) == [], seed
    assert detector.detect(np.full((480, 640), 128, np.uint8)) == []
