"""Stop a running sweep midway — ``kill -9`` of the process (or of the CLI from outside),
or Ctrl-C of the CLI, whose workers must go too and whose last line says how to resume —
then rerun: the result equals an uninterrupted run, and no finished learner is redone or
lost. Each test runs a sweep in a subprocess."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from sweep_helpers import TINY_GRID, assert_same_results, write_grid

from sins.sweep import SweepSummary, run_sweep

pytestmark = pytest.mark.slow

Reference = tuple[Path, Path, SweepSummary]


@pytest.fixture(scope="module")
def six_learners(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The tiny grid with 6 learners a cell and its uninterrupted run on two workers,
    ``(grid, out)``, once for the tests that stop the CLI midway (they only read it)."""
    root = tmp_path_factory.mktemp("six-learners")
    grid = write_grid(root / "grids", {**TINY_GRID, "learners": 6})
    out = root / "uninterrupted"
    run_sweep(grid, out, workers=2, scheduler=None, save_libraries=False, progress=None)
    return grid, out

SELF_KILL = """
import os, signal, sys
from pathlib import Path
from sins.sweep import run_sweep

def progress(p):
    if p.done >= 3:  # three learners are on disk: the machine goes away
        os.kill(os.getpid(), signal.SIGKILL)

run_sweep(Path(sys.argv[1]), Path(sys.argv[2]), workers=2, scheduler=None,
          save_libraries=False, progress=progress)
"""


HELD_CLI = """
import runpy, sys, time
import sins.sweep.execute as sweep_run

real = sweep_run.run_sweep

def held(*args, progress=None, **kwargs):
    def hold(p):
        if progress is not None:
            progress(p)
        if p.event == "learner" and p.done >= 2:  # two learners on disk: tell the test, wait
            sys.stdout.write("held\\n")
            sys.stdout.flush()
            while True:
                time.sleep(3600)
    return real(*args, progress=hold, **kwargs)

sweep_run.run_sweep = held
sys.argv = ["sins.sweep", *sys.argv[1:]]
runpy.run_module("sins.sweep", run_name="__main__")
"""
"""``python -m sins.sweep`` whose main process stops after writing two learners and says
``held`` on stdout: the test signals it then, with no timing window (the main process writes
the learner files, so none are added while it waits)."""


def _start_held(grid: Path, out: Path, workers: int) -> subprocess.Popen[bytes]:
    """Start :data:`HELD_CLI` on ``grid`` and return once it holds two learners."""
    process = subprocess.Popen(
        [sys.executable, "-c", HELD_CLI, str(grid), "--out", str(out), "--workers", str(workers)],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout is not None
    line = process.stdout.readline()  # blocks until held (or EOF if the sweep died)
    assert line == b"held\n", process.stderr.read() if process.stderr else line
    return process


def _kill_group(process: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


def _learner_files(out: Path) -> dict[str, tuple[int, int]]:
    folder = out / "learners"
    if not folder.is_dir():
        return {}
    return {
        p.name: (p.stat().st_ino, p.stat().st_mtime_ns)
        for p in folder.iterdir()
        if p.suffix == ".csv" and not p.name.startswith(".")
    }


def _checkpointed_trials(out: Path) -> int:
    """Trials held by the checkpoints of learners under way."""
    total = 0
    for path in (out / "partial").glob("*.ckpt"):
        total += json.loads(path.read_bytes().split(b"\n", 1)[0])["experience"]
    return total


def _resume_and_check(grid: Path, out: Path, ref_out: Path, total: int) -> None:
    before = _learner_files(out)
    assert 0 < len(before) < total, f"the kill should land midway, {len(before)} of {total} done"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["runs"][-1]["status"] == "running"  # it never got to say otherwise
    kept = _checkpointed_trials(out)
    summary = run_sweep(grid, out, workers=1, scheduler=None, save_libraries=False, progress=None)
    # every finished trial was kept: learners whose checkpoint held all their trials are
    # written out as they stand, the others continue from their last finished trial
    assert summary.learners_resumed >= len(before)
    assert summary.learners_run == total - summary.learners_resumed
    assert kept >= 0 and not any((out / "partial").glob("*.ckpt"))
    after = _learner_files(out)
    assert len(after) == total
    for name, stamp in before.items():
        assert after[name] == stamp  # same inode, same mtime: never rewritten
    assert_same_results(ref_out, out)


def test_sigkill_midway_then_resume(reference: Reference, tmp_path: Path) -> None:
    grid, ref_out, ref = reference
    out = tmp_path / "killed"
    process = subprocess.Popen(
        [sys.executable, "-c", SELF_KILL, str(grid), str(out)], start_new_session=True
    )
    try:
        assert process.wait(timeout=60) == -signal.SIGKILL
    finally:
        _kill_group(process)  # the orphaned pool workers go too, as on machine loss
    _resume_and_check(grid, out, ref_out, ref.learners_total)


def test_external_kill_of_the_cli(six_learners: tuple[Path, Path], tmp_path: Path) -> None:
    grid, ref_out = six_learners
    out = tmp_path / "killed"
    process = _start_held(grid, out, workers=1)
    _kill_group(process)
    _resume_and_check(grid, out, ref_out, 12)


def _stop_the_cli_midway(
    grid: Path, out: Path, send: Callable[[subprocess.Popen[bytes]], None]
) -> None:
    """Run ``python -m sins.sweep`` on two workers, ``send`` it a signal once two learners
    are on disk, and check it stopped as an interruption: exit 130, the line saying how to
    resume, no worker left, the manifest saying ``interrupted``."""
    import psutil

    process = _start_held(grid, out, workers=2)
    try:
        children = psutil.Process(process.pid).children(recursive=True)
        send(process)
        _, stderr = process.communicate(timeout=30)
    finally:
        _kill_group(process)
    assert process.returncode == 130, stderr
    assert b"rerun the same command to continue from there" in stderr
    _, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, "worker processes outlived the interrupted sweep"
    status = json.loads((out / "manifest.json").read_text())["runs"][-1]["status"]
    assert status == "interrupted"


def test_ctrl_c_stops_workers_and_resumes(six_learners: tuple[Path, Path],
                                          tmp_path: Path) -> None:
    grid, ref_out = six_learners
    out = tmp_path / "interrupted"
    # What Ctrl-C in a terminal sends: SIGINT to the whole process group.
    _stop_the_cli_midway(grid, out, lambda p: os.killpg(p.pid, signal.SIGINT))
    summary = run_sweep(grid, out, workers=1, scheduler=None, save_libraries=False, progress=None)
    assert summary.learners_resumed >= 2
    assert_same_results(ref_out, out)


def test_sigterm_stops_the_cli_like_ctrl_c(six_learners: tuple[Path, Path],
                                           tmp_path: Path) -> None:
    """SIGTERM (a job scheduler's stop) to the ``sins sweep`` process alone: the CLI turns
    it into an interruption (``run_sweep`` installs no handler), so the workers go, the
    manifest says ``interrupted`` and the directory resumes to the uninterrupted result."""
    grid, ref_out = six_learners
    out = tmp_path / "terminated"
    _stop_the_cli_midway(grid, out, lambda p: p.send_signal(signal.SIGTERM))
    run_sweep(grid, out, workers=1, scheduler=None, save_libraries=False, progress=None)
    assert_same_results(ref_out, out)
