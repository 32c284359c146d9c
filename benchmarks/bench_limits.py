"""What the limits cost and what they save: the grounding budget against CPU time, and
hostile requests against a real server.

1. In process, per family of requests: the bound of ``credal.grounding.cost`` and the CPU
   time of a cold classification (each request new, so it compiles), whether the default
   budget accepts it, and the CPU per bounded node. The tuning families (deep nesting,
   wide disjunctions of distinct restrictions, many distinct soft detections) set the
   budget; a held-out family of random expressions over random objects is reported apart.
   The claim: the costliest accepted request stays under a second of CPU.
2. Over HTTP, a real ``credalmap serve`` with the sample map: the issue's hostile
   requests, each answered with its status, the wall time and the server's CPU time spent
   on it, and the server's peak memory after all of them.
"""

from __future__ import annotations

import itertools
import random
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import httpx

from api.service.limits import Limits
from credal.classify import classification_cost, classify, classify_concepts
from credal.grounding import Objects
from credal.objects import ObjectEvidence
from ontology import default_ontology, parse_concept
from ontology.printer import format_concept
from ontology.syntax import And, Concept, ConceptName, Exists, Forall, Not, Or
from tests.support.api_server import Server, cpu_seconds

BUDGET = Limits().max_grounding_nodes
LABELS = ("Chair", "Table", "Monitor", "Cabinet", "Door", "Board", "Sign", "Printer",
          "Extinguisher", "Switchbox")
EVERY_LABEL = {label: 1 for label in LABELS}


@dataclass(frozen=True)
class Request:
    family: str
    size: int
    objects: Objects
    concept: Concept | None


@dataclass(frozen=True)
class Measured:
    request: Request
    bound: int
    cpu_s: float

    @property
    def accepted(self) -> bool:
        return self.bound <= BUDGET


def nested() -> Iterator[Request]:
    for k in (2, 4, 8, 12, 16):
        yield Request("nested", k, EVERY_LABEL, parse_concept("not some near." * k + "Chair"))


def wide() -> Iterator[Request]:
    pairs = list(itertools.permutations(LABELS, 2))
    for k in (5, 10, 20, 30, 40, 60):
        text = " or ".join(f"some near.only near.({a} or {b})" for a, b in pairs[:k])
        yield Request("wide", k, EVERY_LABEL, parse_concept(text))


def soft() -> Iterator[Request]:
    for m in (5, 10, 20, 40, 60, 100):
        yield Request("soft", m, [ObjectEvidence(LABELS[k % 10], (1 + k / 100, 9.0))
                                  for k in range(m)], None)


def random_concept(rng: random.Random, depth: int) -> Concept:
    if depth == 0 or rng.random() < 0.2:
        return ConceptName(rng.choice(LABELS + ("Room", "Office", "Hallway")))
    kind = rng.choice(["and", "or", "not", "some", "only"])
    if kind in ("and", "or"):
        operands = tuple(random_concept(rng, depth - 1) for _ in range(rng.randint(2, 3)))
        return And(operands) if kind == "and" else Or(operands)
    if kind == "not":
        return Not(random_concept(rng, depth - 1))
    role = rng.choice(["near", "contains"])
    filler = random_concept(rng, depth - 1)
    return Exists(role, filler) if kind == "some" else Forall(role, filler)


def held_out(seeds: range = range(1000, 1030)) -> Iterator[Request]:
    for seed in seeds:
        rng = random.Random(seed)
        concept = random_concept(rng, rng.randint(2, 7))
        objects = [ObjectEvidence(rng.choice(LABELS),
                                  (1 + rng.random(), 3.0) if rng.random() < 0.5 else None)
                   for _ in range(rng.randint(1, 30))]
        yield Request("held-out", len(format_concept(concept)), objects, concept)


def measure(request: Request) -> Measured:
    ontology = default_ontology()
    # Every request of a run is new (its expression or its evidence shape), so it compiles.
    asked = None if request.concept is None else {"q": request.concept}
    bound = classification_cost(ontology, request.objects, asked).nodes
    start = time.process_time()
    if asked is None:
        classify(ontology, request.objects)
    else:
        classify_concepts(ontology, request.objects, asked)
    return Measured(request, bound, time.process_time() - start)


def budget_table(families: dict[str, Callable[[], Iterator[Request]]]) -> list[Measured]:
    print(f"grounding budget max_grounding_nodes={BUDGET}: bound and CPU of a cold request")
    print(f"{'family':10s} {'size':>5s} {'bound':>7s} {'accepted':>8s} {'cpu s':>7s} "
          f"{'us/node':>8s}")
    measured = []
    for family, requests in families.items():
        for request in requests():
            m = measure(request)
            measured.append(m)
            verdict = "yes" if m.accepted else "no"
            print(f"{family:10s} {request.size:5d} {m.bound:7d} {verdict:>8s} "
                  f"{m.cpu_s:7.3f} {1e6 * m.cpu_s / m.bound:8.1f}", flush=True)
    return measured


def summary(name: str, measured: list[Measured]) -> None:
    accepted = [m for m in measured if m.accepted]
    costliest = max(accepted, key=lambda m: m.cpu_s)
    per_node = statistics.median(1e6 * m.cpu_s / m.bound for m in measured)
    print(f"{name}: {len(accepted)}/{len(measured)} accepted; costliest accepted "
          f"{costliest.cpu_s:.3f} s CPU ({costliest.request.family} {costliest.request.size}, "
          f"bound {costliest.bound}); median {per_node:.1f} us per bounded node; "
          f"under a second: {'met' if costliest.cpu_s < 1.0 else 'NOT met'}")


HOSTILE_QUERIES = [
    ("query, count 999999999", "P(Office|objects Chair=999999999)"),
    ("query, count 10000000", "P(Office|objects Chair=10000000)"),
    ("query, 330 nested not", "P(" + "not " * 330 + "Office|region 1)"),
    ("query, 140 x 'not some near.'", "P(" + "not some near." * 140 + "Chair|region 3)"),
    ("query, 40 distinct restrictions",
     "P(" + " or ".join(f"some near.only near.({a} or {b})"
                        for a, b in list(itertools.permutations(LABELS, 2))[:40])
     + "|objects " + ",".join(f"{label}=1" for label in LABELS) + ")"),
]
DISTINCT_DETECTIONS = {"detections": [{"label": LABELS[k % 10], "likelihood": [1 + k / 1000, 5.0]}
                                      for k in range(1000)]}


def hostile_table() -> None:
    print("\nhostile requests against a real server (the sample map)")
    print(f"{'request':36s} {'status':>6s} {'wall ms':>8s} {'server cpu ms':>13s}")
    with tempfile.TemporaryDirectory() as folder:
        server = Server(Path(folder) / "data", sample=True).start()
        try:
            assert server.process is not None
            pid = server.process.pid
            server.client.get("/query", params={"q": "P(Office|region 3)"})  # warm
            sends: list[tuple[str, Callable[[], httpx.Response]]] = [
                (name, partial(server.client.get, "/query", params={"q": text}))
                for name, text in HOSTILE_QUERIES]
            sends.append(("classify, 1000 distinct detections",
                          partial(server.client.post, "/classify", json=DISTINCT_DETECTIONS)))
            for name, send in sends:
                before, start = cpu_seconds(pid), time.perf_counter()
                answer = send()
                wall = time.perf_counter() - start
                print(f"{name:36s} {answer.status_code:6d} {1e3 * wall:8.1f} "
                      f"{1e3 * (cpu_seconds(pid) - before):13.0f}", flush=True)
            status = Path(f"/proc/{pid}/status").read_text()
            peak = next(line for line in status.splitlines() if line.startswith("VmHWM:"))
            print(f"server peak resident memory after them: {int(peak.split()[1]) // 1024} MB; "
                  f"alive: {server.client.get('/health').status_code == 200}")
        finally:
            server.close()


def main() -> None:
    tuned = budget_table({"nested": nested, "wide": wide, "soft": soft})
    summary("tuning families", tuned)
    summary("held-out family", budget_table({"held-out": held_out}))
    hostile_table()


if __name__ == "__main__":
    main()
