"""L2U against pyAgrum's CNLoopyPropagation on the public UAI INTERVAL credal benchmarks.

Every readable network, under three kinds of evidence: none; hard evidence on 10% of the
variables (values from one forward sample, so that every member of the credal set gives
them positive probability); soft evidence on 10% of the variables (likelihood-ratio
intervals within [0.2, 5]). pyAgrum's loopy propagation takes hard evidence only, so on
its side a soft observation is what it means: a virtual child observed true whose rows
give the same likelihood-ratio interval (P(E | X=1) / P(E | X=0) in [a, b]).

Two timings per network and kind of evidence, each side by side in this process, as the
median CPU time of repeated runs (both on one core: pyAgrum is told
``setNumberOfThreads(1)``; its OpenMP threads otherwise fight for the cores):
- query: ``query`` on a compiled L2U engine (evidence in, bounds of every node out)
  against ``makeInference`` on an engine over an already built CredalNet with the
  evidence already set (creating that engine, setting the evidence and reading the
  marginals are left out on pyAgrum's side only);
- end to end, from the network in memory, each in its own form, to the bounds of every
  node: our compile and query against building pyAgrum's CredalNet from its two
  BayesNets of lower and upper probabilities (``intervalToCredal``,
  ``computeBinaryCPTMinMax``: the documented way for intervals), its engine, the
  evidence, ``makeInference`` and reading every node's ``marginalMin`` and
  ``marginalMax`` (building those BayesNets from our network is left out).
A ratio is ours / pyAgrum (below 1: we are faster); each column ends with the geometric
mean of its ratios. The compiled kernels' start-up (importing numba and loading their
machine code from its cache, or compiling it on a machine's first run) is paid once per
process and printed apart; no timing contains it.
Without evidence the tables also print the largest difference of any bound between the
two engines and pyAgrum's own error on root nodes. With evidence pyAgrum's bounds are
known to stray from the exact ones (up to 0.39 on small networks), so only times compare.

Files the reader rejects are listed with the reason and skipped; files read with repairs
are listed with them. pyAgrum is a benchmark-only extra (``pip install pyagrum``), never
imported by the package.
"""

from __future__ import annotations

import os
import statistics
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from credal.inference import L2U, InferenceError
from credal.network import CredalNetwork, Evidence, Result
from credal.readwrite import UAIFormatError, uai

EVIDENCE_FRACTION = 0.1
SOFT_RATIOS = (0.2, 5.0)
SEED = 2024
AGRUM_EPSILON = 1e-10
"""pyAgrum stops at this change of its messages, like our L2U tolerance."""
MIN_REPEATS = 3
MAX_REPEATS = 50
BUDGET = 0.3
"""CPU seconds spent on repeats of one timing (at least MIN_REPEATS runs)."""


def shared_dir() -> Path:
    """$CREDALMAP_SHARED, else the ``shared`` folder beside the repository."""
    configured = os.environ.get("CREDALMAP_SHARED")
    return Path(configured) if configured else Path(__file__).resolve().parents[2] / "shared"


def cpu_seconds(action: Callable[..., object], prepare: Callable[[], Any] | None = None
                ) -> float:
    """Median CPU time of ``action`` (given what ``prepare`` returns, untimed, if any)."""
    times: list[float] = []
    while len(times) < MIN_REPEATS or (len(times) < MAX_REPEATS and sum(times) < BUDGET):
        argument = prepare() if prepare else None
        start = time.process_time()
        action(argument) if prepare else action()
        times.append(time.process_time() - start)
    return statistics.median(times)


def agrum_bayes_nets(network: CredalNetwork) -> tuple[Any, Any]:
    """The network in pyAgrum's form: a BayesNet of lower and one of upper probabilities
    (each CPT filled in one call)."""
    import pyagrum as gum

    def bayes_net(state_bounds: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Any:
        bn = gum.BayesNet()
        for node in network.nodes:
            bn.add(gum.LabelizedVariable(node.name, node.name, 2))
        for node in network.nodes:
            for parent in node.parent_indices:
                bn.addArc(network.nodes[parent].name, node.name)
        for node in network.nodes:
            parents = [network.nodes[p].name for p in node.parent_indices]
            # axes: the parents in order (rows are row-major, the last fastest), the state
            table = state_bounds(*node.rows).reshape((2,) * (len(parents) + 1))
            cpt = bn.cpt(node.name)
            axis = {name: position for position, name in enumerate([*parents, node.name])}
            # pyAgrum's flat order runs its first variable (the child) fastest
            order = [axis[name] for name in reversed(cpt.names)]
            cpt.fillWith(table.transpose(order).ravel().tolist())
        return bn

    # Per state x, bn_min holds the lower and bn_max the upper bound of P(X=x | u).
    return (
        bayes_net(lambda lo, hi: np.stack((1.0 - hi, lo), axis=-1)),
        bayes_net(lambda lo, hi: np.stack((1.0 - lo, hi), axis=-1)),
    )


def agrum_credal_net(bayes_nets: tuple[Any, Any]) -> Any:
    """pyAgrum's CredalNet of the two BayesNets, the documented way for intervals."""
    import pyagrum as gum

    credal = gum.CredalNet(*bayes_nets)
    credal.intervalToCredal()
    credal.computeBinaryCPTMinMax()
    return credal


def agrum_engine(credal: Any, observed: dict[str, int]) -> Any:
    """pyAgrum's loopy propagation over ``credal``, with hard evidence set, not yet run."""
    import pyagrum as gum

    engine = gum.CNLoopyPropagation(credal)
    engine.setEpsilon(AGRUM_EPSILON)
    if observed:
        engine.setEvidence(observed)
    return engine


def agrum_marginals(engine: Any, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    lower = np.array([engine.marginalMin(name)[1] for name in names])
    upper = np.array([engine.marginalMax(name)[1] for name in names])
    return lower, upper


@dataclass(frozen=True)
class AgrumQuestion:
    """The same question for pyAgrum: its network (with a virtual child per soft
    observation) as its two BayesNets, and its hard evidence by node name."""

    names: list[str]
    bayes_nets: tuple[Any, Any]
    observed: dict[str, int]

    def answer(self) -> tuple[np.ndarray, np.ndarray]:
        """End to end: CredalNet, engine, evidence, inference, every node's bounds."""
        engine = agrum_engine(agrum_credal_net(self.bayes_nets), self.observed)
        engine.makeInference()
        return agrum_marginals(engine, self.names)


def agrum_question(network: CredalNetwork, evidence: Evidence) -> AgrumQuestion:
    """Soft evidence [a, b] on X as a child E of X observed true, with P(E=1 | X=0) = c
    and P(E=1 | X=1) in [c a, c b]: its λ message to X is exactly [a, b]."""
    names = network.names()
    observed = {names[int(node)]: int(value) for node, value in evidence.hard.items()}
    if not evidence.soft:
        return AgrumQuestion(names, agrum_bayes_nets(network), observed)
    extended = CredalNetwork()
    for node in network.nodes:
        extended.add_cpt(node.name, node.parent_indices, *node.rows)
    for index, (a, b) in evidence.soft.items():
        c = 1.0 / max(1.0, b)
        name = f"soft evidence on {names[int(index)]}"
        extended.add_cpt(name, [int(index)], [c, c * a], [c, c * b])
        observed[name] = 1
    return AgrumQuestion(extended.names(), agrum_bayes_nets(extended), observed)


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
        lower, upper = node.rows
        lo, hi = float(lower[row]), float(upper[row])
        if lo > 0.0 and hi < 1.0:
            values[index] = int(rng.random() < (lo + hi) / 2.0)
        else:
            values[index] = int(lo > 0.0)
    chosen = rng.choice(len(network), size=_evidence_count(network), replace=False)
    return Evidence(hard={int(i): int(values[i]) for i in chosen})


def sampled_soft_evidence(network: CredalNetwork, rng: np.random.Generator) -> Evidence:
    """Likelihood-ratio intervals [a, b] within SOFT_RATIOS on 10% of the nodes."""
    chosen = rng.choice(len(network), size=_evidence_count(network), replace=False)
    ratios = np.sort(rng.uniform(*SOFT_RATIOS, size=(chosen.size, 2)), axis=1)
    pairs = zip(chosen, ratios, strict=True)
    return Evidence(soft={int(i): (float(a), float(b)) for i, (a, b) in pairs})


def _evidence_count(network: CredalNetwork) -> int:
    return max(1, round(EVIDENCE_FRACTION * len(network)))


def load_networks(
    folder: Path,
) -> tuple[dict[str, CredalNetwork], dict[str, str], dict[str, list[str]]]:
    """Readable networks, rejected files with the reason, and the repairs of each file."""
    valid: dict[str, CredalNetwork] = {}
    rejected: dict[str, str] = {}
    repaired: dict[str, list[str]] = {}
    for path in sorted(folder.glob("*.uai")):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", uai.UAIFormatWarning)
            try:
                valid[path.stem] = uai.read(path)
            except UAIFormatError as error:
                rejected[path.stem] = f"line {error.line}: {error.message}"
        notes = [w.message.message for w in caught if isinstance(w.message, uai.UAIFormatWarning)]
        if notes:
            repaired[path.stem] = notes
    return valid, rejected, repaired


def start_kernels() -> str:
    """Run the compiled kernels once, so that no timing contains their start-up; says
    how long it took and whether numba compiled them or loaded them from its cache."""
    from credal.inference import kernels

    network = CredalNetwork()
    network.add_cpt("A", [], [0.3], [0.6])
    network.add_cpt("B", [0], [0.1, 0.7], [0.4, 0.9])
    start = time.perf_counter()
    engine = L2U(network)
    engine.query()
    engine.query(Evidence({"B": 1}))
    seconds = time.perf_counter() - start
    hits = sum(kernels.propagate.stats.cache_hits.values())
    how = "loaded from numba's cache" if hits else "compiled by numba (cached for later runs)"
    return f"L2U kernels: {seconds:.2f} s to start (numba imported, machine code {how})"


@dataclass(frozen=True)
class Row:
    """One network under one kind of evidence: the four timings and what came out."""

    name: str
    nodes: int
    ours_query: float
    agrum_query: float
    ours_total: float
    agrum_total: float
    result: Result
    agrum_bounds: tuple[np.ndarray, np.ndarray]

    def ratios(self) -> tuple[float, float]:
        return self.ours_query / self.agrum_query, self.ours_total / self.agrum_total


def measure(name: str, network: CredalNetwork, evidence: Evidence) -> Row:
    """Both engines on one question, each timing as described in the module text."""
    engine = L2U(network)
    result = engine.query(evidence)
    ours_query = cpu_seconds(lambda: engine.query(evidence))
    ours_total = cpu_seconds(lambda: L2U(network).query(evidence))
    question = agrum_question(network, evidence)
    credal = agrum_credal_net(question.bayes_nets)
    agrum_query = cpu_seconds(
        lambda built: built.makeInference(), lambda: agrum_engine(credal, question.observed)
    )
    agrum_total = cpu_seconds(question.answer)
    lower, upper = question.answer()
    size = len(network)  # virtual children come last
    return Row(name, size, ours_query, agrum_query, ours_total, agrum_total, result,
               (lower[:size], upper[:size]))


def print_table(title: str, rows: list[Row], networks: dict[str, CredalNetwork]) -> None:
    print()
    print(title)
    print(f"{'':<12} {'':>5} | {'query (ms)':^26} | {'end to end (ms)':^26} |")
    header = (
        f"{'network':<12} {'nodes':>5} | {'L2U':>8} {'pyAgrum':>9} {'ratio':>7} | "
        f"{'L2U':>8} {'pyAgrum':>9} {'ratio':>7} | {'sweeps':>6} {'conv':>4}"
    )
    precise = title.startswith("Without")
    print(header + (f" {'max |diff|':>10} {'pyAgrum root err':>16}" if precise else ""))
    for row in rows:
        query, total = row.ratios()
        line = (
            f"{row.name:<12} {row.nodes:>5} | {1000 * row.ours_query:>8.3f} "
            f"{1000 * row.agrum_query:>9.3f} {query:>7.3f} | {1000 * row.ours_total:>8.3f} "
            f"{1000 * row.agrum_total:>9.3f} {total:>7.3f} | {row.result.sweeps:>6} "
            f"{'yes' if row.result.converged else 'NO':>4}"
        )
        if precise:
            lower, upper = row.agrum_bounds
            gap = max(np.abs(lower - row.result.lower).max(),
                      np.abs(upper - row.result.upper).max())
            line += f" {gap:>10.2e} {root_error(networks[row.name], lower, upper):>16.2e}"
        print(line, flush=True)
    print(summary(title.split(" (")[0], rows))


def summary(what: str, rows: list[Row]) -> str:
    if not rows:
        return f"{what}: no network answered"
    query = statistics.geometric_mean([row.ratios()[0] for row in rows])
    total = statistics.geometric_mean([row.ratios()[1] for row in rows])
    return (
        f"{what}: geometric mean of ours / pyAgrum over {len(rows)} networks: "
        f"query {query:.3f}, end to end {total:.3f}"
    )


def main() -> None:
    folder = shared_dir() / "credal-benchmarks" / "uai"
    if not folder.is_dir():
        print(f"bench_uai: no benchmark folder at {folder} (set CREDALMAP_SHARED)")
        return
    networks, rejected, repaired = load_networks(folder)
    print(f"UAI INTERVAL benchmarks from {folder}: {len(networks)} readable, "
          f"{len(rejected)} refused")
    for name, reason in rejected.items():
        print(f"  refused {name}: {reason}")
    for name, notes in repaired.items():
        print(f"  read {name} with {len(notes)} repairs, e.g. {notes[0]}")
    try:
        import pyagrum as gum
    except ImportError:
        print("pyAgrum is not installed (pip install pyagrum): nothing to compare with")
        return
    gum.setNumberOfThreads(1)
    print(f"pyAgrum {gum.__version__}, CNLoopyPropagation, epsilon {AGRUM_EPSILON}, 1 thread")
    print(start_kernels())

    rng = np.random.default_rng(SEED)
    kinds: list[tuple[str, Callable[[CredalNetwork], Evidence]]] = [
        ("Without evidence", lambda network: Evidence()),
        (f"Hard evidence on {EVIDENCE_FRACTION:.0%} of the variables",
         lambda network: sampled_evidence(network, rng)),
        (f"Soft evidence (likelihood ratios in {list(SOFT_RATIOS)}) on "
         f"{EVIDENCE_FRACTION:.0%} of the variables",
         lambda network: sampled_soft_evidence(network, rng)),
    ]
    summaries = []
    for title, evidence_for in kinds:
        rows = []
        for name, network in networks.items():
            evidence = evidence_for(network)
            try:
                rows.append(measure(name, network, evidence))
            except InferenceError as error:
                print(f"{name:<12} {len(network):>5}  failed: {error}")
        print_table(f"{title} (CPU time; ratio = ours / pyAgrum, seed {SEED})", rows, networks)
        summaries.append(summary(title, rows))
    print()
    print("Summary")
    for line in summaries:
        print(f"  {line}")


if __name__ == "__main__":
    main()
