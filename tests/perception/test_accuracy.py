"""Detection accuracy of the default detector on generated scenes (perception.synthetic),
with fixed seeds, at the benchmark's frame size (640x480, instances 0.3-1.0 of the
256-pixel templates) and at 960x720 (instances 0.3-1.5).

Targets: precision >= 0.95 and recall >= 0.90 over instances (a hit needs the right
concept and outline IoU >= 0.5), exact per-concept counts on >= 90% of scenes, and no
detection at all on >= 95% of scenes holding no template (with 15 such scenes: on
all of them). Seeds are fixed; ``benchmarks/bench_detect.py`` runs a larger set of
harder templates.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from perception.detector import Detector
from perception.library import TemplateLibrary
from perception.synthetic.scenes import (
    EMPTY_SCENE_PARAMS,
    SceneParams,
    TemplateSet,
    make_empty_scene,
    make_scene,
    make_template_set,
)
from perception.synthetic.scoring import Accuracy, score_scene

#: 90 scenes detected, at two frame sizes: tens of seconds.
pytestmark = pytest.mark.slow

CONCEPTS = ["Chair", "Monitor", "Table", "Cabinet", "Printer"]
SCENES = 30
EMPTY_SCENES = 15
FRAMES = {
    "640x480": SceneParams(size=(640, 480), scale=(0.3, 1.0)),
    "960x720": SceneParams(),
}


@pytest.fixture(scope="module")
def detector(tmp_path_factory) -> tuple[Detector, TemplateSet]:
    templates = make_template_set(CONCEPTS, seed=2026)
    library = TemplateLibrary.load(templates.write(tmp_path_factory.mktemp("lib")), CONCEPTS)
    return Detector(library), templates


@pytest.fixture(scope="module", params=sorted(FRAMES))
def results(request, detector) -> tuple[Accuracy, list[int]]:
    found, templates = detector
    frames = FRAMES[request.param]
    empty_frames = replace(frames, instances=(0, 0), distractors=EMPTY_SCENE_PARAMS.distractors)
    scores = []
    for seed in range(SCENES):
        scene = make_scene(templates, seed, frames)
        scores.append(score_scene(scene.instances, found.detect(scene.image)))
    empty = [
        len(found.detect(make_empty_scene(templates, 100_000 + seed, empty_frames).image))
        for seed in range(EMPTY_SCENES)
    ]
    return Accuracy.of(scores), empty


def test_the_scenes_hold_enough_instances(results) -> None:
    accuracy, _ = results
    assert accuracy.true_positives + accuracy.false_negatives >= 2 * SCENES


def test_precision(results) -> None:
    accuracy, _ = results
    assert accuracy.precision >= 0.95, accuracy


def test_recall(results) -> None:
    accuracy, _ = results
    assert accuracy.recall >= 0.90, accuracy


def test_counts_are_exact_on_most_scenes(results) -> None:
    accuracy, _ = results
    assert accuracy.count_accuracy >= 0.90, accuracy


def test_scenes_without_templates_give_no_detection(results) -> None:
    _, empty = results
    assert sum(n == 0 for n in empty) >= 0.95 * EMPTY_SCENES, empty
