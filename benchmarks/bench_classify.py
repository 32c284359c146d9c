"""Place classification on the bundled ontology: time per ``classify`` call by object count.

Table 1, per number of objects (an office mix): nodes of the lifted network, template
compile time, a cold call, warm calls with new counts (median and p90 wall, median CPU),
a repeated identical call, sweeps and convergence. Table 2: exact against L2U on a small
loopy grounding and their largest gap (they differ: L2U treats a loop's parents as
independent); the Table-1 places are in bench_table1. docs/benchmarks.md, "classify".
"""

from __future__ import annotations

import functools
import statistics
import time
from collections.abc import Callable
from typing import Any, TypeVar

from credal.classify import Classifier
from credal.grounding import Grounder
from ontology import default_ontology, parse

SIZES = (5, 10, 100, 1000)
WARM_CALLS = 100
COLD_CALLS = 3
KINDS = ("Chair", "Table", "Monitor", "Cabinet", "Door")

SMALL = parse(
    """
    concept Environment, Object, Table, Sign, Room, Hallway
    role contains
    P(Environment) in [0.2, 0.8]
    P(Object) in [0.2, 0.8]
    P(contains) in [0.2, 0.8]
    Table sub Object
    P(Table | Object) in [0.2, 0.8]
    Sign sub Object
    P(Sign | Object) in [0.2, 0.8]
    Room equiv Environment and some contains.Table and not some contains.Sign
    Hallway equiv Environment and some contains.Sign and not some contains.Table
    """,
    source="<bench_classify small>",
)
SMALL_MIXES = ({"Table": 1}, {"Sign": 1}, {"Table": 1, "Sign": 1}, {"Table": 2, "Sign": 1})


def office(n: int, extra_chairs: int = 0) -> dict[str, int]:
    """``n`` objects in equal shares of KINDS (the remainder as chairs)."""
    counts = dict.fromkeys(KINDS, n // len(KINDS))
    counts["Chair"] += n % len(KINDS) + extra_chairs
    return counts


T = TypeVar("T")


def timed(action: Callable[[], T]) -> tuple[float, T]:
    start = time.perf_counter()
    value = action()
    return time.perf_counter() - start, value


def percentile(values: list[float], fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(fraction * (len(ordered) - 1)))]


def speed_row(n: int) -> dict[str, Any]:
    ontology = default_ontology()
    cold = [timed(lambda: Classifier(ontology).classify(office(n)))[0]
            for _ in range(COLD_CALLS)]
    classifier = Classifier(ontology)
    result = classifier.classify(office(n))
    warm, warm_cpu = [], []
    for call in range(1, WARM_CALLS + 1):  # new chair counts: never a remembered result
        cpu_start = time.process_time()
        seconds, result = timed(functools.partial(classifier.classify, office(n, call)))
        warm_cpu.append(time.process_time() - cpu_start)
        warm.append(seconds)
    repeated = [timed(lambda: classifier.classify(office(n, 1)))[0] for _ in range(WARM_CALLS)]
    compile_seconds = [
        timed(lambda: Grounder(ontology).template(classifier.grounder.classes(office(n))))[0]
        for _ in range(COLD_CALLS)
    ]
    return {
        "objects": n,
        "nodes": len(classifier.grounder.ground(office(n)).network),
        "compile ms": 1e3 * statistics.median(compile_seconds),
        "cold ms": 1e3 * statistics.median(cold),
        "warm median ms": 1e3 * statistics.median(warm),
        "warm p90 ms": 1e3 * percentile(warm, 0.9),
        "warm CPU median ms": 1e3 * statistics.median(warm_cpu),
        "repeat ms": 1e3 * statistics.median(repeated),
        "engine": result.engine,
        "sweeps": result.sweeps,
        "converged": result.converged,
    }


def gap_rows() -> list[dict[str, Any]]:
    classifier = Classifier(SMALL)
    rows = []
    for objects in SMALL_MIXES:
        exact = classifier.classify(objects, engine="exact")
        loopy = classifier.classify(objects)
        nodes = len(classifier.grounder.ground(objects, lift=False).network)
        for concept in ("Room", "Hallway"):
            (el, eu), (ll, lu) = exact.intervals[concept], loopy.intervals[concept]
            rows.append({
                "objects": ",".join(f"{k}={v}" for k, v in objects.items()),
                "nodes": nodes,
                "concept": concept,
                "exact": f"[{el:.4f}, {eu:.4f}]",
                "l2u": f"[{ll:.4f}, {lu:.4f}]",
                "gap": max(abs(el - ll), abs(eu - lu)),
            })
    return rows


def print_table(rows: list[dict[str, Any]]) -> None:
    def text(value: Any) -> str:
        return f"{value:.3f}" if isinstance(value, float) else str(value)

    columns = list(rows[0])
    widths = [max(len(c), *(len(text(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True)))
    for row in rows:
        print("  ".join(text(row[c]).rjust(w) for c, w in zip(columns, widths, strict=True)))


def main() -> None:
    print("classify() on the bundled ontology, office mixes (times in ms)")
    print_table([speed_row(n) for n in SIZES])
    print()
    print("exact vs L2U on a small loopy grounding (unlifted, exact bounds)")
    rows = gap_rows()
    print_table(rows)
    print(f"largest gap: {max(r['gap'] for r in rows):.4f}")


if __name__ == "__main__":
    main()
