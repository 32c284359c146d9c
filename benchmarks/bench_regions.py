"""Region labels and segmentation on tours of buildings the map was not made on.

Every family of ``mapping.simulation`` on its tuning, held-out and fresh held-out seeds
(the held-out family apart) and the sample tour, with the sample map's settings: the
measures of ``mapping.region_metrics``, the same routes with every revisit measured, the
full filter against the spatial-only baseline there (over ``FILTER_SEEDS``), and failures
by cause
(``mapping.simulation.diagnosis``; ``--dump DIR`` writes the stop rows). The columns:
docs/benchmarks.md, "regions".
"""

from __future__ import annotations

import argparse
import functools
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from tqdm import tqdm

from mapping.filter import FilterSettings
from mapping.label_prior import PriorSource
from mapping.region_metrics import PairCounts, RegionScore, score_regions
from mapping.sighting import Objects
from mapping.simulation import FAMILIES, HELD_OUT_FAMILIES, simulate
from mapping.simulation.diagnosis import FAILURES, failures, stop_rows, write_rows
from mapping.simulator import Tour, simulate_tour
from mapping.topological_map import TopologicalMap

TUNING_SEEDS = (0, 1, 2, 3, 4, 5)
HELD_OUT_SEEDS = (1000, 1001, 1002, 2000, 2001, 2002)
"""Seeds no setting was chosen on; 2000-2002 were the fresh seeds until the places'
settling (docs/design.md §6.7) was chosen with their figures seen."""
FRESH_SEEDS = (3000, 3001, 3002)
"""Held out like ``HELD_OUT_SEEDS`` and, unlike them, never looked at while the map was
changed: the first run that printed them is the one docs/benchmarks.md reports."""
PARTICLES = 20
SAMPLE = "sample tour"
REVISITS_MATCHED = 1.0
FILTER_SEEDS = (0, 1, 2, 3, 4)
"""The full filter against the baseline is run with these filter seeds, both, and
averaged: one seed's chance closures would decide a comparison of a few tours."""


@dataclass(frozen=True)
class Run:
    family: str
    seed: int
    group: str
    stops: int
    score: RegionScore
    failures: Counter[str]
    filter_seed: int = 0


def credal_prior() -> tuple[tuple[str, ...], PriorSource]:
    """The bundled ontology's region labels and its credal classifier (as the service
    and ``credalmap label`` use them). Its answers are kept across the tours: each map
    caches its own, and the same sightings recur from tour to tour."""
    from credal.labels import label_intervals, region_labels
    from ontology import default_ontology

    ontology = default_ontology()
    answers: dict[Hashable, Mapping[str, tuple[float, float]]] = {}

    def prior_of(objects: Objects) -> Mapping[str, tuple[float, float]]:
        key = tuple(sorted(objects.items())) if isinstance(objects, Mapping) \
            else tuple(objects)
        if key not in answers:
            answers[key] = label_intervals(ontology, objects).intervals
        return answers[key]

    return tuple(region_labels(ontology)), prior_of


def mapped(tour: Tour, labels: Sequence[str], prior_of: PriorSource,
           semantic: bool = True, seed: int = 0) -> TopologicalMap:
    """The map of the tour (filter seed ``seed``); ``semantic=False``: the spatial-only
    baseline (no semantic loop-closure proposals)."""
    settings = FilterSettings(particles=PARTICLES)
    if not semantic:
        settings = replace(settings, semantic_proposals=0)
    topological_map = TopologicalMap(labels, prior_of, seed=seed, settings=settings)
    for frame in tour.frames:
        topological_map.observe_frame(frame)
    return topological_map


GROUPS = ("tuning seeds", "held-out seeds", "fresh seeds", "held-out family",
          "held-out family, fresh", SAMPLE)


def group_of(family: str, seed: int) -> str:
    if family == SAMPLE:
        return SAMPLE
    if family in HELD_OUT_FAMILIES:
        return "held-out family, fresh" if seed in FRESH_SEEDS else "held-out family"
    if seed in FRESH_SEEDS:
        return "fresh seeds"
    return "tuning seeds" if seed in TUNING_SEEDS else "held-out seeds"


def tours(matched: bool) -> list[tuple[str, int, Callable[[], Tour]]]:
    """(family, seed, maker) of every tour of a table, the sample tour last."""
    jobs: list[tuple[str, int, Callable[[], Tour]]] = []
    for name, family in FAMILIES.items():
        sensing = replace(family.sensing, match_rate=REVISITS_MATCHED) if matched else None
        for seed in (*TUNING_SEEDS, *HELD_OUT_SEEDS, *FRESH_SEEDS):
            jobs.append((name, seed, functools.partial(simulate, name, seed, sensing)))
    if not matched:
        jobs.append((SAMPLE, 0, functools.partial(simulate_tour, 0)))
    return jobs


def run_all(matched: bool, semantic: bool, labels: Sequence[str], prior_of: PriorSource,
            dump: Path | None, seed: int = 0) -> list[Run]:
    """Every tour of a table mapped with filter seed ``seed``."""
    jobs = tours(matched)
    runs = []
    variant = (("" if semantic else "baseline-") + ("matched" if matched else "recorded")
               + (f"-seed{seed}" if seed else ""))
    progress = tqdm(jobs, file=sys.stderr, leave=False, unit="tour", desc=variant)
    for family, tour_seed, make in progress:
        progress.set_postfix_str(f"{family} seed {tour_seed}")
        tour = make()
        topological_map = mapped(tour, labels, prior_of, semantic, seed)
        rows = stop_rows(topological_map, tour)
        if dump is not None:
            write_rows(dump / f"{family.replace(' ', '_')}-{tour_seed}-{variant}.csv", rows,
                       labels)
        runs.append(Run(family, tour_seed, group_of(family, tour_seed), len(tour.frames),
                        score_regions(topological_map, tour.frames), failures(rows), seed))
    progress.close()
    return runs


COLUMNS = ("family", "seeds", "tours", "stops", "label", "worst", "Office", "Classroom",
           "Hallway", "ARI", "Jacc", "pairP", "pairR", "false", "mass", "reach", "regions")
WIDTHS = (17, 22, 5, 5, 6, 6, 6, 9, 7, 6, 6, 6, 6, 5, 6, 6, 11)


def summary_row(family: str, group: str, runs: Sequence[Run]) -> str:
    scores = [r.score for r in runs]
    pairs = sum((s.pairs for s in scores), PairCounts(0, 0, 0))

    def mean(name: str) -> float:
        return statistics.fmean(getattr(s, name) for s in scores)

    def pooled(label: str) -> str:
        right = sum(s.by_label.get(label, (0, 0))[0] for s in scores)
        total = sum(s.by_label.get(label, (0, 0))[1] for s in scores)
        return f"{right / total:.3f}" if total else "-"

    cells = [family, group, str(len(runs)), str(sum(r.stops for r in runs)),
             f"{mean('label_accuracy'):.3f}",
             f"{min(s.label_accuracy for s in scores):.3f}",
             pooled("Office"), pooled("Classroom"), pooled("Hallway"),
             f"{mean('adjusted_rand'):.3f}", f"{mean('jaccard'):.3f}",
             f"{pairs.precision:.3f}", f"{pairs.recall:.3f}", str(pairs.joined - pairs.correct),
             f"{mean('mass_on_true_topology'):.2f}", f"{mean('mass_on_reachable_topology'):.2f}",
             f"{mean('regions_predicted'):.1f}/{mean('regions_true'):.1f}"]
    return _line(cells)


def _line(cells: Sequence[str], widths: Sequence[int] = WIDTHS) -> str:
    return " ".join(f"{c:>{w}}" for c, w in zip(cells, widths, strict=True))


def print_table(runs: Sequence[Run]) -> None:
    print(_line(COLUMNS))
    for family in (*FAMILIES, SAMPLE):
        for group in GROUPS:
            chosen = [r for r in runs if r.family == family and r.group == group]
            if chosen:
                print(summary_row(family, group, chosen))
    for group in ("tuning seeds", "held-out seeds", "fresh seeds"):
        chosen = [r for r in runs if r.group == group]
        if chosen:
            print(summary_row("tuning families", group, chosen))


def print_against_baseline(full: Sequence[Run], baseline: Sequence[Run]) -> None:
    """Means over the filter seeds; ``spread``: the lowest and highest of one filter
    seed's mean (the run-to-run spread a comparison has to beat)."""
    widths = (17, 22, 6, 6, 11, 11, 6, 6, 6, 6, 5, 5, 6, 6)
    print(_line(("family", "seeds", "mass", "base", "spread", "base", "reach", "base",
                 "pairR", "base", "false", "base", "label", "base"), widths))
    for family in FAMILIES:
        for group in GROUPS:
            pair = [[r for r in runs if r.family == family and r.group == group]
                    for runs in (full, baseline)]
            if not pair[0]:
                continue
            cells = [family, group, *(f"{_measure(runs, 'mass_on_true_topology'):.3f}"
                                      for runs in pair)]
            for runs in pair:
                per_seed = [_measure([r for r in runs if r.filter_seed == seed],
                                     "mass_on_true_topology") for seed in FILTER_SEEDS]
                cells.append(f"{min(per_seed):.2f}-{max(per_seed):.2f}")
            for measure in ("mass_on_reachable_topology", "recall", "false", "label_accuracy"):
                for runs in pair:
                    cells.append(str(_false_pairs(runs)) if measure == "false"
                                 else f"{_measure(runs, measure):.3f}")
            print(_line(cells, widths))


def _false_pairs(runs: Sequence[Run]) -> int:
    """Pairs of stops joined at different places, summed over the runs."""
    return sum(r.score.pairs.joined - r.score.pairs.correct for r in runs)


def _measure(runs: Sequence[Run], measure: str) -> float:
    if measure == "recall":
        return sum((r.score.pairs for r in runs), PairCounts(0, 0, 0)).recall
    return statistics.fmean(getattr(r.score, measure) for r in runs)


def print_failures(runs: Sequence[Run]) -> None:
    families = [*FAMILIES, SAMPLE]
    widths = (38, *(max(len(f), 7) for f in families))
    print(_line(("stops / cause", *families), widths))
    totals = {f: sum((r.failures for r in runs if r.family == f), Counter()) for f in families}
    stops = {f: sum(r.stops for r in runs if r.family == f) for f in families}
    wrong = {f: sum(sum(s.by_label[k][1] - s.by_label[k][0] for k in s.by_label)
                    for s in (r.score for r in runs if r.family == f)) for f in families}
    false_merges = {f: _false_pairs([r for r in runs if r.family == f]) for f in families}
    print(_line(("stops", *(str(stops[f]) for f in families)), widths))
    print(_line(("labelled wrong", *(str(wrong[f]) for f in families)), widths))
    for cause in FAILURES:
        print(_line((f"  {cause}", *(str(totals[f][cause]) for f in families)), widths))
    print(_line(("false merges (pairs)", *(str(false_merges[f]) for f in families)), widths))


def main(dump: Path | None = None) -> None:
    started, started_cpu = time.perf_counter(), time.process_time()
    labels, prior_of = credal_prior()
    if dump is not None:
        dump.mkdir(parents=True, exist_ok=True)
    print(f"-- regions: {len(FAMILIES)} families x {len(TUNING_SEEDS)} tuning seeds "
          f"{TUNING_SEEDS} + {len(HELD_OUT_SEEDS)} held-out seeds {HELD_OUT_SEEDS} + "
          f"{len(FRESH_SEEDS)} fresh held-out seeds {FRESH_SEEDS}; held-out families "
          f"{', '.join(HELD_OUT_FAMILIES)} (fresh seeds apart); {PARTICLES} particles, "
          "credal prior of the bundled ontology, recorded measurements as validator",
          flush=True)
    runs = run_all(False, True, labels, prior_of, dump)
    print_table(runs)
    print("-- the same buildings and routes with every revisit measured (match rate 1)",
          flush=True)
    matched = run_all(True, True, labels, prior_of, dump)
    print_table(matched)
    print("-- every revisit measured: the full filter against the spatial-only baseline "
          f"(semantic_proposals 0), filter seeds {FILTER_SEEDS}; pairR pooled, false "
          "summed, the others means", flush=True)
    full = [*matched, *(run for seed in FILTER_SEEDS[1:]
                        for run in run_all(True, True, labels, prior_of, dump, seed))]
    baseline = [run for seed in FILTER_SEEDS
                for run in run_all(True, False, labels, prior_of, dump, seed)]
    print_against_baseline(full, baseline)
    print("-- failures by cause, all seeds (stops unless named; "
          "mapping.simulation.diagnosis)")
    print_failures(runs)
    print(f"-- {time.perf_counter() - started:.0f} s wall, "
          f"{time.process_time() - started_cpu:.0f} s CPU")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_regions",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--dump", type=Path, help="write one stop-rows CSV per tour here")
    main(parser.parse_args().dump)
