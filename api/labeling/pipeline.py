"""``label_dataset``: a recorded tour in, labels, a map and a report out.

Stages, in order: frames (detected or recorded objects, classified; batches through the
executor, results journalled), tour, filter, areas, metric maps, outputs. Every output
but timings.json depends on the data only, not on where the frames ran. The stages:
docs/design.md §8.8 and docs/architecture.md.
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TextIO

import numpy as np

from api.labeling import outputs, plots, posegraphs, report
from api.labeling.accuracy import accuracy
from api.labeling.errors import LabelingError
from api.labeling.executors import Executor, make_executor
from api.labeling.journal import JOURNAL_NAME, Journal
from api.labeling.matches import MATCHES_NAME, ImageFiles, TourViews
from api.labeling.perceive import FramePerceiver, FrameResult, FrameTask, perceive_batch
from api.labeling.progress import Progress
from api.labeling.source import Dataset, Item, Pairing, Skipped, open_dataset
from credal.labels import label_intervals, region_labels
from mapping.closure_validation import (
    FirstOf,
    ImageMatchValidator,
    LoopClosureValidator,
    ViewCriteria,
    measurement_in_data,
)
from mapping.dataset import DEFAULT_SLOP, BagReading, Topics
from mapping.dirichlet import interval_point
from mapping.filter import FilterSettings
from mapping.frame import Frame
from mapping.sighting import Objects
from mapping.topological_map import TopologicalMap
from ontology.model import Ontology
from perception.continuity import Area, areas
from perception.library import TemplateLibrary

FINGERPRINT_VERSION = b"credalmap-label-4"


@dataclass(frozen=True)
class LabelingOptions:
    """What to label with what, and where to run it (``workers``: a Dask LocalCluster of
    that many workers; ``scheduler``: an existing Dask scheduler; neither: in-process).
    A bag is read from ``topics``, its images paired with records and odometry within
    ``slop`` seconds (docs/datasets.md). With ``image_matching``, loop closures the data
    records no measurement for are validated by matching the two stops' images, by
    ``image_criteria``."""

    dataset: Path
    out: Path
    templates: Path | None = None
    ontology: Path | None = None
    topics: Topics = field(default_factory=Topics)
    slop: float = DEFAULT_SLOP
    image_matching: bool = True
    image_criteria: ViewCriteria = field(default_factory=ViewCriteria)
    workers: int | None = None
    scheduler: str | None = None
    dask_processes: bool = True
    batch_size: int = 8
    seed: int = 0
    filter_settings: FilterSettings = field(default_factory=FilterSettings)


@dataclass(frozen=True)
class LabelingSummary:
    frames: int
    skipped: int
    areas: int
    regions: int
    accuracy: dict[str, float] | None
    timings: dict
    closures: dict[str, int] = field(default_factory=dict)
    """The map's loop closures per validator that confirmed them."""


@dataclass(frozen=True)
class Tour:
    """The map's nodes (renumbered frames), the dataset index and the result of each,
    the skipped records and how a bag's images paired."""

    nodes: list[Frame]
    sources: list[int]
    results: list[FrameResult]
    skipped: list[Skipped]
    pairing: Pairing | None = None


@dataclass(frozen=True)
class Closures:
    """How the run validated loop closures: the validators in turn, and the image
    matcher's journal when images are matched."""

    validator: FirstOf
    views: TourViews | None

    def counts(self, topological_map: TopologicalMap) -> dict[str, int]:
        """The map's loop closures per validator that confirmed them."""
        found = self.validator.counts(topological_map.loop_closures())
        return {name: found.get(name, 0) for name, _ in self.validator.validators}


def label_dataset(options: LabelingOptions, stream: TextIO | None = None,
                  warnings: TextIO | None = None) -> LabelingSummary:
    """Run every stage (module docstring); ``LabelingError`` for unusable input. Progress
    and the summary go to ``stream`` (stdout), warnings to ``warnings`` (stderr)."""
    stream = stream or sys.stdout
    warnings = warnings or sys.stderr
    if options.batch_size < 1:
        raise LabelingError(f"batch size must be at least 1, got {options.batch_size}")
    try:
        reading = BagReading(options.topics, options.slop, options.templates is None)
    except ValueError as error:
        raise LabelingError(f"--slop: {error}") from error
    dataset = open_dataset(options.dataset, reading)
    for note in dataset.layout.notes if dataset.layout is not None else ():
        print(f"label: warning: {dataset.path}: {note} (--image-topic)", file=warnings)
    ontology = load_ontology(options.ontology)
    library = load_library(options.templates, ontology)
    try:
        options.out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise LabelingError(f"{options.out}: cannot create the output folder ({error})"
                            ) from error
    seconds: dict[str, float] = {}
    with ExitStack() as stack:
        journal_fingerprint = fingerprint(dataset, ontology, library)
        journal = stack.enter_context(Journal(options.out / JOURNAL_NAME, journal_fingerprint))
        executor = make_executor(options.workers, options.scheduler, options.dask_processes)
        stack.callback(executor.close)
        done_before = len(journal.results)
        expected = ("images and records paired as read" if dataset.records is None
                    else f"{dataset.records} records")
        print(f"label: {dataset.path} ({dataset.kind}, {expected}, {done_before} done "
              f"before) on {executor.description}", file=stream, flush=True)
        for texture_poor in library.warnings if library else ():
            print(f"label: warning: {texture_poor}", file=stream, flush=True)
        start = time.perf_counter()
        pairing = Pairing() if dataset.kind == "bag" else None
        images = None
        if options.image_matching:
            folder = stack.enter_context(tempfile.TemporaryDirectory(prefix="credalmap-"))
            images = ImageFiles(dataset, Path(folder))
        items = perceive_frames(dataset, FramePerceiver(ontology, library), journal, executor,
                                options.batch_size, stream, pairing, images)
        seconds["frames"] = time.perf_counter() - start
        processed = len(journal.results) - done_before
        tour = replace(assemble(items, journal.results, dataset, images is not None),
                       pairing=pairing)
        for warning in pairing_warnings(dataset, pairing, options.slop):
            print(f"label: warning: {warning}", file=warnings, flush=True)
        outputs.write_skipped(options.out / outputs.SKIPPED_CSV, tour.skipped)
        for item in tour.skipped:
            print(f"label: skipped frame {item.frame if item.frame is not None else '?'} "
                  f"({item.where}): {item.reason}", file=stream)
        if not tour.nodes:
            raise LabelingError(f"{dataset.path}: no frame could be labelled "
                                f"(see {options.out / outputs.SKIPPED_CSV})")
        start = time.perf_counter()
        labels = map_labels(dataset, ontology)
        closures = closure_validation(tour, options, journal_fingerprint, stack)
        topological_map = run_filter(tour.nodes, labels, ontology, options, tour.results,
                                     closures.validator)
        seconds["filter"] = time.perf_counter() - start
        tour_areas = areas([best_label(r, labels) for r in tour.results])
        start = time.perf_counter()
        metric, solutions = metric_maps(tour, topological_map, tour_areas, executor,
                                        options.filter_settings, closures.validator)
        seconds["metric_maps"] = time.perf_counter() - start
        metric["executor"] = executor.description
    start = time.perf_counter()
    scores = accuracy(topological_map, tour.nodes)
    closure_counts = closures.counts(topological_map)
    write_outputs(options.out, dataset, tour, topological_map, tour_areas, metric, solutions,
                  scores, ontology, closure_counts, closures.views)
    seconds["outputs"] = time.perf_counter() - start
    metric["stages_seconds"] = seconds
    metric["frames_processed"] = processed
    metric["frames_per_second"] = processed / max(seconds["frames"], 1e-9)
    outputs.write_json(options.out / outputs.TIMINGS_JSON, metric)
    print_summary(stream, options.out, tour, topological_map, tour_areas, metric, scores,
                  closure_counts, closures.views)
    return LabelingSummary(len(tour.nodes), len(tour.skipped), len(tour_areas),
                           len(topological_map.regions()), scores, metric, closure_counts)


# -- inputs ---------------------------------------------------------------------------

def load_ontology(path: Path | None) -> Ontology:
    """The ontology to label with, refused before any frame is read when its places
    cannot be classified (``ontology.require_classifiable``)."""
    from ontology import default_ontology, require_classifiable
    from ontology.errors import OntologyError
    from ontology.formats import UnknownFormatError, read_ontology

    try:
        ontology = default_ontology() if path is None else read_ontology(path)
        require_classifiable(ontology)
    except (OntologyError, UnknownFormatError) as error:
        raise LabelingError(str(error)) from error
    except OSError as error:
        raise LabelingError(f"{path}: cannot read the ontology ({error.strerror})") from error
    return ontology


def load_library(path: Path | None, ontology: Ontology) -> TemplateLibrary | None:
    from perception.errors import PerceptionInputError

    if path is None:
        return None
    try:
        return TemplateLibrary.load(path, ontology.concepts)
    except PerceptionInputError as error:
        raise LabelingError(str(error)) from error


def fingerprint(dataset: Dataset, ontology: Ontology, library: TemplateLibrary | None) -> str:
    """What the journal's results depend on: the dataset's data files (path, size,
    time) and how a bag is read (its frames follow from the topics and the slop), the
    ontology's text and the template images' bytes."""
    from ontology import dumps

    digest = hashlib.sha256(FINGERPRINT_VERSION)
    digest.update(repr(dataset.reading).encode())
    for path in dataset.data_files():
        stat = path.stat()
        digest.update(f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}\n".encode())
    digest.update(dumps(ontology).encode("utf-8"))
    for template in library.templates if library is not None else ():
        digest.update(f"{template.concept}|{template.path.name}|".encode())
        digest.update(hashlib.sha256(template.path.read_bytes()).digest())
    return digest.hexdigest()


# -- stage 1: frames ------------------------------------------------------------------

def perceive_frames(
    dataset: Dataset, perceiver: FramePerceiver, journal: Journal, executor: Executor,
    batch_size: int, stream: TextIO, pairing: Pairing | None = None,
    images: ImageFiles | None = None,
) -> list[Item]:
    """Process every frame the journal lacks; returns the dataset's items in order, their
    images as files in ``images`` (without ``images``, bags' images dropped); a bag's
    pairing is counted into ``pairing``."""
    items: list[Item] = []
    progress = Progress(dataset.records, len(journal.results), stream)

    def tasks() -> Iterator[FrameTask]:
        for item in dataset.items(pairing):
            if isinstance(item, Skipped):
                items.append(item)
                progress.advance(1)
                continue
            if images is not None:
                items.append(images.kept(item))
            else:
                items.append(replace(item, image=None) if isinstance(item.image, bytes)
                             else item)
            if item.index in journal.results:
                continue
            try:
                yield frame_task(dataset, item, perceiver.library is not None)
            except OSError as error:
                journal.append([FrameResult(item.index, {}, {}, error=f"image: {error}")])
                progress.advance(1)

    try:
        for results in executor.unordered(perceive_batch, perceiver,
                                          batched(tasks(), batch_size)):
            journal.append(results)
            progress.advance(len(results))
    finally:
        progress.close()
    return items


def frame_task(dataset: Dataset, frame: Frame, with_image: bool) -> FrameTask:
    image = dataset.image_bytes(frame) if with_image else None
    return FrameTask(frame.index, dict(frame.objects), image, dataset.where(frame))


def batched(tasks: Iterator[FrameTask], size: int) -> Iterator[list[FrameTask]]:
    batch: list[FrameTask] = []
    for task in tasks:
        batch.append(task)
        if len(batch) == size:
            yield batch
            batch = []
    if batch:
        yield batch


def pairing_warnings(dataset: Dataset, pairing: Pairing | None, slop: float) -> list[str]:
    """What the user must hear about a bag's pairing: images the run could not use."""
    if pairing is None or pairing.images == 0:
        return []
    found = []
    if dataset.layout is not None and dataset.layout.record_count and pairing.with_record == 0:
        found.append(f"none of the {pairing.images} images of {dataset.path} was paired with "
                     f"a detections record within {slop:g} s; the records are labelled from "
                     "their recorded objects. A detector stamps each record (its "
                     "\"timestamp\", seconds) with the header stamp of the image it ran on; "
                     "--slop widens the window")
    if pairing.unpaired == pairing.images:
        found.append(f"none of the {pairing.images} images of {dataset.path} could be paired "
                     "(see skipped.csv for why)")
    return found


# -- stage 2: the tour ----------------------------------------------------------------

def assemble(items: Sequence[Item], results: dict[int, FrameResult], dataset: Dataset,
             with_images: bool = False) -> Tour:
    """The map's nodes from the usable frames; they keep their images (as files) only
    ``with_images``, for image matching."""
    tour = Tour([], [], [], [])
    node_of: dict[int, int] = {}
    for item in items:
        if isinstance(item, Skipped):
            tour.skipped.append(item)
            continue
        result = results[item.index]
        if result.error is not None:
            tour.skipped.append(Skipped(item.index, dataset.where(item), result.error))
            continue
        node = len(tour.nodes)
        node_of[item.index] = node
        relative = tuple(replace(m, target=node_of[m.target]) for m in item.relative
                         if m.target in node_of)
        tour.nodes.append(replace(item, index=node, objects=result.objects, relative=relative,
                                  image=item.image if with_images else None))
        tour.sources.append(item.index)
        tour.results.append(result)
    return tour


# -- stages 3 and 4: filter and areas ---------------------------------------------------

def map_labels(dataset: Dataset, ontology: Ontology) -> tuple[str, ...]:
    """The map's labels: the ontology's exclusive region labels (``credal.labels``). The
    dataset's own label names (its ground truth, if it names them) must be among them, or
    the accuracy would compare names the map cannot produce."""
    labels = tuple(region_labels(ontology))
    unknown = [label for label in dataset.labels if label not in labels]
    if unknown:
        raise LabelingError(f"{dataset.path}: labels {unknown} of the dataset are not region "
                            f"labels of the ontology ({', '.join(labels)})")
    return labels


def closure_validation(tour: Tour, options: LabelingOptions, journal_fingerprint: str,
                       stack: ExitStack) -> Closures:
    """Recorded measurements first; then, when the nodes have images, image matching
    (journalled in the output folder)."""
    validators: list[tuple[str, LoopClosureValidator]] = [
        ("recorded measurements", measurement_in_data)]
    views = None
    if any(node.image is not None for node in tour.nodes):
        views = TourViews(options.out / MATCHES_NAME, journal_fingerprint, tour.sources)
        stack.callback(views.close)
        validators.append(("image matches",
                           ImageMatchValidator(views, options.image_criteria)))
    return Closures(FirstOf(validators), views)


def run_filter(
    nodes: Sequence[Frame], labels: Sequence[str], ontology: Ontology, options: LabelingOptions,
    results: Sequence[FrameResult] | None = None,
    validator: LoopClosureValidator = measurement_in_data,
) -> TopologicalMap:
    """The map of ``nodes``; ``results`` (one per node) give the detections' likelihoods,
    so a doubtful detection moves its region's label less than a sure one; ``validator``
    confirms loop closures."""
    def prior_of(objects: Objects) -> dict[str, tuple[float, float]]:
        return label_intervals(ontology, objects).intervals

    topological_map = TopologicalMap(labels, prior_of, seed=options.seed,
                                     settings=options.filter_settings, validator=validator)
    for n, node in enumerate(nodes):
        detections = None if results is None else results[n].detections
        topological_map.observe_frame(node, detections)
    return topological_map


def best_label(result: FrameResult, labels: Sequence[str]) -> str | None:
    """The frame's most probable label (a point inside its label intervals), or None when
    nothing was seen: continuity then decides its area."""
    if not any(result.objects.values()):
        return None
    bounds = np.array([result.labels.get(label, (0.0, 1.0)) for label in labels])
    return labels[int(np.argmax(interval_point(bounds[:, 0], bounds[:, 1])))]


# -- stage 5: metric maps -----------------------------------------------------------------

def metric_maps(
    tour: Tour, topological_map: TopologicalMap, tour_areas: Sequence[Area],
    executor: Executor, settings: FilterSettings,
    validator: LoopClosureValidator = measurement_in_data,
) -> tuple[dict, dict]:
    """(timings, solutions): solutions are ``{"areas": [...], "whole": ...}``; a closure's
    factor is the measurement ``validator`` gave the filter for it."""
    closures = topological_map.loop_closures()
    problems = [posegraphs.problem_for(f"area {i}", tour.nodes, range(a.start, a.end + 1),
                                       closures, settings, validator)
                for i, a in enumerate(tour_areas)]
    start = time.perf_counter()
    solved = executor.map(posegraphs.optimise, problems)
    wall = time.perf_counter() - start
    whole = posegraphs.optimise(posegraphs.problem_for(
        "whole", tour.nodes, range(len(tour.nodes)), closures, settings, validator))
    timings = {
        "areas": [_timing(s) | {"label": a.label} for s, a in zip(solved, tour_areas,
                                                                  strict=True)],
        "area_seconds_sum": sum(s.seconds for s in solved),
        "area_seconds_max": max((s.seconds for s in solved), default=0.0),
        "area_wall_seconds": wall,
        "whole": _timing(whole),
    }
    return timings, {"areas": solved, "whole": whole}


def _timing(solution: posegraphs.PoseGraphSolution) -> dict:
    return {"name": solution.name, "nodes": len(solution.nodes), "factors": solution.factors,
            "iterations": solution.iterations, "initial_error": solution.initial_error,
            "final_error": solution.final_error, "seconds": solution.seconds}


# -- stage 6: outputs -------------------------------------------------------------------

def write_outputs(
    out: Path, dataset: Dataset, tour: Tour, topological_map: TopologicalMap,
    tour_areas: Sequence[Area], metric: dict, solutions: dict,
    scores: dict[str, float] | None, ontology: Ontology,
    closure_counts: dict[str, int], views: TourViews | None,
) -> None:
    labels = topological_map.labels
    concepts = [c for c in ontology.concepts if c in tour.results[0].intervals]
    regions = topological_map.regions()
    region_of = {node: r.id for r in regions for node in r.nodes}
    area_of = {n: i for i, a in enumerate(tour_areas) for n in range(a.start, a.end + 1)}
    rows = [
        outputs.LabelRow(tour.sources[n], node.timestamp, area_of.get(n), region_of[n],
                         tour.results[n].intervals, topological_map.pose_label_distribution(n))
        for n, node in enumerate(tour.nodes)
    ]
    outputs.write_labels(out / outputs.LABELS_CSV, rows, concepts, labels)
    outputs.write_json(out / outputs.MAP_JSON, map_document(
        dataset, tour, topological_map, tour_areas, solutions))
    map_png = topological_map.render_png()
    (out / outputs.MAP_PNG).write_bytes(map_png)
    if scores is not None:
        outputs.write_json(out / outputs.ACCURACY_JSON, scores)
    figures = [
        report.Figure("Interval bands over time", plots.interval_bands(rows, concepts)),
        report.Figure("Topological map (regions coloured by label)", map_png),
        report.Figure("Objects per region", plots.region_objects(regions)),
    ]
    summary = {"dataset": f"{dataset.path} ({dataset.kind})", "frames labelled":
               len(tour.nodes), "frames skipped": len(tour.skipped), "areas": len(tour_areas),
               "regions": len(regions), "loop closures": len(topological_map.loop_closures())}
    summary |= {f"loop closures from {name}": count for name, count in closure_counts.items()}
    summary |= matching_summary(views)
    summary |= pairing_summary(tour.pairing)
    timing_rows = [{k: _cell(v) for k, v in row.items() if k != "initial_error"}
                   for row in [*metric["areas"], metric["whole"] | {"label": "(all)"}]]
    page = report.render(f"CredalMap labels: {dataset.path.name}", summary, scores,
                         timing_rows, figures, tour.skipped)
    (out / outputs.REPORT_HTML).write_text(page, encoding="utf-8")


def matching_summary(views: TourViews | None) -> dict[str, int]:
    """The report's lines on image matching (none when the run matched no images)."""
    if views is None:
        return {}
    return {"image pairs matched": views.counts.computed + views.counts.journalled,
            f"image pairs taken from {MATCHES_NAME}": views.counts.journalled}


def pairing_summary(pairing: Pairing | None) -> dict[str, int]:
    """The report's lines on a bag's images (none for a folder or a bag without images)."""
    if pairing is None or pairing.images == 0 and pairing.records_alone == 0:
        return {}
    return {"images": pairing.images, "images with a detections record": pairing.with_record,
            "images labelled without a record": pairing.alone,
            "images not paired (skipped)": pairing.unpaired,
            "records without an image": pairing.records_alone}


def map_document(
    dataset: Dataset, tour: Tour, topological_map: TopologicalMap,
    tour_areas: Sequence[Area], solutions: dict,
) -> dict:
    document = topological_map.to_json()
    document["format"] = "credalmap-labelled-map"
    document["dataset"] = {"kind": dataset.kind, "records": dataset.records,
                           "frames": len(tour.nodes), "skipped": len(tour.skipped)}
    document["frames"] = tour.sources
    document["map_topology"] = list(topological_map.map_topology())
    document["areas"] = [
        {"id": i, "label": a.label, "nodes": list(range(a.start, a.end + 1)),
         "poses": [list(p) for p in s.poses]}
        for i, (a, s) in enumerate(zip(tour_areas, solutions["areas"], strict=True))
    ]
    document["metric_poses"] = [list(p) for p in solutions["whole"].poses]
    return document


def _cell(value: object) -> object:
    return outputs.number(value) if isinstance(value, float) else value


def print_summary(
    stream: TextIO, out: Path, tour: Tour, topological_map: TopologicalMap,
    tour_areas: Sequence[Area], metric: dict, scores: dict[str, float] | None,
    closure_counts: dict[str, int], views: TourViews | None,
) -> None:
    lines = [f"label: {len(tour.nodes)} frames labelled, {len(tour.skipped)} skipped, "
             f"{len(tour_areas)} areas, {len(topological_map.regions())} regions "
             f"-> {out}",
             f"loop closures: {sum(closure_counts.values())} ("
             + ", ".join(f"{name} {count}" for name, count in closure_counts.items()) + ")"
             + "".join(f"; {name} {count}" for name, count in matching_summary(views).items())]
    pairing = pairing_summary(tour.pairing)
    if pairing:
        lines.append("bag: " + ", ".join(f"{name} {count}" for name, count in pairing.items()))
    lines += ["metric maps (Levenberg-Marquardt), per area and whole:",
              f"  {'graph':<10} {'label':<10} {'nodes':>5} {'factors':>7} {'seconds':>9}"]
    for row in [*metric["areas"], metric["whole"] | {"label": "(all)"}]:
        lines.append(f"  {row['name']:<10} {row['label']:<10} {row['nodes']:>5} "
                     f"{row['factors']:>7} {row['seconds']:>9.5f}")
    lines.append(f"  areas: sum {metric['area_seconds_sum']:.5f} s, max "
                 f"{metric['area_seconds_max']:.5f} s, wall {metric['area_wall_seconds']:.5f} s"
                 f" ({metric['executor']}); whole graph {metric['whole']['seconds']:.5f} s")
    lines.append(f"frame stage: {metric['frames_processed']} frames processed, "
                 f"{metric['frames_per_second']:.2f} frames/s")
    if scores is not None:
        lines.append("accuracy against ground truth: " + ", ".join(
            f"{name} {value:.3f}" for name, value in scores.items()))
    print("\n".join(lines), file=stream, flush=True)
