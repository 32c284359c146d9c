"""The compiled L2U kernels: cached on disk across processes, and usable without a cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from credal.inference import L2U
from credal.network import CredalNetwork, Evidence
from tests.support import ROOT

#: Each test runs a Python of its own that loads or compiles the kernels (seconds).
pytestmark = pytest.mark.slow

QUERY = """
import json, warnings
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from credal.inference import L2U, kernels
    from credal.network import CredalNetwork, Evidence
    network = CredalNetwork()
    a = network.add_cpt("A", [], [0.3], [0.6])
    network.add_cpt("B", [a], [0.1, 0.7], [0.4, 0.9])
    result = L2U(network).query(Evidence({"B": 1}))
print(json.dumps({
    "A": result["A"],
    "hits": sum(kernels.propagate.stats.cache_hits.values()),
    "warnings": [type(w.message).__name__ for w in caught],
}))
"""


def run_query(**numba_environment: str) -> dict:
    """QUERY in a fresh interpreter (a fresh numba); with ``numba_environment`` in place of
    this process's NUMBA_* variables, if given."""
    env = dict(os.environ)
    if numba_environment:
        env = {k: v for k, v in env.items() if not k.startswith("NUMBA_")} | numba_environment
    env["PYTHONPATH"] = str(ROOT)
    done = subprocess.run(
        [sys.executable, "-c", QUERY], env=env, cwd=ROOT, capture_output=True, text=True,
        timeout=240, check=True,
    )  # fmt: skip
    return json.loads(done.stdout.splitlines()[-1])


# P(A | B=1): lowest at P(A)=0.3 with P(B|A)=0.7, P(B|not A)=0.4; highest at 0.6, 0.9, 0.1
EXPECTED = [0.3 * 0.7 / (0.3 * 0.7 + 0.7 * 0.4), 0.6 * 0.9 / (0.6 * 0.9 + 0.4 * 0.1)]


def test_another_process_loads_the_kernels_from_the_cache() -> None:
    network = CredalNetwork()
    network.add_cpt("A", [], [0.5], [0.5])
    L2U(network).query(Evidence(soft={"A": (1.0, 2.0)}))  # compiled or loaded, so cached
    answer = run_query()
    assert answer["hits"] == 1 and answer["warnings"] == []
    assert all(abs(a - b) < 1e-12 for a, b in zip(answer["A"], EXPECTED, strict=True))


def test_without_a_writable_cache_location_the_kernels_compile_and_warn() -> None:
    # Only the $NUMBA_CACHE_DIR locator, and no $NUMBA_CACHE_DIR: numba finds no place.
    answer = run_query(NUMBA_CACHE_LOCATOR_CLASSES="UserProvidedCacheLocator")
    assert answer["hits"] == 0
    assert set(answer["warnings"]) == {"UncachedKernelWarning"}
    assert all(abs(a - b) < 1e-12 for a, b in zip(answer["A"], EXPECTED, strict=True))
