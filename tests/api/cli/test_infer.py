"""`credalmap infer`: JSON output equals the Python API; errors go to stderr with exit 1."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from api.cli import main
from credal.inference import infer
from credal.network import CredalNetwork
from credal.readwrite import evidence, uai
from tests.support import ROOT
from tests.support.credal_random import random_loopy, random_polytree


def small_network() -> CredalNetwork:
    """A loop (0 -> 1 -> 3, 0 -> 2 -> 3) plus a tail 3 -> 4, with genuine intervals."""
    network = CredalNetwork()
    network.add_cpt("0", [], [0.3], [0.4])
    network.add_cpt("1", [0], [0.2, 0.6], [0.3, 0.7])
    network.add_cpt("2", [0], [0.5, 0.1], [0.6, 0.25])
    network.add_cpt("3", [1, 2], [0.05, 0.4, 0.5, 0.9], [0.1, 0.5, 0.6, 0.95])
    network.add_cpt("4", [3], [0.2, 0.7], [0.2, 0.8])
    return network


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    net, evid = tmp_path / "net.uai", tmp_path / "net.uai.evid"
    uai.write(small_network(), net)
    evid.write_text("1 4 1\n")
    return net, evid


def api_marginals(net: Path, evid: Path | None, engine: str) -> tuple[str, dict[str, list]]:
    """The same question through the Python API: read, infer, drop observed variables."""
    network = uai.read(net)
    observed = evidence.read(evid, network) if evid else None
    result = infer(network, observed, engine=engine)
    hidden = set(observed.hard) if observed else set()
    return result.engine, {
        node.name: list(result[i]) for i, node in enumerate(network.nodes) if i not in hidden
    }


@pytest.mark.parametrize("engine", ["l2u", "exact", "auto"])
def test_json_output_equals_the_python_api(
    files: tuple[Path, Path], engine: str, capsys: pytest.CaptureFixture[str]
) -> None:
    net, evid = files
    status = main(["infer", str(net), "--evidence", str(evid), "--engine", engine, "--json"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    document = json.loads(captured.out)  # the whole of stdout is one JSON object
    expected_engine, expected = api_marginals(net, evid, engine)
    assert document["engine"] == expected_engine
    assert document["marginals"] == expected
    assert set(document["marginals"]) == {"0", "1", "2", "3"}  # observed 4 is omitted
    assert isinstance(document["converged"], bool) and isinstance(document["sweeps"], int)
    if engine == "auto":
        assert f"auto picked {expected_engine}" in captured.err
    else:
        assert captured.err == ""


def test_query_limits_the_variables_and_the_table_is_readable(
    files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    net, _ = files
    assert main(["infer", str(net), "--engine", "exact", "--query", "3,1", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    _, expected = api_marginals(net, None, "exact")
    assert document["marginals"] == {"1": expected["1"], "3": expected["3"]}

    assert main(["infer", str(net), "--engine", "exact", "--query", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("engine exact, converged yes")
    lower, upper = expected["3"]
    assert lines[-1].split() == ["3", f"{lower:.6f}", f"{upper:.6f}"]


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"net": "INTERVAL\n1\n3\n"}, "net.uai:3:1: variable 0 has cardinality 3"),
        ({"evid": "1 4 7\n"}, "net.uai.evid:1:5: variable 4 is binary: value 7"),
        ({"evid": "1 9 0\n"}, "net.uai.evid:1:3: observation 0 names variable 9"),
        ({"query": "2,9"}, "--query: variable 9 is not in"),
        ({"query": "2,x"}, "--query: 'x' is not a variable index"),
        ({"net": None}, "cannot read"),
    ],
)
def test_errors_name_the_place_on_stderr_and_exit_1(
    files: tuple[Path, Path], change: dict, words: str, capsys: pytest.CaptureFixture[str]
) -> None:
    net, evid = files
    if "net" in change:
        if change["net"] is None:
            net.unlink()
        else:
            net.write_text(change["net"])
    if "evid" in change:
        evid.write_text(change["evid"])
    argv = ["infer", str(net), "--evidence", str(evid), "--json"]
    argv += ["--query", change["query"]] if "query" in change else []
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert words in captured.err
    assert "Traceback" not in captured.err


def test_installed_command_line_prints_only_json(files: tuple[Path, Path]) -> None:
    net, evid = files
    completed = subprocess.run(
        [sys.executable, "-m", "api.cli", "infer", str(net), "--evidence", str(evid), "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    document = json.loads(completed.stdout)
    engine, expected = api_marginals(net, evid, "auto")
    assert (document["engine"], document["marginals"]) == (engine, expected)
    assert f"auto picked {engine}" in completed.stderr


def test_exact_answers_networks_past_vertex_enumeration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """30 nodes is past enumeration's 2^20 states; on a polytree L2U is exact (design.md
    §3), so the two engines, which share no code, must agree."""
    network = random_polytree(np.random.default_rng(12), 30, 3)
    net = tmp_path / "tree.uai"
    uai.write(network, net)
    (tmp_path / "tree.uai.evid").write_text("2 29 1 7 0\n")
    argv = ["infer", str(net), "--evidence", str(tmp_path / "tree.uai.evid"), "--json"]
    assert main([*argv, "--engine", "exact", "--query", "0,3,12,20"]) == 0
    exact = json.loads(capsys.readouterr().out)
    assert main([*argv, "--engine", "l2u", "--query", "0,3,12,20"]) == 0
    l2u = json.loads(capsys.readouterr().out)
    assert exact["engine"] == "exact" and set(exact["marginals"]) == {"0", "3", "12", "20"}
    for variable, (lower, upper) in exact["marginals"].items():
        assert l2u["marginals"][variable] == pytest.approx([lower, upper], abs=1e-7)


@pytest.mark.parametrize(
    ("limit", "words"),
    [("0", "--time-limit must be a positive number"),
     ("0.0001", "the exact engine ran out of its 0.0001 s (--time-limit)")],
)
def test_exact_engine_time_limit_is_said(
    tmp_path: Path, limit: str, words: str, capsys: pytest.CaptureFixture[str]
) -> None:
    net = tmp_path / "loopy.uai"
    uai.write(random_loopy(np.random.default_rng(3), 60, 3), net)
    assert main(["infer", str(net), "--engine", "exact", "--time-limit", limit, "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and words in captured.err
