"""The topological particle map on seeded simulated tours: full filter against the baseline.

Quality per scenario (``default``, ``hard``, ``drift``) and prior source, the full filter
against the spatial-only baseline on the same tours; replay against restoring a snapshot
(``replay``); milliseconds per step and memory per particle at 10 and 100 particles
around node 100 and node 1000, on three builds of the map (``full``, ``closed``,
``fast``; ``scale``). What each column means: docs/benchmarks.md, "mapping".
"""

from __future__ import annotations

import ctypes
import functools
import gc
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, fields, replace
from pathlib import Path

from tqdm import tqdm

from mapping.dirichlet import Interval
from mapping.filter import FilterSettings
from mapping.frame import Frame
from mapping.label_prior import PriorSource
from mapping.metrics import TourScore, score_tour
from mapping.particle import distinct_states
from mapping.sighting import Objects
from mapping.simulator import SimulationSettings, simulate_tour
from mapping.solver import SYNC_EVERY
from mapping.table_prior import table_prior
from mapping.topological_map import TopologicalMap

SEEDS = (0, 1, 2, 3, 4)
REPLAY_OBSERVATIONS = 100
PARTICLES = 20
SCENARIOS: dict[str, tuple[SimulationSettings, FilterSettings]] = {
    "default": (SimulationSettings(), FilterSettings(particles=PARTICLES)),
    "hard": (SimulationSettings(heading_drift_per_metre=0.02, false_match_rate=0.3),
             FilterSettings(particles=PARTICLES, proposals=4)),
    "drift": (SimulationSettings(heading_drift_per_metre=0.03, false_match_rate=0.3),
              FilterSettings(particles=PARTICLES, proposals=2)),
}
SCALE_PARTICLES = (10, 100)
SCALE_NODES = (100, 1000)
SCALE_WINDOW = 5 * SYNC_EVERY
"""Steps timed per cell, half before the node count and half after it: five periods of
the iSAM2 sync, whose steps cost several times the others, so that every cell's mean
holds the same share of them."""
SCALE_FULL_BUILD_NODES = 1000
"""Up to this many nodes the map is also built by the filter itself (``full``)."""
SCALE_BUDGET_SECONDS = 60.0
"""A cell's window stops early (with fewer steps timed) once it has taken this long."""
SCALE_LAPS = 40
"""Laps of the default floor plan: enough stops (about 1180) for the 1000-node window."""
CLASSIFIER_LABELS = ("Office", "Classroom", "Hallway")
CLASSIFIER_ROOMS = ("Office", "Classroom", "Office", "Classroom", "Office", "Classroom")


def credal_prior() -> Callable[[Objects], dict[str, Interval]]:
    from credal.classify import classify
    from ontology import default_ontology

    ontology = default_ontology()

    def prior_of(objects: Objects) -> dict[str, Interval]:
        intervals = classify(ontology, objects).intervals
        return {label: intervals[label] for label in CLASSIFIER_LABELS}

    return prior_of


def run(scenario: str, prior_name: str) -> None:
    simulation, settings = SCENARIOS[scenario]
    prior_of: PriorSource
    if prior_name == "table":
        prior_of, labels = table_prior, None
    else:
        prior_of, labels = credal_prior(), CLASSIFIER_LABELS
        simulation = replace(simulation, rooms=CLASSIFIER_ROOMS)
    print(f"-- scenario {scenario}, prior {prior_name}, {settings.particles} particles, "
          f"{settings.proposals} proposals/step")
    header = ("variant", "seed", "stops", "mass", "topo", "jacc", "label", "ate", "odo",
              "ms/step")
    print("  ".join(f"{h:>8}" for h in header))
    totals: dict[str, list[TourScore]] = {"full": [], "baseline": []}
    for seed in SEEDS:
        tour = simulate_tour(seed, simulation)
        for variant, semantic in (("full", True), ("baseline", False)):
            score = score_tour(tour.frames, labels or tour.labels, prior_of, settings,
                               seed=0, semantic=semantic)
            totals[variant].append(score)
            print(_row(variant, str(seed), len(tour.frames), score))
    for variant, scores in totals.items():
        mean = TourScore(*(statistics.fmean(getattr(s, f.name) for s in scores)
                           for f in fields(TourScore)))
        print(_row(variant, "mean", 0, mean))


def _row(variant: str, seed: str, stops: int, s: TourScore) -> str:
    cells = [variant, seed, str(stops or ""), f"{s.mass_on_true_topology:.3f}",
             f"{s.topological_accuracy:.3f}", f"{s.region_jaccard:.3f}",
             f"{s.label_accuracy:.3f}", f"{s.ate:.2f}", f"{s.odometry_ate:.2f}",
             f"{1000 * s.seconds_per_step:.0f}"]
    return "  ".join(f"{c:>8}" for c in cells)


def replay() -> None:
    tour = simulate_tour(1, SimulationSettings(laps=4))
    frames = tour.frames[:REPLAY_OBSERVATIONS]
    topological_map = TopologicalMap(tour.labels, table_prior, seed=0,
                                     settings=FilterSettings(particles=PARTICLES))
    start = time.perf_counter()
    for frame in frames:
        topological_map.observe(frame.odometry, frame.objects, frame.relative)
        topological_map.regions()
    replayed = time.perf_counter() - start
    start = time.perf_counter()
    data = topological_map.snapshot()
    written = time.perf_counter() - start
    start = time.perf_counter()
    TopologicalMap.restore(data, tour.labels, table_prior)
    restored = time.perf_counter() - start
    print(f"-- replay of {len(frames)} observations, {PARTICLES} particles: "
          f"{replayed:.2f} s ({1000 * replayed / len(frames):.0f} ms each), "
          f"{len(topological_map.loop_closures())} loop closures")
    print(f"-- snapshot {len(data) / 1e6:.2f} MB written in {1000 * written:.0f} ms, "
          f"restored in {1000 * restored:.0f} ms")


def scale() -> None:
    tour = simulate_tour(0, SimulationSettings(laps=SCALE_LAPS))
    settings = FilterSettings()
    print(f"-- scale: ms per step for the {SCALE_WINDOW} steps around node n of a "
          f"{len(tour.frames)}-stop tour ({settings.proposals} proposals/step); build "
          "'full': the filter itself up to the window; 'closed': 1 particle with proposals, "
          "copied N times; 'fast': 1 particle without proposals (no loop closures before "
          "the window), copied N times")
    header = ("particles", "nodes", "build", "steps", "mean ms", "max ms", "cpu ms",
              "states", "max states", "cpu ms/state", "KB/copy", "KB/particle", "RSS MB")
    print("  ".join(f"{h:>11}" for h in header))
    singles: dict[tuple[int, str], bytes] = {}  # one-particle snapshots, built once
    for particles in SCALE_PARTICLES:
        for nodes in SCALE_NODES:
            builds = ("full",) if nodes <= SCALE_FULL_BUILD_NODES else ()
            for build in (*builds, "closed", "fast"):
                cell = replace(settings, particles=particles)
                start = nodes - SCALE_WINDOW // 2
                make: Callable[[], TopologicalMap]
                if build == "full":
                    make = functools.partial(_built, tour.frames[:start], tour.labels, cell)
                else:
                    if (nodes, build) not in singles:
                        singles[nodes, build] = _single(tour.frames[:start], tour.labels,
                                                        cell, build == "closed")
                    make = functools.partial(_copied, singles[nodes, build], tour.labels, cell)
                print(_scale_row(make, tour.frames[start:start + SCALE_WINDOW], nodes, build),
                      flush=True)
    print(f"   target: 100 particles x 1000 nodes <= 50 ms mean per step on one core; a "
          f"cell with fewer than {SCALE_WINDOW} steps hit its {SCALE_BUDGET_SECONDS:.0f} s "
          "budget; cpu ms: process CPU time per step (gtsam may use a second thread); "
          "states: distinct map states the particles hold when a step begins (each has its "
          "own pose solver), mean and largest; cpu ms/state: "
          "CPU time per state a step advanced; KB/copy: heap (Python and gtsam, glibc mallinfo2) "
          "per independent Particle.copy(); KB/particle: heap the map frees when dropped "
          "after the window (everything the filter holds), per particle")


def _scale_row(make_map: Callable[[], TopologicalMap], window: tuple[Frame, ...],
               nodes: int, build: str) -> str:
    """Time the steps of ``window`` on a map ``make_map`` makes (until the budget runs
    out), then measure what the map holds by dropping it; one row."""
    topological_map = make_map()
    particles = len(topological_map.particles)
    durations: list[float] = []
    cpu: list[float] = []
    states: list[int] = []
    window_start = time.perf_counter()
    for frame in window:
        states.append(len(distinct_states(topological_map.particles)))
        began, began_cpu = time.perf_counter(), time.process_time()
        topological_map.observe_frame(frame)
        durations.append(time.perf_counter() - began)
        cpu.append(time.process_time() - began_cpu)
        if time.perf_counter() - window_start > SCALE_BUDGET_SECONDS:
            break
    per_copy = _heap_per_copy(topological_map)
    _settle(topological_map)
    rss, before = _rss(), _heap_bytes()
    del topological_map
    gc.collect()
    held = before - _heap_bytes()
    cells = [str(particles), str(nodes), build, str(len(durations)),
             f"{1000 * statistics.fmean(durations):.1f}", f"{1000 * max(durations):.1f}",
             f"{1000 * statistics.fmean(cpu):.1f}", f"{statistics.fmean(states):.1f}",
             str(max(states)), f"{1000 * sum(cpu) / sum(states):.1f}",
             f"{per_copy / 1e3:.1f}",
             f"{held / particles / 1e3:.1f}", f"{rss / 1e6:.0f}"]
    return "  ".join(f"{c:>11}" for c in cells)


def _built(frames: tuple[Frame, ...], labels: tuple[str, ...],
           settings: FilterSettings) -> TopologicalMap:
    """The map of ``frames`` built step by step (the "full" build)."""
    built = TopologicalMap(labels, table_prior, seed=0, settings=settings)
    for frame in tqdm(frames, leave=False, file=sys.stderr,
                      desc=f"building {settings.particles} x {len(frames)} (full)"):
        built.observe_frame(frame)
    return built


def _single(frames: tuple[Frame, ...], labels: tuple[str, ...], settings: FilterSettings,
            proposals: bool) -> bytes:
    """The snapshot of a one-particle map after ``frames``, with the settings' proposals
    or without any."""
    single = TopologicalMap(labels, table_prior, seed=0, settings=replace(
        settings, particles=1, proposals=settings.proposals if proposals else 0))
    for frame in frames:
        single.observe_frame(frame)
    return single.snapshot()


def _copied(snapshot: bytes, labels: tuple[str, ...],
            settings: FilterSettings) -> TopologicalMap:
    """The one-particle map of ``snapshot`` with its particle copied
    ``settings.particles`` times (through the snapshot JSON), restored under ``settings``."""
    document = json.loads(snapshot)
    document["settings"] = asdict(settings)
    document["particles"] = document["particles"] * settings.particles
    return TopologicalMap.restore(json.dumps(document).encode(), labels, table_prior)


class _MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in (
        "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
        "fordblks", "keepcost")]


def _heap_bytes() -> int:
    """Bytes malloc has handed out and not got back (glibc ``mallinfo2``): Python's
    objects and gtsam's native memory alike, and unlike RSS not hidden by the reuse of
    memory freed earlier."""
    mallinfo2 = ctypes.CDLL(None).mallinfo2
    mallinfo2.restype = _MallInfo2
    info = mallinfo2()
    return int(info.uordblks + info.hblkhd)


def _heap_per_copy(topological_map: TopologicalMap, copies: int = 50) -> float:
    """Heap bytes one more independent ``Particle.copy()`` costs (lists, Dirichlets and
    its own iSAM2: what resampling made before particles shared states), copying the
    map's particles in turn."""
    _settle(topological_map)
    before = _heap_bytes()
    extra = [topological_map.particles[i % len(topological_map.particles)].copy()
             for i in range(copies)]
    grown = _heap_bytes() - before
    del extra
    return grown / copies


def _settle(topological_map: TopologicalMap) -> None:
    """Make the lazy states' solvers (``mapping.particle``) and collect garbage, so that
    no memory is allocated or freed for them while a measurement runs."""
    made = [(state.gaussian.poses(), state.gaussian.marginals)
            for state in distinct_states(topological_map.particles)]
    del made
    gc.collect()


def _rss() -> int:
    """Resident set size of this process in bytes (Linux ``/proc``)."""
    resident_pages = int(Path("/proc/self/statm").read_text().split()[1])
    return resident_pages * os.sysconf("SC_PAGE_SIZE")


def main() -> None:
    replay()
    scale()
    for scenario in SCENARIOS:
        for prior_name in ("table", "credal"):
            run(scenario, prior_name)


if __name__ == "__main__":
    main()
