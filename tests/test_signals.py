"""SIGINT and SIGTERM stop a run as Ctrl-C does, whoever sends them and wherever the
signal lands (issue 31): to the process alone, inherited ignored (a background job), or
raised inside a finalizer that drops exceptions."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sins.cli.support import StopSignals

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_lost_in_a_finalizer_is_raised_at_the_next_check() -> None:
    class Dropper:
        def __del__(self) -> None:
            os.kill(os.getpid(), signal.SIGINT)  # its KeyboardInterrupt is ignored here

    with StopSignals() as signals:
        Dropper()  # "Exception ignored in: <function Dropper.__del__ …>"
        with pytest.raises(KeyboardInterrupt):
            signals.check()
        signals.check()  # raised once


def test_sigterm_raises_the_commands_own_error() -> None:
    with pytest.raises(RuntimeError, match="stopped by SIGTERM"):
        with StopSignals(lambda: RuntimeError("stopped by SIGTERM")):
            os.kill(os.getpid(), signal.SIGTERM)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_signal_lost_after_the_last_check_still_ends_the_command() -> None:
    with pytest.raises(RuntimeError, match="stopped by SIGTERM"):
        with StopSignals(lambda: RuntimeError("stopped by SIGTERM")):
            try:
                os.kill(os.getpid(), signal.SIGTERM)
            except RuntimeError:
                pass  # dropped, as a finalizer drops it
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_signal_landing_inside_numba_is_raised_at_the_next_check_not_there() -> None:
    """A signal that interrupts numba or llvmlite (a kernel being loaded from the cache
    calls back into Python from C, where an error is dropped and the half-loaded kernel
    can crash the process) is not raised there: the next check raises it."""
    loader: dict[str, object] = {"__name__": "llvmlite.binding.executionengine", "os": os,
                                 "signal": signal}
    exec("def load():\n    os.kill(os.getpid(), signal.SIGTERM)\n    return 'loaded'\n",
         loader)
    loaded = []
    with pytest.raises(RuntimeError, match="stopped by SIGTERM"):
        with StopSignals(lambda: RuntimeError("stopped by SIGTERM")) as signals:
            loaded.append(loader["load"]())  # type: ignore[operator]
            assert isinstance(signals.pending, RuntimeError)
            signals.check()
    assert loaded == ["loaded"]  # the load ran to its end
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    with pytest.raises(RuntimeError, match="stopped by SIGTERM"):  # elsewhere: at once
        with StopSignals(lambda: RuntimeError("stopped by SIGTERM")):
            os.kill(os.getpid(), signal.SIGTERM)
            raise AssertionError("not reached")


def _rows(path: Path) -> int:
    try:
        with path.open(encoding="utf-8") as fh:
            return len(list(csv.DictReader(fh)))
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_sigint_to_a_background_run_alone_stops_it_and_the_same_command_finishes(
    tmp_path: Path,
) -> None:
    """A shell starts background jobs with SIGINT ignored; ``kill -INT PID`` (Jupyter's
    interrupt, ``timeout -s INT``) must still stop ``sins run`` at a trial boundary, and
    the same command then runs only the trials left."""
    out, library = tmp_path / "out", tmp_path / "lib.npz"
    command = [sys.executable, "-m", "sins.cli", "run", str(ROOT / "worlds/clutter15.yaml"),
               "--trials", "40", "--library", str(library), "--out", str(out)]
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    try:
        deadline = time.monotonic() + 120
        while _rows(out / "trials.csv") < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGINT)  # the process alone, not its group
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted after" in err and "the same command finishes the run" in err
    done = _rows(out / "trials.csv")
    assert 2 <= done < 40
    again = subprocess.run(command, capture_output=True, text=True, timeout=600,
                           env={**os.environ, "MPLBACKEND": "Agg"})
    assert again.returncode == 0, again.stderr
    assert _rows(out / "trials.csv") == 40  # the rest, not 40 more
