"""Language on simulated floors: label accuracy without/with language, entropy per answer.

Seeded layouts, noisy label distributions and a scripted person
(``mapping.language.speaker``). Table 1: label accuracy without language, with
descriptions, with up to 3 answers each, with allocentric descriptions only. Table 2:
grounding entropy after 0-3 answers. Table 3: the dialogue on a map off by ``DRIFT``
metres, stale and regrounded (docs/benchmarks.md, "language").
"""

from __future__ import annotations

import time

import numpy as np

from mapping.language.speaker import SessionResult, scripted_session, simulated_layout

SEEDS = range(30)
DRIFTS = (2.0, 4.0)


def run(questions: int, **options: float) -> list[SessionResult]:
    return [scripted_session(simulated_layout(seed), seed, questions=questions, **options)
            for seed in SEEDS]


def mean(results: list[SessionResult], field: str) -> float:
    return float(np.mean([getattr(result, field) for result in results]))


def main() -> None:
    started = time.perf_counter()
    described, answered = run(0), run(3)
    allocentric = run(0, egocentric_rate=0.0)
    print(f"{len(SEEDS)} seeded layouts, {len(simulated_layout(0).truth)} regions each")
    print(f"{'label accuracy':<38}{'value':>8}")
    print(f"{'without language':<38}{mean(described, 'accuracy_without'):>8.3f}")
    print(f"{'with descriptions':<38}{mean(described, 'accuracy_with'):>8.3f}")
    print(f"{'with descriptions + <=3 answers':<38}{mean(answered, 'accuracy_with'):>8.3f}")
    print(f"{'allocentric descriptions only':<38}{mean(allocentric, 'accuracy_with'):>8.3f}")
    print()
    traces = np.array([trace for result in answered for trace in result.entropies])
    print(f"grounding entropy (bits) over {len(traces)} allocentric descriptions")
    print(f"{'answers':<10}{'mean':>8}{'median':>8}")
    for k in range(traces.shape[1]):
        print(f"{k:<10}{traces[:, k].mean():>8.3f}{np.median(traces[:, k]):>8.3f}")
    print(f"P(true room): {mean(described, 'true_region_with'):.3f} after the description, "
          f"{mean(answered, 'true_region_with'):.3f} after the answers")
    print()
    print(f"{'drift (m)':<10}{'acc stale':>10}{'acc reground':>14}"
          f"{'P(true) stale':>15}{'P(true) reground':>18}")
    for drift in DRIFTS:
        drifted = run(0, drift=drift)
        print(f"{drift:<10.1f}{mean(drifted, 'accuracy_stale'):>10.3f}"
              f"{mean(drifted, 'accuracy_with'):>14.3f}{mean(drifted, 'true_region_stale'):>15.3f}"
              f"{mean(drifted, 'true_region_with'):>18.3f}")
    print(f"({time.perf_counter() - started:.1f} s)")


if __name__ == "__main__":
    main()
