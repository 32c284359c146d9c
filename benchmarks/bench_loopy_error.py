"""How far L2U is from exact inference on small random loopy networks.

L2U treats the parents of a loopy node as independent, so its intervals differ from the
exact ones (they can be wider or narrower). This prints, for ~50 random loopy networks
with random hard and soft evidence, the largest and mean absolute error of the interval
endpoints over all nodes, and the sweeps L2U needed. Run: python -m benchmarks.bench_loopy_error
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from credal.inference import L2U, Exact, ImpossibleEvidenceError
from credal.inference.dispatch import exact_is_cheap
from tests.support.credal_random import random_evidence, random_loopy


def measure(networks: int, seed: int) -> list[dict[str, float]]:
    """One row per network: size, error figures, sweeps and whether L2U converged."""
    rng = np.random.default_rng(seed)
    rows: list[dict[str, float]] = []
    while len(rows) < networks:
        network = random_loopy(rng, int(rng.integers(5, 9)), 3, gate_share=0.2)
        evidence = random_evidence(rng, network, int(rng.integers(1, 3)), int(rng.integers(0, 2)))
        if not exact_is_cheap(network, evidence):
            continue
        try:
            exact = Exact(network).query(evidence)
        except ImpossibleEvidenceError:
            continue
        start = time.perf_counter()
        l2u = L2U(network).query(evidence)
        elapsed = time.perf_counter() - start
        error = np.abs(np.concatenate((l2u.lower - exact.lower, l2u.upper - exact.upper)))
        rows.append(
            {
                "nodes": len(network),
                "max": float(error.max()),
                "mean": float(error.mean()),
                "sweeps": l2u.sweeps,
                "converged": l2u.converged,
                "ms": 1000 * elapsed,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the table; ``argv`` holds this benchmark's own options (none when run by
    ``python -m benchmarks``, whose command line names the benchmarks)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--networks", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv or [])
    rows = measure(args.networks, args.seed)
    print(f"{'net':>4} {'nodes':>5} {'max err':>9} {'mean err':>9} {'sweeps':>6} {'ms':>7}")
    for i, row in enumerate(rows):
        flag = "" if row["converged"] else "  (not converged)"
        print(
            f"{i:4d} {row['nodes']:5d} {row['max']:9.4f} {row['mean']:9.4f} "
            f"{row['sweeps']:6d} {row['ms']:7.2f}{flag}"
        )
    worst = np.array([r["max"] for r in rows])
    means = np.array([r["mean"] for r in rows])
    print(
        f"L2U vs exact over {len(rows)} loopy networks: max error {worst.max():.4f}, "
        f"mean of per-network max {worst.mean():.4f}, mean error {means.mean():.4f}, "
        f"exact (< 1e-9) on {int((worst < 1e-9).sum())}, "
        f"converged {sum(r['converged'] for r in rows)}/{len(rows)}"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
