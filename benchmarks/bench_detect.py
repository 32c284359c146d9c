"""Detection accuracy and speed on one core, on generated 640x480 scenes, on photographs
and seeds held out of tuning, and on the rendered sample tour.

    .venv/bin/python -m benchmarks.bench_detect [--scenes 40] [--empty 20] [--seed 7]

Tables: (1) precision, recall (all, textured and texture-poor templates), exact counts
and CPU frames per second of the default detector and the accurate setting, on the
tuning scenes, the held-out ones, the held-out photographs on fresh seeds, the
unseen photo regions and the new pictures (each on seeds of their own) apart;
(2) recall per template and (3) per concept; (4) speed and accuracy for 1, 5, 10, 20
templates; (5) recall and precision by instance scale, perspective and occlusion,
held-out scenes; (6) the speed/recall trade-off of other settings, tuning scenes;
(7) recall per template on the frames of the rendered sample tour (docs/benchmarks.md,
"detect").
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import cv2
import numpy as np

from perception.detector import ACCURATE, FAST_FRAME_SIFT, Detection, Detector, DetectorParams
from perception.features import SiftParams
from perception.geometry import image_corners, signed_area
from perception.library import DEFAULT_TEMPLATE_PARAMS, TemplateLibrary
from perception.plain_search import SearchParams
from perception.synthetic.photos import (
    BACKGROUNDS,
    EXTRA_TEMPLATE_GROUPS,
    HELD_OUT_GROUPS,
    NEW_PHOTO_GROUPS,
    TEMPLATE_GROUPS,
    TEXTURE_POOR_GROUPS,
    UNSEEN_GROUPS,
    Crop,
)
from perception.synthetic.scenes import (
    Instance,
    Scene,
    SceneParams,
    TemplateSet,
    make_empty_scene,
    make_scene,
    make_template_set,
)
from perception.synthetic.scoring import Accuracy, SceneScore, score_scene

FRAMES = SceneParams(size=(640, 480), scale=(0.3, 1.0))
TEMPLATE_COUNT = 10
SCALING_COUNTS = (1, 5, 10, 20)
GROUPS = TEMPLATE_GROUPS[:5] + EXTRA_TEMPLATE_GROUPS + TEMPLATE_GROUPS[5:]
"""Concept slots, richest textures first, the repeated motifs (text, coins) last."""

SCALE_BINS = ((0.30, 0.45), (0.45, 0.60), (0.60, 0.80), (0.80, 1.00))
PERSPECTIVE_BINS = ((0.00, 0.05), (0.05, 0.10), (0.10, 0.25))
OCCLUSION_BINS = ((0.00, 0.01), (0.01, 0.20), (0.20, 0.40))

HELD_OUT_BACKGROUNDS = ("balbianello-5", "brick")


@dataclass(frozen=True)
class Split:
    """One side of the tuning/held-out split: the concept slots (two crops at most
    each), the first seeds of its scenes and empty scenes, and its frames."""

    name: str
    groups: tuple[tuple[Crop, ...], ...]
    scene_seed: int
    empty_seed: int
    frames: SceneParams


TUNING = Split(
    "tuning",
    (*TEMPLATE_GROUPS[:4], TEMPLATE_GROUPS[4][:1], EXTRA_TEMPLATE_GROUPS[0],
     EXTRA_TEMPLATE_GROUPS[3], *TEXTURE_POOR_GROUPS),
    1_000_000,
    2_000_000,
    replace(FRAMES, backgrounds=tuple(b for b in BACKGROUNDS if b not in HELD_OUT_BACKGROUNDS)),
)
"""The scenes every setting was chosen on: 10 templates (two texture-poor) from the
catalogue, two backgrounds left out."""

HELD_OUT = Split("held-out", HELD_OUT_GROUPS, 3_000_000, 4_000_000, FRAMES)
"""Scenes of photographs (``HELD_OUT_GROUPS``: 10 templates, two texture-poor) and seeds
no setting was chosen on, on every background (the two the tuning scenes lack too)."""

FRESH = replace(HELD_OUT, name="fresh", scene_seed=5_000_000, empty_seed=6_000_000)
"""The held-out photographs on seeds no choice saw: the held-out scenes above showed
the false detections the smallest confirmed size removes (docs/design.md §4.2)."""

UNSEEN = Split("unseen", UNSEEN_GROUPS, 7_000_000, 8_000_000, FRAMES)
"""Regions of photos and a photo (``UNSEEN_GROUPS``) and seeds that no setting and no
earlier measurement saw: the held-out and fresh scenes were looked at before the
detector's later settings were chosen, so only these scenes say how it does on new
objects."""

NEW_PHOTOS = Split("new photos", NEW_PHOTO_GROUPS, 9_000_000, 10_000_000, FRAMES)
"""Pictures (``NEW_PHOTO_GROUPS``) and seeds that nothing saw before the correlation
search for texture-poor templates was chosen on the tuning scenes: the other three
held-out splits had been looked at by then."""

SPLITS = (TUNING, HELD_OUT, FRESH, UNSEEN, NEW_PHOTOS)


def pin_to_one_core() -> str:
    """Run on one CPU core with one OpenCV thread; returns a line saying so."""
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    cv2.setNumThreads(1)
    return f"CPU core {core} only, cv2.getNumThreads() = {cv2.getNumThreads()}"


def template_set(count: int, seed: int) -> TemplateSet:
    """``count`` distinct templates of the catalogue: one per concept while there are
    enough concept slots, else two per concept for every slot."""
    concepts, per_concept = (count, 1) if count <= len(GROUPS) else (len(GROUPS), 2)
    full = make_template_set(_names(concepts), seed, crops_per_concept=per_concept,
                             groups=GROUPS)
    if len(full.templates) < count:
        raise SystemExit(f"the photo catalogue holds only {len(full.templates)} templates")
    return TemplateSet(full.templates[:count], full.distractors)


def split_templates(split: Split, seed: int) -> TemplateSet:
    """The split's templates: every slot a concept, with up to two crops."""
    return make_template_set(_names(len(split.groups)), seed, crops_per_concept=2,
                             groups=split.groups)


def _names(count: int) -> list[str]:
    return [f"Object{n:02d}" for n in range(1, count + 1)]


def detector_for(
    templates: TemplateSet,
    params: DetectorParams | None = None,
    template_params: SiftParams = DEFAULT_TEMPLATE_PARAMS,
) -> Detector:
    concepts = sorted({t.concept for t in templates.templates})
    with tempfile.TemporaryDirectory() as folder:
        library = TemplateLibrary.load(templates.write(folder), concepts, params=template_params)
    return Detector(library, params)


@dataclass(frozen=True)
class Run:
    """Detections of one detector on a list of scenes, with the CPU time of each."""

    scenes: tuple[Scene, ...]
    detections: tuple[tuple[Detection, ...], ...]
    seconds: tuple[float, ...]
    wall_seconds: tuple[float, ...]

    @property
    def scores(self) -> list[SceneScore]:
        return [
            score_scene(s.instances, d) for s, d in zip(self.scenes, self.detections, strict=True)
        ]

    @property
    def fps(self) -> float:
        return 1.0 / statistics.fmean(self.seconds)

    def __add__(self, other: Run) -> Run:
        return Run(
            self.scenes + other.scenes,
            self.detections + other.detections,
            self.seconds + other.seconds,
            self.wall_seconds + other.wall_seconds,
        )


def run(detector: Detector, scenes: Sequence[Scene]) -> Run:
    return run_interleaved([detector], scenes)[0]


def run_interleaved(detectors: Sequence[Detector], scenes: Sequence[Scene]) -> list[Run]:
    """``run`` of each detector, but frame by frame in turn, so that a change in the
    load of the shared machine slows all of them alike."""
    detections: list[list[tuple[Detection, ...]]] = [[] for _ in detectors]
    seconds: list[list[float]] = [[] for _ in detectors]
    wall: list[list[float]] = [[] for _ in detectors]
    for scene in scenes:
        for number, detector in enumerate(detectors):
            start, wall_start = time.process_time(), time.perf_counter()
            detections[number].append(tuple(detector.detect(scene.image)))
            seconds[number].append(time.process_time() - start)
            wall[number].append(time.perf_counter() - wall_start)
    return [
        Run(tuple(scenes), tuple(d), tuple(t), tuple(w))
        for d, t, w in zip(detections, seconds, wall, strict=True)
    ]


def scenes_of(
    templates: TemplateSet, count: int, empty: int, split: Split = TUNING
) -> tuple[list[Scene], list[Scene]]:
    """``count`` scenes of ``templates`` and ``empty`` scenes without any, from the
    split's seeds and frames."""
    empty_frames = replace(split.frames, instances=(0, 0), distractors=(2, 5))
    return (
        [make_scene(templates, split.scene_seed + seed, split.frames) for seed in range(count)],
        [make_empty_scene(templates, split.empty_seed + seed, empty_frames)
         for seed in range(empty)],
    )


# -- recall by template, concept and texture ---------------------------------------


def hits_by(result: Run, key: Callable[[Instance], str]) -> dict[str, tuple[int, int]]:
    """(found, present) instances per ``key`` of the instance."""
    found: Counter[str] = Counter()
    present: Counter[str] = Counter()
    for scene, score in zip(result.scenes, result.scores, strict=True):
        for instance, hit in zip(scene.instances, score.found, strict=True):
            present[key(instance)] += 1
            found[key(instance)] += hit
    return {name: (found[name], present[name]) for name in sorted(present)}


def texture_of(detector: Detector) -> Callable[[Instance], str]:
    """An instance's template kind in the detector's library: textured or texture-poor."""
    poor = {t.path.stem for t in detector.library.templates if t.texture_poor}
    return lambda instance: "texture-poor" if instance.template in poor else "textured"


def _recall(hits: dict[str, tuple[int, int]], name: str) -> str:
    return _ratio(*hits.get(name, (0, 0)))


# -- warp strength of an outline ---------------------------------------------------


def _template_size(templates: TemplateSet, name: str) -> tuple[int, int]:
    height, width = next(t.image.shape for t in templates.templates if t.name == name)
    return width, height


def outline_scale(size: tuple[int, int], corners: np.ndarray) -> float:
    """sqrt(outline area / template area)."""
    return float(np.sqrt(signed_area(corners) / signed_area(image_corners(*size))))


def outline_perspective(size: tuple[int, int], corners: np.ndarray) -> float:
    """How far the outline is from a similarity view of the template: the largest
    corner distance from the least-squares similarity fit, over the scaled template's
    larger side (the generator's corner jitter is drawn in the same unit)."""
    source = image_corners(*size) @ [1, 1j]
    target = corners @ [1, 1j]
    a = np.vdot(source - source.mean(), target - target.mean()) / np.vdot(
        source - source.mean(), source - source.mean()
    )
    fitted = a * (source - source.mean()) + target.mean()
    return float(np.abs(target - fitted).max() / (abs(a) * max(size)))


def _bin_of(value: float, bins: Sequence[tuple[float, float]]) -> int | None:
    return next((i for i, (lo, hi) in enumerate(bins) if lo <= value < hi), None)


def warp_table(templates: TemplateSet, result: Run) -> list[tuple[str, ...]]:
    """Rows (warp, bin, instances, recall, precision). Recall counts the instances of a
    bin; precision the detections whose own outline falls in it (occlusion cannot be
    read off an outline, so its rows give recall only)."""
    measures: list[tuple[str, Sequence[tuple[float, float]], Callable[..., float]]] = [
        ("scale", SCALE_BINS, outline_scale),
        ("perspective", PERSPECTIVE_BINS, outline_perspective),
    ]
    rows: list[tuple[str, ...]] = []
    scores = result.scores
    for name, bins, measure in measures:
        hits = [[0, 0] for _ in bins]  # found, present
        kept = [[0, 0] for _ in bins]  # true, all
        for scene, found, score in zip(result.scenes, result.detections, scores, strict=True):
            for instance, hit in zip(scene.instances, score.found, strict=True):
                size = _template_size(templates, instance.template)
                b = _bin_of(measure(size, instance.corners), bins)
                if b is not None:
                    hits[b][0] += hit
                    hits[b][1] += 1
            for detection in found:
                size = _template_size(templates, detection.template.stem)
                b = _bin_of(measure(size, detection.corners), bins)
                if b is not None:
                    kept[b][0] += _is_true(detection, scene.instances)
                    kept[b][1] += 1
        for (lo, hi), (f, p), (t, a) in zip(bins, hits, kept, strict=True):
            rows.append((name, f"{lo:.2f}-{hi:.2f}", str(p), _ratio(f, p), _ratio(t, a)))
    occlusion = [[0, 0] for _ in OCCLUSION_BINS]
    for scene, score in zip(result.scenes, scores, strict=True):
        for instance, hit in zip(scene.instances, score.found, strict=True):
            b = _bin_of(1.0 - instance.visible_fraction, OCCLUSION_BINS)
            if b is not None:
                occlusion[b][0] += hit
                occlusion[b][1] += 1
    for (lo, hi), (f, p) in zip(OCCLUSION_BINS, occlusion, strict=True):
        rows.append(("hidden fraction", f"{lo:.2f}-{hi:.2f}", str(p), _ratio(f, p), "-"))
    return rows


def _is_true(detection: Detection, truth: Sequence[Instance]) -> bool:
    """Whether the detection is matched to an instance when scored alone (well
    separated instances: the same as in the greedy scoring of the whole scene)."""
    return score_scene(truth, [detection]).true_positives == 1


def _ratio(numerator: int, denominator: int) -> str:
    return f"{numerator / denominator:.3f}" if denominator else "-"


# -- output -------------------------------------------------------------------------


def print_table(title: str, header: Sequence[str], rows: Iterable[Sequence[str]]) -> None:
    rows = list(rows)
    widths = [max(len(str(c)) for c in column) for column in zip(header, *rows, strict=True)]
    print(title)
    for line in (header, ["-" * w for w in widths], *rows):
        print("  ".join(f"{c:<{w}}" for c, w in zip(line, widths, strict=True)).rstrip())
    print(flush=True)


def accuracy_cells(scenes: Run, empty: Run) -> list[str]:
    accuracy = Accuracy.of(scenes.scores)
    quiet = sum(not d for d in empty.detections)
    return [
        f"{accuracy.precision:.3f}",
        f"{accuracy.recall:.3f}",
        f"{accuracy.count_accuracy:.3f}",
        f"{quiet / len(empty.detections):.3f}" if empty.detections else "-",
    ]


SPEED_AND_ACCURACY = [
    "ms mean", "ms median", "ms p95", "frames/s", "wall ms mean", "wall frames/s",
    "precision", "recall", "exact counts", "empty scenes quiet",
]
"""The columns ``speed_cells`` + ``accuracy_cells`` fill, shared by the tables."""


def speed_cells(result: Run) -> list[str]:
    ms = [s * 1000 for s in result.seconds]
    return [
        f"{statistics.fmean(ms):.0f}",
        f"{statistics.median(ms):.0f}",
        f"{np.percentile(ms, 95):.0f}",
        f"{result.fps:.1f}",
        f"{statistics.fmean(result.wall_seconds) * 1000:.0f}",
        f"{1.0 / statistics.fmean(result.wall_seconds):.1f}",
    ]


def _fast(sigma: float,
          detection_scale: float | None = FAST_FRAME_SIFT.detection_scale) -> DetectorParams:
    """The default detector with its frame SIFT's sigma (and detection scale) changed."""
    return replace(DetectorParams(),
                   sift=replace(FAST_FRAME_SIFT, sigma=sigma, detection_scale=detection_scale))


PLAIN_TEMPLATES = SiftParams(max_side=640, pyramid=(1.0, 0.6, 0.35))
"""The template features before keypoints and descriptors were split: plain SIFT."""

BEFORE = DetectorParams(sift=SiftParams(max_side=1600, contrast_threshold=0.015), min_inliers=12)
"""The detector before keypoints and descriptors were split: plain SIFT on frames."""

TRADE_OFFS: tuple[tuple[str, DetectorParams, SiftParams], ...] = (
    ("default: keypoints at 1/2 size, sigma 1.2", DetectorParams(), DEFAULT_TEMPLATE_PARAMS),
    (
        "default without pixel confirmation",
        replace(DetectorParams(), confirm_budget=0),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    (
        "default without correlation search",
        replace(DetectorParams(), search=SearchParams(candidates=0)),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    (
        "default, contrast 0.015 on frames, 0.02 on templates",
        replace(DetectorParams(), sift=replace(FAST_FRAME_SIFT, contrast_threshold=0.015)),
        replace(DEFAULT_TEMPLATE_PARAMS, contrast_threshold=0.02),
    ),
    (
        "default, correlation search from 5-pixel levels",
        replace(DetectorParams(), search=replace(SearchParams(), min_side=5.0)),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    (
        "default without single-match poses",
        replace(DetectorParams(), confirm_singles=0),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    (
        "default, min inliers 8",
        replace(DetectorParams(), min_inliers=8),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    (
        "default with plain SIFT descriptors (no RootSIFT)",
        replace(DetectorParams(), sift=replace(FAST_FRAME_SIFT, root=False)),
        replace(DEFAULT_TEMPLATE_PARAMS, root=False),
    ),
    ("keypoints at 1/2 size, sigma 1.6", _fast(sigma=1.6), DEFAULT_TEMPLATE_PARAMS),
    ("keypoints at 1/2 size, sigma 1.0", _fast(sigma=1.0), DEFAULT_TEMPLATE_PARAMS),
    (
        "keypoints at 0.6 size, sigma 1.45",
        _fast(detection_scale=0.6, sigma=1.45),
        DEFAULT_TEMPLATE_PARAMS,
    ),
    ("ACCURATE: keypoints on the doubled frame", ACCURATE, DEFAULT_TEMPLATE_PARAMS),
    ("before: plain SIFT, 3 template scales, min 12", BEFORE, PLAIN_TEMPLATES),
)
"""Settings of table 6: (label, detector, template features)."""

SETTINGS = (("default", DetectorParams()), ("accurate", ACCURATE))
"""The two settings ``credalmap detect`` offers (``--accurate``)."""


# -- the tables ---------------------------------------------------------------------


@dataclass(frozen=True)
class SplitRuns:
    """One split's templates and, per setting of ``SETTINGS``, its detector and runs."""

    split: Split
    templates: TemplateSet
    detectors: tuple[Detector, ...]
    scenes: tuple[Run, ...]
    empty: tuple[Run, ...]


def run_split(split: Split, seed: int, count: int, empty: int) -> SplitRuns:
    templates = split_templates(split, seed)
    scenes, empties = scenes_of(templates, count, empty, split)
    detectors = tuple(detector_for(templates, params) for _, params in SETTINGS)
    return SplitRuns(split, templates, detectors, tuple(run_interleaved(detectors, scenes)),
                     tuple(run_interleaved(detectors, empties)))


def headline_rows(runs: SplitRuns) -> list[list[str]]:
    rows = []
    for (name, _), detector, scenes, empty in zip(
        SETTINGS, runs.detectors, runs.scenes, runs.empty, strict=True
    ):
        kinds = hits_by(scenes, texture_of(detector))
        poor = sum(t.texture_poor for t in detector.library.templates)
        accuracy = Accuracy.of(scenes.scores)
        rows.append([
            runs.split.name, name, f"{len(detector.library.templates)} ({poor})",
            str(accuracy.true_positives + accuracy.false_negatives),
            _recall(kinds, "textured"), _recall(kinds, "texture-poor"),
            *accuracy_cells(scenes, empty), *speed_cells(scenes + empty)[:4],
        ])
    return rows


def template_rows(name: str, detector: Detector, templates: TemplateSet,
                  results: Sequence[Run]) -> list[list[str]]:
    """Per template: the split, its name, concept, photo, keypoints, instances and the
    recall of each run."""
    hits = [hits_by(r, lambda i: i.template) for r in results]
    crops = {t.name: t.crop for t in templates.templates}
    rows = []
    for template in detector.library.templates:
        stem = template.path.stem
        crop = crops[stem]
        rows.append([
            name, stem, template.concept, f"{crop.photo} {crop.box}",
            f"{len(template.features)}{' poor' if template.texture_poor else ''}",
            str(hits[0].get(stem, (0, 0))[1]), *(_recall(h, stem) for h in hits),
        ])
    return rows


def concept_rows(runs: SplitRuns) -> list[list[str]]:
    hits = [hits_by(r, lambda i: i.concept) for r in runs.scenes]
    per_concept = Counter(t.concept for t in runs.templates.templates)
    return [
        [runs.split.name, concept, str(per_concept[concept]), str(present),
         *(_recall(h, concept) for h in hits)]
        for concept, (_, present) in hits[0].items()
    ]


def sample_tour_scenes(seed: int = 0) -> tuple[TemplateSet, list[Scene]]:
    """The templates and a frame (with its truth) per stop of the sample tour: a fresh
    scene of the objects seen there (``api.labeling.sample.SceneRenderer``)."""
    from api.labeling.sample import SceneRenderer
    from mapping.frame import Pose
    from mapping.simulator import Place, simulate_tour

    renderer = SceneRenderer(seed)
    scenes: list[Scene] = []

    def render(place: Place, pose: Pose, objects: dict[str, int]) -> bytes:
        scenes.append(renderer.scene(objects))
        return b""

    simulate_tour(seed, None, render)
    return renderer.templates, scenes


def main(argv: Sequence[str] = ()) -> int:
    """Run the benchmark; ``argv`` are its options (``python -m benchmarks`` passes none)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=40, help="scenes with templates, per split")
    parser.add_argument("--empty", type=int, default=20, help="scenes without templates")
    parser.add_argument("--seed", type=int, default=7, help="seed of the template sets")
    args = parser.parse_args(argv)
    pinned = pin_to_one_core()
    width, height = FRAMES.size
    print(f"{pinned}; frames {width}x{height}; OpenCV {cv2.__version__}\n")

    splits = [run_split(split, args.seed, args.scenes, args.empty) for split in SPLITS]
    print_table(
        f"1. Default and accurate detector, {args.scenes} scenes with templates and "
        f"{args.empty} without per split; recall over instances (of textured and of "
        "texture-poor templates apart), CPU time on one core",
        ["scenes", "setting", "templates (poor)", "instances", "recall textured",
         "recall poor", "precision", "recall", "exact counts", "empty scenes quiet",
         "ms mean", "ms median", "ms p95", "frames/s"],
        [row for runs in splits for row in headline_rows(runs)],
    )
    print_table(
        "2. Recall per template (keypoints: over the template's scales; poor: "
        "texture-poor, warned about at load)",
        ["scenes", "template", "concept", "photo (x, y, w, h)", "keypoints", "instances",
         *(name for name, _ in SETTINGS)],
        [row for runs in splits
         for row in template_rows(runs.split.name, runs.detectors[0], runs.templates,
                                  runs.scenes)],
    )
    print_table(
        "3. Recall per concept",
        ["scenes", "concept", "templates", "instances", *(name for name, _ in SETTINGS)],
        [row for runs in splits for row in concept_rows(runs)],
    )

    tuning = splits[0]
    scenes, empty = list(tuning.scenes[0].scenes), list(tuning.empty[0].scenes)
    sets = [template_set(count, args.seed) for count in SCALING_COUNTS]
    detectors = [detector_for(own) for own in sets]
    timed = run_interleaved(detectors, [*scenes, *empty])
    scaling = []
    for count, own, own_detector, own_timed in zip(
        SCALING_COUNTS, sets, detectors, timed, strict=True
    ):
        own_scenes, own_empty = scenes_of(own, args.scenes // 2, args.empty // 2)
        scaling.append(
            [str(count), str(own_detector.descriptor_count)]
            + speed_cells(own_timed)
            + accuracy_cells(run(own_detector, own_scenes), run(own_detector, own_empty))
        )
    print_table(
        f"4. Number of templates: time on the {len(timed[0].seconds)} tuning frames of "
        f"table 1, accuracy on {args.scenes // 2} + {args.empty // 2} scenes of each "
        "template set (catalogue photos)",
        ["templates", "descriptors", *SPEED_AND_ACCURACY],
        scaling,
    )

    held_out = splits[1]
    print_table(
        f"5. Accuracy by warp strength, default detector, {TEMPLATE_COUNT} held-out "
        "templates",
        ["warp", "bin", "instances", "recall", "precision"],
        warp_table(held_out.templates, held_out.scenes[0]),
    )

    trade_offs = []
    for label, params, template_params in TRADE_OFFS:
        other = detector_for(tuning.templates, params, template_params)
        with_templates, without = run(other, scenes), run(other, empty)
        trade_offs.append([label, *speed_cells(with_templates + without),
                           *accuracy_cells(with_templates, without)])
    print_table(
        f"6. Speed against recall, {TEMPLATE_COUNT} templates, the tuning frames of table 1",
        ["setting", *SPEED_AND_ACCURACY],
        trade_offs,
    )

    sample_templates, sample_scenes = sample_tour_scenes()
    sample_detectors = [detector_for(sample_templates, params) for _, params in SETTINGS]
    sample_runs = run_interleaved(sample_detectors, sample_scenes)
    sample_accuracy = [Accuracy.of(r.scores) for r in sample_runs]
    size = "x".join(str(n) for n in sample_scenes[0].image.shape[::-1])
    print_table(
        f"7. The rendered sample tour ({len(sample_scenes)} frames of {size}, seed 0): "
        "recall per template; precision and recall "
        + ", ".join(f"{a.precision:.3f} and {a.recall:.3f} ({name})"
                    for (name, _), a in zip(SETTINGS, sample_accuracy, strict=True)),
        ["scenes", "template", "concept", "photo (x, y, w, h)", "keypoints", "instances",
         *(name for name, _ in SETTINGS)],
        template_rows("sample tour", sample_detectors[0], sample_templates, sample_runs),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
