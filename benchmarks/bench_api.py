"""The REST service under load and after a restart, against the issue's targets.

A real ``credalmap serve`` with the sample map, loaded by ``wrk`` when installed (else an
asyncio ``httpx`` client). First the load: a cached region query, ``GET
/maps/sample/regions``, observation ingestion, and queries while a writer posts to the
same map, ``DURATION_S`` each after a ``WARM_UP_S`` warm-up; region queries with a new
concept expression each time. Then ingestion against the map itself: observations per
second over HTTP beside the same map's in-process step rate, in alternating chunks of the
same stops, on the sample map and on a map of ``BIG_NODES`` nodes; that map back after a
restart (from its snapshot), and a warm ``GET`` of it. ``--new-queries`` runs the
region queries alone, with the server's CPU per query; ``--restart`` the restart of the
map of ``BIG_NODES`` nodes alone (built over HTTP on a fresh server, restarted after
kill -9 and after SIGTERM, ``--restarts`` times each). The cases and why: docs/benchmarks.md, "api".
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import itertools
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import httpx

from api.sample import TOUR_PATH, load_sample_tour
from api.service.observations import observe_stored
from api.service.services import Services
from api.service.settings import Settings
from api.web.bodies import payload_of
from api.web.models import ObservationIn
from mapping.topological_map import TopologicalMap
from tests.support.api_server import Server, cpu_seconds

DURATION_S = 10.0
WARM_UP_S = 3.0
QUERY_CONNECTIONS = 8
#: The bundled sample tour; ingestion walks on along a corridor from where it ends.
TOUR = json.loads(TOUR_PATH.read_text(encoding="utf-8"))["observations"]
TOUR_LENGTH = len(TOUR)
TOUR_END_X, TOUR_END_Y = TOUR[-1]["odometry"]["x"], TOUR[-1]["odometry"]["y"]
STEP_M = 1.0
TARGET_RPS, TARGET_P99_MS = 1000.0, 20.0
TARGET_READER_P99_MS = 20.0
TARGET_WRITER_SHARE = 0.5
"""A writer beside the readers keeps at least this share of its rate alone."""
TARGET_INGEST_RATIO = 0.8
TARGET_NEW_QUERIES_PER_S = 200.0
TARGET_RESTART_S, TARGET_WARM_GET_MS = 2.0, 50.0
BIG_NODES = 1000
BIG_MAP = "big"
INGEST_TIMED, INGEST_CHUNK = 30, 5
"""Stops timed per ingestion comparison, posted and stepped in alternating chunks, so
that the load of the other programs on the machine weighs on both sides alike."""
WARM_GETS = 20


@dataclass(frozen=True)
class Case:
    name: str
    method: str
    path: str
    connections: int
    writes: bool = False
    seconds: float = DURATION_S
    #: Each request a query never asked before (``fresh_queries``), so no cache helps.
    fresh: bool = False


@dataclass(frozen=True)
class Result:
    case: Case
    requests: int
    seconds: float
    p50_ms: float
    p99_ms: float
    failures: int
    load_average: float = 0.0

    @property
    def per_second(self) -> float:
        return self.requests / self.seconds


QUERY = Case("cached query P(Office|region 3)", "GET",
             "/query?q=" + quote("P(Office|region 3)"), QUERY_CONNECTIONS)
REGIONS = Case("GET /maps/sample/regions", "GET", "/maps/sample/regions", QUERY_CONNECTIONS)
NEW_QUERIES = Case("query, a new concept each time", "GET", "/query", 4, fresh=True)
INGEST = Case("POST /maps/sample/observations", "POST", "/maps/sample/observations", 1,
              writes=True)
READERS = dataclasses.replace(QUERY, name="query, during ingestion")
WRITER_BESIDE_READERS = dataclasses.replace(INGEST, name="ingestion, during queries")
#: Each phase runs its cases at the same time; the last one queries while observations
#: keep invalidating the cached answer (and hold the map's lock while they update it).
PHASES = (
    (dataclasses.replace(QUERY, name="warm-up: query after start", seconds=WARM_UP_S),),
    (QUERY,),
    (REGIONS,),
    (INGEST,),
    (READERS, WRITER_BESIDE_READERS),
    (NEW_QUERIES,),
)


PLACES = ("Room", "Office", "Classroom", "Hallway", "Environment")
OBJECTS = ("Table", "Chair", "Cabinet", "Monitor", "Printer", "Sign", "Extinguisher",
           "Switchbox", "Board", "Door")


def fresh_queries(regions: Sequence[int], count: int) -> list[str]:
    """``count`` distinct region queries (paths), shuffled with a fixed seed: a place and
    two ``contains`` restrictions, each negated or not, joined by ``and`` or ``or``."""
    import random

    forms = [
        f"P({place} and {n1}some contains.{a} {op} {n2}some contains.{b} | region {r})"
        for place, a, b, op, n1, n2, r in itertools.product(
            PLACES, OBJECTS, OBJECTS, ("and", "or"), ("", "not "), ("", "not "), regions)
        if a != b
    ]
    random.Random(20).shuffle(forms)
    if len(forms) < count:
        raise RuntimeError(f"only {len(forms)} distinct queries for {count} requests")
    return ["/query?q=" + quote(form) for form in forms[:count]]


def observation(n: int) -> dict[str, object]:
    """Stop ``n`` of the corridor walk after the tour (alternating what is seen)."""
    objects = {"Extinguisher": 1} if n % 2 else {"Sign": 1, "Door": 1}
    return {"odometry": {"x": TOUR_END_X + STEP_M * (n + 1), "y": TOUR_END_Y, "theta": 0.0},
            "objects": objects}


# -- wrk ------------------------------------------------------------------------------
#: ``done`` prints one JSON line; latencies are in microseconds. For the writes,
#: ``request`` builds the next stop of the walk, as ``observation`` does.
WRK_SCRIPT = """
local first = %(first)d
local n = 0
local paths = {%(paths)s}
wrk.method = "%(method)s"
wrk.headers["Authorization"] = "Bearer %(token)s"
wrk.headers["Content-Type"] = "application/json"
if %(writes)s then
  request = function()
    local i = first + n
    n = n + 1
    local objects = '{"Sign": 1, "Door": 1}'
    if i %% 2 == 1 then objects = '{"Extinguisher": 1}' end
    local body = string.format(
      '{"odometry": {"x": %%.3f, "y": %(y).3f, "theta": 0.0}, "objects": %%s}',
      %(x0).3f + %(step).3f * (i + 1), objects)
    return wrk.format(nil, nil, nil, body)
  end
elseif #paths > 0 then
  request = function()
    n = n + 1
    return wrk.format(nil, paths[(n - 1) %% #paths + 1])
  end
end
done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    'BENCH {"requests": %%d, "duration_us": %%d, "p50_us": %%d, "p99_us": %%d, ' ..
    '"failures": %%d}\\n',
    summary.requests, summary.duration, latency:percentile(50), latency:percentile(99),
    e.connect + e.read + e.write + e.status + e.timeout))
end
"""


def _start_wrk(server: Server, case: Case, first: int, script: Path, paths: Sequence[str]
               ) -> subprocess.Popen[str]:
    script.write_text(WRK_SCRIPT % {
        "first": first, "method": case.method, "token": server.token,
        "paths": ",".join(json.dumps(path) for path in paths),
        "writes": "true" if case.writes else "false",
        "x0": TOUR_END_X, "y": TOUR_END_Y, "step": STEP_M,
    })
    return subprocess.Popen(
        ["wrk", "-t1", f"-c{case.connections}", f"-d{case.seconds:.0f}s", "--timeout", "10s",
         "-s", str(script), server.url + case.path],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def _wrk_result(case: Case, process: subprocess.Popen[str]) -> Result:
    stdout, stderr = process.communicate()
    if process.returncode != 0:
        raise RuntimeError(f"{case.name}: wrk failed ({process.returncode}): {stderr}")
    line = next(ln for ln in stdout.splitlines() if ln.startswith("BENCH "))
    stats = json.loads(line.removeprefix("BENCH "))
    return Result(case, stats["requests"], stats["duration_us"] / 1e6,
                  stats["p50_us"] / 1e3, stats["p99_us"] / 1e3, stats["failures"])


def run_wrk(server: Server, cases: Sequence[Case], first: int, paths: Sequence[str]
            ) -> list[Result]:
    """One ``wrk`` per case, all at once; ``paths`` are the fresh cases' requests."""
    with tempfile.TemporaryDirectory(prefix="credalmap-wrk-") as tmp:
        processes = [_start_wrk(server, case, first, Path(tmp) / f"case{i}.lua",
                                paths if case.fresh else ())
                     for i, case in enumerate(cases)]
        return [_wrk_result(case, process) for case, process in zip(cases, processes,
                                                                     strict=True)]


# -- asyncio fallback -----------------------------------------------------------------
async def _client_load(server: Server, case: Case, first: int, paths: Sequence[str]
                       ) -> Result:
    latencies: list[float] = []
    failures = 0
    counter = iter(range(first, 1 << 62))
    fresh = itertools.cycle(paths)
    limits = httpx.Limits(max_connections=case.connections,
                          max_keepalive_connections=case.connections)
    async with httpx.AsyncClient(base_url=server.url, limits=limits, timeout=10.0,
                                 headers=server.auth()) as client:
        start = time.perf_counter()
        deadline = start + case.seconds

        async def worker() -> None:
            nonlocal failures
            while time.perf_counter() < deadline:
                body = observation(next(counter)) if case.writes else None
                path = next(fresh) if case.fresh else case.path
                sent = time.perf_counter()
                response = await client.request(case.method, path, json=body)
                latencies.append(time.perf_counter() - sent)
                failures += not response.is_success

        await asyncio.gather(*(worker() for _ in range(case.connections)))
        seconds = time.perf_counter() - start
    latencies.sort()

    def percentile(q: float) -> float:
        return 1e3 * latencies[min(len(latencies) - 1, int(q * len(latencies)))]

    return Result(case, len(latencies), seconds, percentile(0.50), percentile(0.99), failures)


def run_python(server: Server, cases: Sequence[Case], first: int, paths: Sequence[str]
               ) -> list[Result]:
    async def all_cases() -> list[Result]:
        return list(await asyncio.gather(*(_client_load(server, c, first, paths)
                                           for c in cases)))

    return asyncio.run(all_cases())


# -- measuring -------------------------------------------------------------------------
def warm_up(server: Server, case: Case, stop: int, paths: Sequence[str]) -> None:
    """One request first: it fills the caches, and a case that fails is not measured (a
    fresh case's first request is a query the load does not repeat)."""
    body = observation(stop) if case.writes else None
    path = paths[-1] if case.fresh else case.path
    response = server.client.request(case.method, path, json=body, headers=server.auth())
    if not response.is_success:
        raise RuntimeError(f"{case.name}: {response.status_code} {response.text}")


def walked(server: Server) -> int:
    """How many stops of the walk the sample map has taken so far."""
    [sample] = [m for m in server.client.get("/maps").json() if m["id"] == "sample"]
    return int(sample["observations"]) - TOUR_LENGTH


def print_table(results: list[Result]) -> None:
    print(f"{'case':<34}{'conns':>6}{'requests':>10}{'req/s':>9}{'p50 ms':>9}{'p99 ms':>9}"
          f"{'failed':>8}{'load':>6}")
    for r in results:
        print(f"{r.case.name:<34}{r.case.connections:>6}{r.requests:>10}{r.per_second:>9.0f}"
              f"{r.p50_ms:>9.2f}{r.p99_ms:>9.2f}{r.failures:>8}{r.load_average:>6.1f}")


# -- ingestion against the map itself, restart -------------------------------------------
def lap_stop(j: int) -> dict[str, object]:
    """Stop ``j`` of the sample tour walked again and again (lap ``j // TOUR_LENGTH``):
    the same floor, its relative measurements to stops of the same lap."""
    lap, i = divmod(j, TOUR_LENGTH)
    stop = {key: value for key, value in TOUR[i].items() if key != "label_text"}
    stop["relative"] = [dict(m, target=m["target"] + lap * TOUR_LENGTH)
                        for m in TOUR[i]["relative"]]
    return stop


@dataclass(frozen=True)
class Ingestion:
    """The same stops posted over HTTP and stepped in-process on a copy of the map."""

    label: str
    nodes: int
    stops: int
    http_seconds: float
    map_seconds: float
    server_cpu: float
    """CPU seconds the server process spent on the posts (what the machine's other
    programs do not change much)."""
    map_cpu: float
    """CPU seconds of this process's steps."""

    @property
    def ratio(self) -> float:
        """Observations/s over HTTP over the map's own steps/s."""
        return self.map_seconds / self.http_seconds


def compare_ingestion(server: Server, map_id: str, local: TopologicalMap,
                      stops: Sequence[dict[str, object]], label: str,
                      batched: bool = False) -> Ingestion:
    """Post ``stops`` to the server's map and step them on ``local`` (the same map in
    this process), ``INGEST_CHUNK`` at a time, alternating; ``batched``: each chunk in
    one request (``POST /maps/{id}/observations/batch``), else one request a stop."""
    nodes = local.node_count
    payloads = [payload_of(ObservationIn.model_validate(stop)) for stop in stops]
    http = steps = server_cpu = map_cpu = 0.0
    with httpx.Client(base_url=server.url, headers=server.auth(), timeout=120.0) as client:
        for chunk in range(0, len(stops), INGEST_CHUNK):
            start, cpu = time.perf_counter(), process_cpu(server)
            posts = ([(f"/maps/{map_id}/observations/batch",
                       {"observations": list(stops[chunk: chunk + INGEST_CHUNK])})]
                     if batched else [(f"/maps/{map_id}/observations", stop)
                                      for stop in stops[chunk: chunk + INGEST_CHUNK]])
            for path, body in posts:
                response = client.post(path, json=body)
                if response.status_code != 201:
                    raise RuntimeError(f"{label}: {response.status_code} {response.text}")
            http += time.perf_counter() - start
            server_cpu += process_cpu(server) - cpu
            start, cpu = time.perf_counter(), time.process_time()
            for payload in payloads[chunk: chunk + INGEST_CHUNK]:
                observe_stored(local, payload, None)
            steps += time.perf_counter() - start
            map_cpu += time.process_time() - cpu
    return Ingestion(label, nodes, len(stops), http, steps, server_cpu, map_cpu)


def process_cpu(server: Server) -> float:
    """CPU seconds the server process has used so far."""
    assert server.process is not None
    return cpu_seconds(server.process.pid)


def post_all(server: Server, map_id: str, stops: Iterator[dict[str, object]], count: int
             ) -> float:
    """Post ``count`` stops; the seconds it took (a line of progress every 100)."""
    start = time.perf_counter()
    with httpx.Client(base_url=server.url, headers=server.auth(), timeout=120.0) as client:
        for n, stop in enumerate(itertools.islice(stops, count), 1):
            response = client.post(f"/maps/{map_id}/observations", json=stop)
            if response.status_code != 201:
                raise RuntimeError(f"building {map_id}: {response.status_code} {response.text}")
            if n % 100 == 0:
                print(f"  {map_id}: {n}/{count} observations, "
                      f"{time.perf_counter() - start:.0f} s", flush=True)
    return time.perf_counter() - start


def local_map(data_dir: Path, map_id: str, load: Callable[[Services], None] = lambda _: None
              ) -> tuple[Services, TopologicalMap]:
    """The map ``map_id`` of a store opened in this process (after ``load``)."""
    services = Services.open(Settings(data_dir=data_dir, token="b" * 32, load_sample=False))
    load(services)
    return services, services.maps.get(map_id).ready()


@dataclass(frozen=True)
class Restart:
    process_seconds: float
    """From the start of the server process to its first ``/health`` answer."""
    map_seconds: float
    """From there to the first answer of ``GET /maps/{id}`` of the big map."""
    warm_ms: list[float]
    """Later ``GET /maps/{id}`` of it, one after the other."""
    map_cpu: float
    """CPU seconds the server spent from /health to that first answer (the map's
    restore, and the other maps' warm-up beside it)."""


def restart(server: Server, map_id: str, crash: bool = False) -> Restart:
    """Stop the server (with ``crash``, kill -9: no shutdown snapshot), start it, time
    the map's first answer and then warm ones."""
    if crash:
        server.kill()
    else:
        server.stop()
    start = time.perf_counter()
    server.start()
    listening, cpu = time.perf_counter(), process_cpu(server)
    response = server.client.get(f"/maps/{map_id}")
    if response.status_code != 200:
        raise RuntimeError(f"after the restart: {response.status_code} {response.text}")
    answered, map_cpu = time.perf_counter(), process_cpu(server) - cpu
    warm = []
    for _ in range(WARM_GETS):
        sent = time.perf_counter()
        server.client.get(f"/maps/{map_id}").raise_for_status()
        warm.append(1e3 * (time.perf_counter() - sent))
    return Restart(listening - start, answered - listening, warm, map_cpu)


def build_big_map(server: Server) -> float:
    """Create the map of ``BIG_NODES`` nodes and post them; the seconds it took."""
    if server.client.post("/maps", json={"id": BIG_MAP}, headers=server.auth()
                          ).status_code != 201:
        raise RuntimeError(f"map {BIG_MAP!r} could not be created")
    stops = (lap_stop(j) for j in itertools.count())
    return post_all(server, BIG_MAP, stops, BIG_NODES)


def wait_until_warm(server: Server, quiet_cpu: float = 0.01, period: float = 0.2,
                    limit: float = 30.0) -> None:
    """Return once every map answers (each waits for its replay) and the server's CPU
    stays under ``quiet_cpu`` seconds per ``period`` (the warm-up's last collection done),
    or after ``limit`` seconds."""
    for record in server.client.get("/maps", headers=server.auth()).json():
        server.client.get(f"/maps/{record['id']}", headers=server.auth()).raise_for_status()
    deadline = time.monotonic() + limit
    cpu = process_cpu(server)
    while time.monotonic() < deadline:
        time.sleep(period)
        now = process_cpu(server)
        if now - cpu < quiet_cpu:
            return
        cpu = now


def big_map_part(server: Server, tmp: Path
                 ) -> tuple[tuple[Ingestion, Ingestion], Restart, float, str]:
    """Build the big map over HTTP, restart the server, compare ingestion on it; also
    the seconds the build took and the restart's log lines."""
    built = build_big_map(server)
    log_before = len(server.log)
    restarted = restart(server, BIG_MAP)
    restart_log = server.log[log_before:]
    server.stop()  # copied while stopped: the copy is the state the server restarts from
    copy = tmp / "big-copy"
    shutil.copytree(server.data_dir, copy)
    server.start()
    # Both sides start from the restored map: the server's restore is not an observation's,
    # nor is the warm-up of its other maps, which goes on after the big map answers.
    wait_until_warm(server)
    services, local = local_map(copy, BIG_MAP)
    try:
        more = [lap_stop(j) for j in range(BIG_NODES, BIG_NODES + 2 * INGEST_TIMED)]
        ingestions = (
            compare_ingestion(server, BIG_MAP, local, more[:INGEST_TIMED],
                              f"{BIG_NODES}-node map"),
            compare_ingestion(server, BIG_MAP, local, more[INGEST_TIMED:],
                              f"{BIG_NODES}-node map, batches of {INGEST_CHUNK}", batched=True))
    finally:
        services.close()
    return ingestions, restarted, built, restart_log


def sample_ingestion(server: Server, tmp: Path) -> tuple[Ingestion, Ingestion]:
    """Ingestion on the sample map, before the load phases grow it: a request a stop,
    then batches."""
    services, local = local_map(
        tmp / "sample-copy", "sample", lambda s: load_sample_tour(s.maps, "sample"))
    try:
        stops = [observation(n) for n in range(2 * INGEST_TIMED)]
        return (compare_ingestion(server, "sample", local, stops[:INGEST_TIMED], "sample map"),
                compare_ingestion(server, "sample", local, stops[INGEST_TIMED:],
                                  f"sample map, batches of {INGEST_CHUNK}", batched=True))
    finally:
        services.close()


# -- driver ---------------------------------------------------------------------------
def load_phases(server: Server, run: Callable[..., list[Result]]) -> list[Result]:
    regions = [r["id"] for r in server.client.get("/maps/sample/regions").json()]
    paths = fresh_queries(regions, 20_000)
    results: list[Result] = []
    for cases in PHASES:
        stop = walked(server)
        for case in cases:
            warm_up(server, case, stop, paths)
        phase = run(server, cases, stop + 1, paths[:-1])
        load = os.getloadavg()[0]
        results += [dataclasses.replace(r, load_average=load) for r in phase]
    fresh = next(r for r in results if r.case.fresh)
    if fresh.requests > len(paths) - 1:
        print(f"note: the fresh queries repeated ({fresh.requests} requests, "
              f"{len(paths) - 1} distinct)")
    return results


def verdict(met: bool) -> str:
    return "met" if met else "NOT met"


def print_new_queries_target(fresh: Result) -> None:
    print(f"  region queries, a new concept each time: {fresh.per_second:.0f}/s, "
          f"p50 {fresh.p50_ms:.0f} ms (>= {TARGET_NEW_QUERIES_PER_S:.0f}/s): "
          f"{verdict(fresh.per_second >= TARGET_NEW_QUERIES_PER_S)}")


def print_targets(results: list[Result], ingestions: Sequence[Ingestion], big: Restart
                  ) -> None:
    cached = next(r for r in results if r.case == QUERY)
    readers = next(r for r in results if r.case == READERS)
    alone = next(r for r in results if r.case == INGEST)
    beside = next(r for r in results if r.case == WRITER_BESIDE_READERS)
    fresh = next(r for r in results if r.case.fresh)
    print("targets, measured in this run:")
    print(f"  cached query: {cached.per_second:.0f} req/s, p99 {cached.p99_ms:.1f} ms "
          f"(>= {TARGET_RPS:.0f}, <= {TARGET_P99_MS:.0f}): "
          f"{verdict(cached.per_second >= TARGET_RPS and cached.p99_ms <= TARGET_P99_MS)}")
    print(f"  readers' p99 with a writer on the same map: {readers.p99_ms:.1f} ms "
          f"(<= {TARGET_READER_P99_MS:.0f}): "
          f"{verdict(readers.p99_ms <= TARGET_READER_P99_MS)}")
    share = beside.per_second / alone.per_second
    print(f"  the writer beside them: {beside.per_second:.1f} observations/s, "
          f"{share:.2f} of its {alone.per_second:.1f}/s alone, p99 {beside.p99_ms:.0f} ms "
          f"(>= {TARGET_WRITER_SHARE}): {verdict(share >= TARGET_WRITER_SHARE)}")
    for ingestion in ingestions:
        http_rate = ingestion.stops / ingestion.http_seconds
        map_rate = ingestion.stops / ingestion.map_seconds
        print(f"  ingestion, {ingestion.label} (from {ingestion.nodes} nodes, "
              f"{ingestion.stops} stops): HTTP {http_rate:.1f}/s, the map in-process "
              f"{map_rate:.1f}/s, ratio {ingestion.ratio:.2f} (>= {TARGET_INGEST_RATIO}): "
              f"{verdict(ingestion.ratio >= TARGET_INGEST_RATIO)}; CPU per observation: "
              f"the server {1e3 * ingestion.server_cpu / ingestion.stops:.1f} ms, the map's "
              f"step {1e3 * ingestion.map_cpu / ingestion.stops:.1f} ms")
    print_new_queries_target(fresh)
    print_restart_target(big)


def print_restart_target(big: Restart) -> None:
    print(f"  {BIG_NODES}-observation map after a restart: the process answered /health "
          f"in {big.process_seconds:.1f} s, the map {big.map_seconds:.2f} s later "
          f"(<= {TARGET_RESTART_S:.0f}): {verdict(big.map_seconds <= TARGET_RESTART_S)}; "
          f"the server's CPU meanwhile {big.map_cpu:.2f} s")
    warm = statistics.median(big.warm_ms)
    print(f"  warm GET /maps/{BIG_MAP}: median {warm:.1f} ms, max {max(big.warm_ms):.1f} ms "
          f"(<= {TARGET_WARM_GET_MS:.0f}): {verdict(max(big.warm_ms) <= TARGET_WARM_GET_MS)}")


def print_restart_log(restart_log: str) -> None:
    replay_lines = [ln for ln in restart_log.splitlines() if "snapshot" in ln or "replay" in ln]
    if replay_lines:
        print("the restart's log said:", *replay_lines, sep="\n  ")


def restart_only(restarts: int) -> None:
    """The map of ``BIG_NODES`` nodes built over HTTP on a fresh server, then restarted
    ``restarts`` times after a kill -9 (its log's tail after the newest snapshot replayed,
    from the same stored state each time), then ``restarts`` times after a SIGTERM (whose
    shutdown snapshots the map at its log's end, so nothing is replayed)."""
    with tempfile.TemporaryDirectory(prefix="credalmap-bench-") as name:
        server = Server(Path(name) / "data", sample=True).start()
        try:
            built = build_big_map(server)
            print(f"built in {built:.0f} s ({BIG_NODES / built:.1f} observations/s on "
                  "average)", flush=True)
            for n, crash in enumerate([True] * restarts + [False] * restarts, 1):
                log_before = len(server.log)
                big = restart(server, BIG_MAP, crash=crash)
                print(f"restart {n} of {2 * restarts}, after "
                      f"{'kill -9' if crash else 'SIGTERM'}, load average "
                      f"{os.getloadavg()[0]:.2f}:", flush=True)
                print_restart_log(server.log[log_before:])
                print_restart_target(big)
        finally:
            server.close()


def new_queries_only(run: Callable[..., list[Result]]) -> None:
    """The region queries with a new concept each time, alone on a fresh server, with the
    server's CPU per query."""
    with tempfile.TemporaryDirectory(prefix="credalmap-bench-") as name:
        server = Server(Path(name) / "data", sample=True).start()
        try:
            regions = [r["id"] for r in server.client.get("/maps/sample/regions").json()]
            paths = fresh_queries(regions, 20_000)
            warm_up(server, NEW_QUERIES, 0, paths)
            before = process_cpu(server)
            [result] = run(server, (NEW_QUERIES,), 0, paths[:-1])
            after = process_cpu(server)
        finally:
            server.close()
    result = dataclasses.replace(result, load_average=os.getloadavg()[0])
    print_table([result])
    print(f"the server's CPU per query: {1e3 * (after - before) / result.requests:.2f} ms")
    print_new_queries_target(result)


def main(argv: Sequence[str] = ()) -> None:
    """Run the benchmark; ``argv`` are its options (``python -m benchmarks`` passes none)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--new-queries", action="store_true",
                        help="only the region queries with a new concept each time")
    parser.add_argument("--restart", action="store_true",
                        help=f"only the restart of a {BIG_NODES}-observation map")
    parser.add_argument("--restarts", type=int, default=2,
                        help="--restart: restarts after kill -9, then as many after SIGTERM "
                             "(default 2)")
    args = parser.parse_args(argv)
    generator = "wrk" if shutil.which("wrk") else "python (httpx asyncio)"
    run = run_wrk if generator == "wrk" else run_python
    print(f"load generator: {generator}; {DURATION_S:.0f} s per case; "
          f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores",
          flush=True)
    if args.new_queries:
        new_queries_only(run)
        return
    if args.restart:
        restart_only(args.restarts)
        return
    with tempfile.TemporaryDirectory(prefix="credalmap-bench-") as name:
        tmp = Path(name)
        server = Server(tmp / "data", sample=True).start()
        try:
            ingestions = [*sample_ingestion(server, tmp)]
            results = load_phases(server, run)
            observations = walked(server) + TOUR_LENGTH
            print_table(results)
            print(f"the sample map had {observations} observations at the end", flush=True)
            print(f"building a {BIG_NODES}-observation map over HTTP ...", flush=True)
            big_ingestions, big, built, restart_log = big_map_part(server, tmp)
            ingestions += big_ingestions
        finally:
            server.close()
    print(f"built in {built:.0f} s ({BIG_NODES / built:.1f} observations/s on average)")
    print_restart_log(restart_log)
    print_targets(results, ingestions, big)


if __name__ == "__main__":
    main(sys.argv[1:])
