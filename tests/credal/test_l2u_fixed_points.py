"""L2U reaches the fixed points recorded from an independent implementation of it.

``data/l2u_fixed_points.json`` holds 60 random loopy networks (gates, lifted edge counts,
rows at 0 and 1, hard and soft evidence with ratios 0 and ∞) and five groundings of the
bundled ontology, each with the bounds that the vectorised numpy engine (flooding and
level sweeps, no compiled code) reached, at the default tolerance and at 1e-13. Loopy
networks can have several fixed points; the compiled engine must reach the same one.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from credal.inference import L2U
from credal.network import CredalNetwork, Evidence, Kind, Parent

FIXTURE = Path(__file__).parent / "data" / "l2u_fixed_points.json"
CASES = json.loads(FIXTURE.read_text())["cases"]


def decoded(case: dict) -> tuple[CredalNetwork, Evidence]:
    network = CredalNetwork()
    for node in case["nodes"]:
        parents = [Parent(*edge) for edge in node["parents"]]
        if node["kind"] == "cpt":
            network.add_cpt(node["name"], parents, node["lower"], node["upper"])
        else:
            network.add_gate(node["name"], Kind(node["kind"]), parents)
    hard = {int(k): v for k, v in case["hard"].items()}
    soft = {int(k): (float(a), float(b)) for k, (a, b) in case["soft"].items()}
    return network, Evidence(hard, soft)


def test_the_fixture_covers_gates_lifting_and_edge_case_evidence() -> None:
    kinds = {node["kind"] for case in CASES for node in case["nodes"]}
    edges = [edge for case in CASES for node in case["nodes"] for edge in node["parents"]]
    counts = {tuple(edge[1:]) for edge in edges}
    ratios = [r for case in CASES for pair in case["soft"].values() for r in pair]
    assert kinds == {"cpt", "and", "or", "not"}
    assert any(m > 1 for m, _ in counts) and any(f > 1 for _, f in counts)
    assert 0.0 in ratios and np.inf in ratios
    assert sum(case["label"].startswith("grounding") for case in CASES) == 5


@pytest.mark.parametrize("case", CASES, ids=[case["label"] for case in CASES])
def test_same_fixed_point_as_the_recorded_engine(case: dict) -> None:
    network, evidence = decoded(case)
    for recorded in (case["tight"], case["default"]):
        result = L2U(network, tolerance=recorded["tolerance"], max_sweeps=20000).query(evidence)
        assert result.converged
        np.testing.assert_allclose(result.lower, recorded["lower"], atol=1e-9, rtol=0)
        np.testing.assert_allclose(result.upper, recorded["upper"], atol=1e-9, rtol=0)
