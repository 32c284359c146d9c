"""L2U against pyAgrum's CNLoopyPropagation on the public UAI INTERVAL credal benchmarks.

Table 1 (no evidence): our compile time and query time (median of repeats; compile is
paid once per network and excluded from the query time), pyAgrum's makeInference time
(median; building its CredalNet excluded likewise),
the speed ratio ours / pyAgrum (below 1: we are faster) and the largest difference of
any bound; then the geometric mean of the ratios. Both run on one core: pyAgrum is told
``setNumberOfThreads(1)`` (its OpenMP threads otherwise fight for the two cores and its
times swing by 100x).
Table 2: our query time, sweeps and convergence with random hard evidence on 10% of
the variables (seeded; values drawn so that every member of the credal set gives the
evidence positive probability).

Files the reader rejects are listed with the reason and skipped. pyAgrum is a
benchmark-only extra (``pip install pyagrum``), never imported by the package.
"""

from __future__ import annotations

import functools
import itertools
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from credal.inference import L2U, InferenceError
from credal.network import CredalNetwork, Evidence, Result
from credal.readwrite import UAIFormatError, uai

REPEATS = 5
EVIDENCE_FRACTION = 0.1
SEED = 2024
AGRUM_EPSILON = 1e-10
"""pyAgrum stops at this change of its messages, like our L2U tolerance."""


def shared_dir() -> Path:
    """$CREDALMAP_SHARED, else the ``shared`` folder beside the repository."""
    configured = os.environ.get("CREDALMAP_SHARED")
    return Path(configured) if configured else Path(__file__).resolve().parents[2] / "shared"


def median_seconds(action: Callable[[], Any], repeats: int = REPEATS) -> tuple[float, Any]:
    """Median wall time of ``action`` over ``repeats`` runs, and its last return value."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        value = action()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def agrum_credal_net(network: CredalNetwork) -> Any:
    """pyAgrum's CredalNet of the network: a BN of lower and one of upper probabilities."""
    import pyagrum as gum

    def bayes_net(state_bounds: Callable[[float, float], list[float]]) -> Any:
        bn = gum.BayesNet()
        for node in network.nodes:
            bn.add(gum.LabelizedVariable(node.name, node.name, 2))
        for node in network.nodes:
            for parent in node.parent_indices:
                bn.addArc(network.nodes[parent].name, node.name)
        for node in network.nodes:
            parents = [network.nodes[p].name for p in node.parent_indices]
            rows = itertools.product((0, 1), repeat=len(parents))  # last parent fastest
            for row, states in enumerate(rows):
                lower, upper = node.rows
                bounds = state_bounds(float(lower[row]), float(upper[row]))
                bn.cpt(node.name)[dict(zip(parents, states, strict=True))] = bounds
        return bn

    # Per state x, bn_min holds the lower and bn_max the upper bound of P(X=x | u).
    credal = gum.CredalNet(
        bayes_net(lambda lo, hi: [1.0 - hi, lo]), bayes_net(lambda lo, hi: [1.0 - lo, hi])
    )
    credal.intervalToCredal()
    credal.computeBinaryCPTMinMax()
    return credal


def agrum_l2u(credal: Any, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """pyAgrum's loopy propagation without evidence: bounds of P(X=1) per node."""
    import pyagrum as gum

    engine = gum.CNLoopyPropagation(credal)
    engine.setEpsilon(AGRUM_EPSILON)
    engine.makeInference()
    lower = np.array([engine.marginalMin(name)[1] for name in names])
    upper = np.array([engine.marginalMax(name)[1] for name in names])
    return lower, upper


def root_error(network: CredalNetwork, lower: np.ndarray, upper: np.ndarray) -> float:
    """pyAgrum's own error where the answer is known exactly: a root's marginal bounds are
    its prior interval. (It is about 1e-6: pyAgrum loses precision turning intervals into
    credal-set vertices, which explains the differences of the same size elsewhere.)"""
    roots = [i for i, node in enumerate(network.nodes) if not node.parents]
    if not roots:
        return 0.0
    exact_lower = np.array([network.nodes[i].rows[0][0] for i in roots])
    exact_upper = np.array([network.nodes[i].rows[1][0] for i in roots])
    return float(max(np.abs(lower[roots] - exact_lower).max(),
                     np.abs(upper[roots] - exact_upper).max()))


def sampled_evidence(network: CredalNetwork, rng: np.random.Generator) -> Evidence:
    """Hard evidence on 10% of the nodes, values from one forward sample.

    Each sampled value has positive lower probability given the sampled parents whenever
    the row allows it, so every member of the credal set gives the evidence positive
    probability and the conditional bounds are defined.
    """
    values = np.zeros(len(network), dtype=int)
    for index, node in enumerate(network.nodes):
        row = 0
        for parent in node.parent_indices:
            row = 2 * row + int(values[parent])
        lo, hi = float(node.rows[0][row]), float(node.rows[1][row])
        if lo > 0.0 and hi < 1.0:
            values[index] = int(rng.random() < (lo + hi) / 2.0)
        else:
            values[index] = int(lo > 0.0)
    count = max(1, round(EVIDENCE_FRACTION * len(network)))
    chosen = rng.choice(len(network), size=count, replace=False)
    return Evidence(hard={int(i): int(values[i]) for i in chosen})


def load_networks(folder: Path) -> tuple[dict[str, CredalNetwork], dict[str, str]]:
    valid: dict[str, CredalNetwork] = {}
    rejected: dict[str, str] = {}
    for path in sorted(folder.glob("*.uai")):
        try:
            valid[path.stem] = uai.read(path)
        except UAIFormatError as error:
            rejected[path.stem] = f"line {error.line}: {error.message}"
    return valid, rejected


def main() -> None:
    folder = shared_dir() / "credal-benchmarks" / "uai"
    if not folder.is_dir():
        print(f"bench_uai: no benchmark folder at {folder} (set CREDALMAP_SHARED)")
        return
    networks, rejected = load_networks(folder)
    print(f"UAI INTERVAL benchmarks from {folder}: {len(networks)} valid, {len(rejected)} invalid")
    for name, reason in rejected.items():
        print(f"  skipped {name}: {reason}")
    try:
        import pyagrum as gum

        gum.setNumberOfThreads(1)
        print(f"pyAgrum {gum.__version__}, CNLoopyPropagation, epsilon {AGRUM_EPSILON}, 1 thread")
        have_agrum = True
    except ImportError:
        have_agrum = False
        print("pyAgrum is not installed (pip install pyagrum): its columns are left empty")

    print()
    print("Without evidence (times in ms; ratio = ours / pyAgrum)")
    header = f"{'network':<12} {'nodes':>5} {'compile':>8} {'L2U':>8} {'pyAgrum':>8} {'ratio':>7}"
    print(f"{header} {'max |diff|':>10} {'pyAgrum root err':>10}")
    ratios: list[float] = []
    engines: dict[str, L2U] = {}
    for name, network in networks.items():
        start = time.perf_counter()
        engines[name] = engine = L2U(network)
        compile_ms = 1000 * (time.perf_counter() - start)
        ours, result = median_seconds(engine.query)
        row = f"{name:<12} {len(network):>5} {compile_ms:>8.2f} {1000 * ours:>8.2f}"
        if not have_agrum:
            print(row)
            continue
        credal = agrum_credal_net(network)
        theirs, (lower, upper) = median_seconds(
            functools.partial(agrum_l2u, credal, network.names()))
        ratios.append(ours / theirs)
        gap = max(np.abs(lower - result.lower).max(), np.abs(upper - result.upper).max())
        print(f"{row} {1000 * theirs:>8.2f} {ours / theirs:>7.2f} {gap:>10.2e} "
              f"{root_error(network, lower, upper):>10.2e}")
    if ratios:
        print(f"geometric mean of ours / pyAgrum: {statistics.geometric_mean(ratios):.2f}")

    print()
    print(f"With hard evidence on {EVIDENCE_FRACTION:.0%} of the variables (seed {SEED})")
    print(
        f"{'network':<12} {'nodes':>5} {'observed':>8} {'L2U ms':>8} {'sweeps':>6} {'converged':>9}"
    )
    rng = np.random.default_rng(SEED)
    for name, network in networks.items():
        evidence = sampled_evidence(network, rng)
        repeats = 3
        try:
            seconds, result = median_seconds(
                functools.partial(engines[name].query, evidence), repeats)
        except InferenceError as error:
            print(f"{name:<12} {len(network):>5} {len(evidence.hard):>8}  failed: {error}")
            continue
        print(_evidence_row(name, network, evidence, seconds, result))


def _evidence_row(
    name: str, network: CredalNetwork, evidence: Evidence, seconds: float, result: Result
) -> str:
    converged = "yes" if result.converged else "NO"
    return (
        f"{name:<12} {len(network):>5} {len(evidence.hard):>8} {1000 * seconds:>8.2f} "
        f"{result.sweeps:>6} {converged:>9}"
    )


if __name__ == "__main__":
    main()
