"""A Dask scheduler killed mid-sweep: one error line (with the resume hint), no tracebacks
from the Dask client's loggers; the finished learners are kept and the sweep resumes."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from test_sweep_dask import DASK, _free_port, _stop, _wait_listening

from sins.cli.sweep import quiet_dask

SINS = Path(sys.executable).with_name("sins")


def test_quiet_dask_silences_the_client_loggers_and_restores_them() -> None:
    import distributed  # noqa: F401

    client_log = logging.getLogger("distributed.client")
    before = client_log.level
    with quiet_dask():
        assert not client_log.isEnabledFor(logging.CRITICAL)
        assert not logging.getLogger("distributed.comm.tcp").isEnabledFor(logging.ERROR)
    assert client_log.level == before


def _wait_for(predicate: object, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():  # type: ignore[operator]
            return
        time.sleep(0.1)
    raise AssertionError(f"{what} did not happen within {timeout} s")


@pytest.mark.slow
def test_killing_the_scheduler_mid_sweep_prints_one_line(tmp_path: Path) -> None:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = (tmp_path / "dask.log").open("wb")
    scheduler = subprocess.Popen(
        [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=logs,
        stderr=subprocess.STDOUT,
    )
    worker = None
    try:
        _wait_listening(port, 60)
        worker = subprocess.Popen(
            [str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
             "--no-dashboard", "--local-directory", str(tmp_path / "w")],
            stdout=logs,
            stderr=subprocess.STDOUT,
        )  # fmt: skip
        grid = tmp_path / "grid.yaml"
        spec = {"kind": "clutter", "clutter": [0.1], "seeds": [1], "width": 10, "height": 10}
        # Far more work than can finish between the first learner and the kill.
        data = {"worlds": [spec], "learners": 200, "trials": 3, "time_limit": 60}
        grid.write_text(yaml.safe_dump(data), encoding="utf-8")
        out = tmp_path / "out"
        sweep = subprocess.Popen(
            [str(SINS), "sweep", str(grid), "--out", str(out), "--scheduler", address],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env={**os.environ, "TERM": "dumb"},
        )
        learners = out / "learners"
        _wait_for(lambda: any(learners.glob("*.csv")), 120, "a first finished learner")
        scheduler.send_signal(signal.SIGKILL)
        scheduler.wait(timeout=30)
        _, stderr = sweep.communicate(timeout=120)
    finally:
        if worker is not None:
            _stop(worker)
        if scheduler.poll() is None:
            _stop(scheduler)
        logs.close()
    text = stderr.decode()
    assert sweep.returncode == 1, text
    assert "Traceback" not in text and "distributed" not in text, text
    errors = [line for line in text.splitlines() if line.startswith("error:")]
    assert errors == [
        f"error: lost the connection to the Dask scheduler {address} (it stopped, or the "
        "network failed); finished learners are kept: rerun the same command to resume"
    ], text
    # besides the error, only the two progress lines
    assert len([line for line in text.splitlines() if line.strip()]) <= 3, text
