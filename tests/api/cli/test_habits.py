"""The command line's Unix habits: ``--version``, a closed pipe, Ctrl-C, progress counts.

Each runs the real command in a subprocess where the habit is about the process (its
exit status, what reaches stderr).
"""

from __future__ import annotations

import io
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from api.labeling.progress import Progress
from credal.network import CredalNetwork
from credal.readwrite import uai
from tests.support import ROOT


def credalmap(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "api.cli", *args], cwd=ROOT, text=True,
                            stderr=subprocess.PIPE, **kwargs)


@pytest.fixture(scope="module")
def network(tmp_path_factory) -> Path:
    """A chain long enough that its output does not fit one pipe buffer (64 KiB)."""
    chain = CredalNetwork()
    chain.add_cpt("0", [], [0.3], [0.4])
    for i in range(1, 3000):
        chain.add_cpt(str(i), [i - 1], [0.2, 0.6], [0.3, 0.7])
    path = tmp_path_factory.mktemp("net") / "chain.uai"
    uai.write(chain, path)
    return path


def test_version_is_the_installed_distribution_s() -> None:
    run = credalmap("--version", stdout=subprocess.PIPE)
    stdout, _ = run.communicate(timeout=60)
    assert run.returncode == 0
    assert stdout.strip() == f"credalmap {version('credalmap')}"


@pytest.mark.parametrize("json_output", [True, False])
def test_a_pipe_closed_by_head_ends_the_command_quietly(network, json_output) -> None:
    flags = " --json" if json_output else ""
    shell = (f"{sys.executable} -m api.cli infer {network} --engine l2u{flags} | head -c 20;"
             " status=${PIPESTATUS[0]}; echo; echo \"status $status\"")
    done = subprocess.run(["bash", "-c", shell], cwd=ROOT, text=True, capture_output=True,
                          timeout=300)
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
    assert done.stderr.strip() in ("", "credalmap infer: engine auto picked l2u")
    assert done.stdout.splitlines()[-1] == "status 141"


def test_a_pipe_closed_before_any_output_is_not_a_traceback(network) -> None:
    run = credalmap("infer", str(network), "--json", stdout=subprocess.PIPE)
    run.stdout.close()  # the reader is gone before the first byte
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 141
    assert "Traceback" not in stderr and "Exception ignored" not in stderr, stderr


def test_progress_without_a_total_is_a_count() -> None:
    log = io.StringIO()
    progress = Progress(None, 0, log)
    progress.advance(3)
    progress.close()
    line = log.getvalue().strip()
    assert line.startswith("label: 3 frames, ") and line.endswith(" frames/s")
    assert "/0" not in line and "%" not in line and "ETA" not in line


def test_progress_with_a_total_shows_share_and_eta() -> None:
    log = io.StringIO()
    progress = Progress(4, 1, log)
    progress.advance(1)
    progress.close()
    assert log.getvalue().startswith("label: 2/4 frames (50%), ")
    assert "ETA" in log.getvalue()
