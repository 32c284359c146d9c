"""Detection speed on one core and accuracy by warp strength, on generated 640x480 scenes.

    .venv/bin/python -m benchmarks.bench_detect [--scenes 40] [--empty 20] [--seed 7]

Four tables: the default detector's CPU time per frame and frames per second; how it
grows with 1, 5, 10, 20 templates; precision and recall by instance scale, perspective
and occlusion; the speed/recall trade-off of the default, its neighbours, ``ACCURATE``
and plain SIFT on frames and templates (docs/benchmarks.md, "detect").
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import cv2
import numpy as np

from perception.detector import ACCURATE, FAST_FRAME_SIFT, Detection, Detector, DetectorParams
from perception.features import SiftParams
from perception.geometry import image_corners, signed_area
from perception.library import DEFAULT_TEMPLATE_PARAMS, TemplateLibrary
from perception.synthetic.photos import EXTRA_TEMPLATE_GROUPS, TEMPLATE_GROUPS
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
EMPTY_FRAMES = replace(FRAMES, instances=(0, 0), distractors=(2, 5))
TEMPLATE_COUNT = 10
SCALING_COUNTS = (1, 5, 10, 20)
GROUPS = TEMPLATE_GROUPS[:5] + EXTRA_TEMPLATE_GROUPS + TEMPLATE_GROUPS[5:]
"""Concept slots, richest textures first, the repeated motifs (text, coins) last."""

SCALE_BINS = ((0.30, 0.45), (0.45, 0.60), (0.60, 0.80), (0.80, 1.00))
PERSPECTIVE_BINS = ((0.00, 0.05), (0.05, 0.10), (0.10, 0.25))
OCCLUSION_BINS = ((0.00, 0.01), (0.01, 0.20), (0.20, 0.40))


def pin_to_one_core() -> str:
    """Run on one CPU core with one OpenCV thread; returns a line saying so."""
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    cv2.setNumThreads(1)
    return f"CPU core {core} only, cv2.getNumThreads() = {cv2.getNumThreads()}"


def template_set(count: int, seed: int) -> TemplateSet:
    """``count`` distinct templates: one per concept while there are enough concept
    slots, else two per concept for every slot."""
    concepts, per_concept = (count, 1) if count <= len(GROUPS) else (len(GROUPS), 2)
    names = [f"Object{n:02d}" for n in range(1, concepts + 1)]
    full = make_template_set(names, seed, crops_per_concept=per_concept, groups=GROUPS)
    if len(full.templates) < count:
        raise SystemExit(f"the photo catalogue holds only {len(full.templates)} templates")
    return TemplateSet(full.templates[:count], full.distractors)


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


def scenes_of(templates: TemplateSet, count: int, empty: int) -> tuple[list[Scene], list[Scene]]:
    return (
        [make_scene(templates, 1_000_000 + seed, FRAMES) for seed in range(count)],
        [make_empty_scene(templates, 2_000_000 + seed, EMPTY_FRAMES) for seed in range(empty)],
    )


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


def print_table(title: str, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    widths = [max(len(str(c)) for c in column) for column in zip(header, *rows, strict=True)]
    print(title)
    for line in (header, ["-" * w for w in widths], *rows):
        print("  ".join(f"{c:<{w}}" for c, w in zip(line, widths, strict=True)).rstrip())
    print()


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
        "default, min inliers 7",
        replace(DetectorParams(), min_inliers=7),
        DEFAULT_TEMPLATE_PARAMS,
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
"""Settings of table 4: (label, detector, template features)."""


def main(argv: Sequence[str] = ()) -> int:
    """Run the benchmark; ``argv`` are its options (``python -m benchmarks`` passes none)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=40, help="scenes with templates")
    parser.add_argument("--empty", type=int, default=20, help="scenes without templates")
    parser.add_argument("--seed", type=int, default=7, help="seed of the template sets")
    args = parser.parse_args(argv)
    pinned = pin_to_one_core()
    width, height = FRAMES.size
    print(f"{pinned}; frames {width}x{height}; OpenCV {cv2.__version__}\n")

    templates = template_set(TEMPLATE_COUNT, args.seed)
    scenes, empty = scenes_of(templates, args.scenes, args.empty)
    detector = detector_for(templates)
    main_run, empty_run = run(detector, scenes), run(detector, empty)
    both = Run(
        main_run.scenes + empty_run.scenes,
        main_run.detections + empty_run.detections,
        main_run.seconds + empty_run.seconds,
        main_run.wall_seconds + empty_run.wall_seconds,
    )
    print_table(
        f"1. Default detector, {TEMPLATE_COUNT} templates, {len(both.seconds)} frames "
        f"({args.scenes} with templates, {args.empty} without), CPU time on one core",
        SPEED_AND_ACCURACY,
        [speed_cells(both) + accuracy_cells(main_run, empty_run)],
    )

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
        f"2. Number of templates: time on the {len(both.seconds)} frames of table 1, "
        f"accuracy on {args.scenes // 2} + {args.empty // 2} scenes of each template set",
        ["templates", "descriptors", *SPEED_AND_ACCURACY],
        scaling,
    )

    print_table(
        f"3. Accuracy by warp strength, default detector, {TEMPLATE_COUNT} templates",
        ["warp", "bin", "instances", "recall", "precision"],
        warp_table(templates, main_run),
    )

    trade_offs = []
    for label, params, template_params in TRADE_OFFS:
        other = detector_for(templates, params, template_params)
        with_templates, without = run(other, scenes), run(other, empty)
        every = Run(
            (),
            (),
            with_templates.seconds + without.seconds,
            with_templates.wall_seconds + without.wall_seconds,
        )
        trade_offs.append([label, *speed_cells(every), *accuracy_cells(with_templates, without)])
    print_table(
        f"4. Speed against recall, {TEMPLATE_COUNT} templates, the frames of table 1",
        ["setting", *SPEED_AND_ACCURACY],
        trade_offs,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
