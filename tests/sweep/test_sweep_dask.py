"""The same tasks on a real Dask cluster (a scheduler and a worker started as processes on
loopback) give the same results as the local pool; a dead address fails fast."""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from sweep_helpers import ProgressLog, assert_same_results

from sins.errors import InputError
from sins.sweep import SweepSummary, run_sweep

Reference = tuple[Path, Path, SweepSummary]
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
            return
        time.sleep(0.1)
    raise AssertionError(f"nothing listens on port {port} after {timeout} s")


def _stop(process: subprocess.Popen[bytes]) -> None:
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(timeout=10)


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[str]:
    """``tcp://127.0.0.1:PORT`` of a scheduler with one single-threaded worker process."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = (tmp_path / "dask.log").open("wb")
    scheduler = subprocess.Popen(
        [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        cwd=tmp_path,
        stdout=logs,
        stderr=subprocess.STDOUT,
    )
    worker = None
    try:
        _wait_listening(port, 30)
        worker = subprocess.Popen(
            [
                str(DASK),
                "worker",
                address,
                "--host",
                "127.0.0.1",
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--local-directory",
                str(tmp_path / "w"),
            ],
            cwd=tmp_path,
            stdout=logs,
            stderr=subprocess.STDOUT,
        )
        yield address
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)
        logs.close()


@pytest.mark.slow
def test_dask_cluster_gives_identical_results(
    reference: Reference, dask_cluster: str, tmp_path: Path
) -> None:
    grid, ref_out, ref = reference
    out = tmp_path / "dask"
    summary = run_sweep(
        grid, out, workers=None, scheduler=dask_cluster, save_libraries=False, progress=None
    )
    assert summary.learners_run == ref.learners_total
    assert summary.executor.startswith(f"dask {dask_cluster}")
    assert_same_results(ref_out, out)
    run = json.loads((out / "manifest.json").read_text())["runs"][-1]
    assert run["scheduler"] == dask_cluster and run["status"] == "complete"
    (worker,) = summary.workers  # one worker process ran every learner
    assert summary.workers[worker].learners == ref.learners_total


@pytest.mark.slow
def test_dask_workers_report_every_trial(
    reference: Reference, dask_cluster: str, tmp_path: Path
) -> None:
    """Per-trial progress from Dask workers (a ``distributed.Queue``): every trial arrives
    before its learner, and the results are those of a run without progress."""
    grid, ref_out, ref = reference
    out = tmp_path / "dask"
    log = ProgressLog()
    run_sweep(grid, out, workers=None, scheduler=dask_cluster, save_libraries=False, progress=log)
    log.check(ref.learners_total, ref.trials_per_learner)
    assert_same_results(ref_out, out)


def test_malformed_scheduler_address(reference: Reference, tmp_path: Path) -> None:
    grid, _, _ = reference
    with pytest.raises(InputError, match="expected an address like tcp://HOST:PORT"):
        run_sweep(
            grid,
            tmp_path / "out",
            workers=None,
            scheduler="localhost",
            save_libraries=False,
            progress=None,
        )
