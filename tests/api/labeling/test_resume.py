"""Resuming: a ``credalmap label`` killed with SIGKILL mid-run picks up where it stopped.

Frames are detected in rendered images (a fraction of a second each), so the run is
still in its frame stage when it is killed; the oracle is an uninterrupted run, on two
Dask worker threads, which also checks that detection does not depend on the worker.
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from api.labeling import LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from mapping.simulator import SimulationSettings
from tests.support import ROOT

#: Rendered frames through SIFT, and the command line in processes of its own.
pytestmark = pytest.mark.slow

FRAMES = 8
CLI = (
    "import argparse, sys\n"
    "from api.cli import label\n"
    "parser = argparse.ArgumentParser()\n"
    "label.register(parser.add_subparsers())\n"
    "args = parser.parse_args(['label', *sys.argv[1:]])\n"
    "sys.exit(args.run(args))\n"
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    root = tmp_path_factory.mktemp("rendered")
    sample = write_sample_tour(root, seed=5, settings=SimulationSettings(laps=1),
                               rendered=True)
    frames = sample.folder / "frames.jsonl"
    frames.write_text("".join(frames.read_text().splitlines(keepends=True)[:FRAMES]))
    return sample


@pytest.fixture(scope="module")
def reference(rendered, tmp_path_factory) -> Path:
    """An uninterrupted run, on two Dask worker threads."""
    out = tmp_path_factory.mktemp("reference")
    label_dataset(LabelingOptions(rendered.folder, out, templates=rendered.templates,
                                  workers=2, dask_processes=False, batch_size=2),
                  io.StringIO())
    return out


def cli(*args: str) -> subprocess.Popen:
    """The command in a process of its own, with Ctrl-C's signal handled as a terminal's
    user has it: a suite started in the background (``make test &``) inherits SIGINT
    ignored, and Python then leaves it ignored in every child."""
    return subprocess.Popen([sys.executable, "-c", CLI, *args], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint)


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def journal_lines(out: Path) -> int:
    path = out / "frames.jsonl"
    return path.read_bytes().count(b"\n") if path.exists() else 0


def interrupted(rendered, out: Path, sent: signal.Signals
                ) -> tuple[subprocess.Popen, tuple[str, ...], str]:
    """A run of ``credalmap label`` stopped by ``sent`` during its frame stage; the args
    to run it again, and its stderr."""
    args = (str(rendered.folder), "--out", str(out), "--templates", str(rendered.templates),
            "--batch-size", "1")
    first = cli(*args)
    deadline = time.monotonic() + 120
    while journal_lines(out) < 3 and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(first.pid, sent)
    _, stderr = first.communicate(timeout=120)
    return first, args, stderr


def resumes_to_the_reference(args, out: Path, reference: Path) -> None:
    done_before = journal_lines(out) - 1
    assert 2 <= done_before < FRAMES, "the run was not stopped during its frame stage"
    assert not (out / "labels.csv").exists()
    second = cli(*args)
    stdout, stderr = second.communicate(timeout=300)
    assert second.returncode == 0, stderr
    assert f"{done_before} done before" in stdout
    for name in ("labels.csv", "map.json"):
        assert (out / name).read_bytes() == (reference / name).read_bytes()
    assert journal_lines(out) == FRAMES + 1


def test_a_killed_run_resumes_and_gives_the_uninterrupted_outputs(rendered, reference,
                                                                  tmp_path):
    out = tmp_path / "out"
    _, args, _ = interrupted(rendered, out, signal.SIGKILL)
    resumes_to_the_reference(args, out, reference)


def test_ctrl_c_exits_130_with_the_journal_flushed_and_the_run_resumes(rendered, reference,
                                                                      tmp_path):
    out = tmp_path / "out"
    first, args, stderr = interrupted(rendered, out, signal.SIGINT)
    assert first.returncode == 130, stderr
    assert stderr.strip() == "credalmap label: interrupted; run again to resume"
    assert (out / "frames.jsonl").read_bytes().endswith(b"\n")  # no half-written line
    resumes_to_the_reference(args, out, reference)


def test_cli_errors_go_to_stderr_with_status_1(tmp_path):
    run = cli(str(tmp_path / "nowhere"), "--out", str(tmp_path / "out"))
    stdout, stderr = run.communicate(timeout=120)
    assert run.returncode == 1
    assert stderr.startswith("credalmap label: ") and "no such file" in stderr
    assert "Traceback" not in stderr


def test_unreadable_images_are_skipped_and_the_others_detected(rendered, tmp_path):
    dataset = tmp_path / "tour"
    (dataset / "images").mkdir(parents=True)
    (dataset / "meta.json").write_bytes((rendered.folder / "meta.json").read_bytes())
    lines = (rendered.folder / "frames.jsonl").read_text().splitlines(keepends=True)[:4]
    (dataset / "frames.jsonl").write_text("".join(lines))
    for index in (0, 3):
        name = f"images/{index:06d}.png"
        (dataset / name).write_bytes((rendered.folder / name).read_bytes())
    whole = (rendered.folder / "images/000001.png").read_bytes()
    (dataset / "images/000001.png").write_bytes(whole[: len(whole) // 3])
    summary = label_dataset(LabelingOptions(dataset, tmp_path / "out",
                                            templates=rendered.templates), io.StringIO())
    assert (summary.frames, summary.skipped) == (2, 2)
    skipped = (tmp_path / "out" / "skipped.csv").read_text().splitlines()
    assert skipped[1].startswith("1,") and "000001.png" in skipped[1]
    assert "truncated or corrupt" in skipped[1]
    assert skipped[2].startswith("2,") and "000002.png" in skipped[2]
    assert "No such file" in skipped[2]
    journal = [json.loads(line) for line in
               (tmp_path / "out" / "frames.jsonl").read_text().splitlines()[1:]]
    detected = {r["frame"]: r for r in journal if "error" not in r}
    assert sorted(detected) == [0, 3] and all(r["detected"] for r in detected.values())
    places = rendered.tour.places
    assert all(set(r["objects"])  # the camera shows the objects of the place it is in
               <= set(places[rendered.tour.frames[r["frame"]].truth.place].objects)
               for r in detected.values())
