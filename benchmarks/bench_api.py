"""Load on the REST service over loopback: requests/s and p50/p99 latency per request kind.

A real ``credalmap serve`` with the sample map, loaded by ``wrk`` when installed (else an
asyncio ``httpx`` client): a cached region query, ``GET /maps/sample/regions``,
observation ingestion, and both at once, ``DURATION_S`` each after a ``WARM_UP_S``
warm-up. Targets for the cached query: >= 1000 req/s and p99 <= 20 ms. The cases and why:
docs/benchmarks.md, "api".
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import httpx

from api.sample import TOUR_PATH
from tests.support.api_server import Server

DURATION_S = 10.0
WARM_UP_S = 3.0
QUERY_CONNECTIONS = 8
#: The bundled sample tour; ingestion walks on along a corridor from where it ends.
TOUR = json.loads(TOUR_PATH.read_text(encoding="utf-8"))["observations"]
TOUR_LENGTH = len(TOUR)
TOUR_END_X, TOUR_END_Y = TOUR[-1]["odometry"]["x"], TOUR[-1]["odometry"]["y"]
STEP_M = 1.0
TARGET_RPS, TARGET_P99_MS = 1000.0, 20.0


@dataclass(frozen=True)
class Case:
    name: str
    method: str
    path: str
    connections: int
    writes: bool = False
    seconds: float = DURATION_S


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
INGEST = Case("POST /maps/sample/observations", "POST", "/maps/sample/observations", 1,
              writes=True)
#: Each phase runs its cases at the same time; the last one queries while observations
#: keep invalidating the cached answer (and hold the map's lock while they update it).
PHASES = (
    (dataclasses.replace(QUERY, name="warm-up: query after start", seconds=WARM_UP_S),),
    (QUERY,),
    (REGIONS,),
    (INGEST,),
    (dataclasses.replace(QUERY, name="query, during ingestion"),
     dataclasses.replace(INGEST, name="ingestion, during queries")),
)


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


def _start_wrk(server: Server, case: Case, first: int, script: Path
               ) -> subprocess.Popen[str]:
    script.write_text(WRK_SCRIPT % {
        "first": first, "method": case.method, "token": server.token,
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


def run_wrk(server: Server, cases: Sequence[Case], first: int) -> list[Result]:
    """One ``wrk`` per case, all at once."""
    with tempfile.TemporaryDirectory(prefix="credalmap-wrk-") as tmp:
        processes = [_start_wrk(server, case, first, Path(tmp) / f"case{i}.lua")
                     for i, case in enumerate(cases)]
        return [_wrk_result(case, process) for case, process in zip(cases, processes,
                                                                     strict=True)]


# -- asyncio fallback -----------------------------------------------------------------
async def _client_load(server: Server, case: Case, first: int) -> Result:
    latencies: list[float] = []
    failures = 0
    counter = iter(range(first, 1 << 62))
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
                sent = time.perf_counter()
                response = await client.request(case.method, case.path, json=body)
                latencies.append(time.perf_counter() - sent)
                failures += not response.is_success

        await asyncio.gather(*(worker() for _ in range(case.connections)))
        seconds = time.perf_counter() - start
    latencies.sort()

    def percentile(q: float) -> float:
        return 1e3 * latencies[min(len(latencies) - 1, int(q * len(latencies)))]

    return Result(case, len(latencies), seconds, percentile(0.50), percentile(0.99), failures)


def run_python(server: Server, cases: Sequence[Case], first: int) -> list[Result]:
    async def all_cases() -> list[Result]:
        return list(await asyncio.gather(*(_client_load(server, c, first) for c in cases)))

    return asyncio.run(all_cases())


# -- driver ---------------------------------------------------------------------------
def warm_up(server: Server, case: Case, stop: int) -> None:
    """One request first: it fills the caches, and a case that fails is not measured."""
    body = observation(stop) if case.writes else None
    response = server.client.request(case.method, case.path, json=body, headers=server.auth())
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


def main() -> None:
    generator = "wrk" if shutil.which("wrk") else "python (httpx asyncio)"
    run = run_wrk if generator == "wrk" else run_python
    print(f"load generator: {generator}; {DURATION_S:.0f} s per case; "
          f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="credalmap-bench-") as tmp:
        server = Server(Path(tmp) / "data", sample=True).start()
        try:
            results: list[Result] = []
            for cases in PHASES:
                stop = walked(server)
                for case in cases:
                    warm_up(server, case, stop)
                phase = run(server, cases, stop + 1)
                load = os.getloadavg()[0]
                results += [dataclasses.replace(r, load_average=load) for r in phase]
            observations = walked(server) + TOUR_LENGTH
        finally:
            server.close()
    print_table(results)
    print(f"the sample map had {observations} observations at the end")
    cached = next(r for r in results if r.case == QUERY)
    met = cached.per_second >= TARGET_RPS and cached.p99_ms <= TARGET_P99_MS
    print(f"cached query target (>= {TARGET_RPS:.0f} req/s, p99 <= {TARGET_P99_MS:.0f} ms): "
          f"{'met' if met else 'NOT met'}")
