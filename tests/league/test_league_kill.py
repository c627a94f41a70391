"""A league killed midway (``kill -9``: the machine goes away) and run again gives the
table an uninterrupted run gives (issue 28). Runs the league in a subprocess."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from sins.league import run_compare

pytestmark = pytest.mark.slow

SELF_KILL = """
import os, signal, sys
from pathlib import Path
from sins.league import run_compare

def progress(p):
    if p.trials_done >= 21:  # mid-way through the second arm: the machine goes away
        os.kill(os.getpid(), signal.SIGKILL)

run_compare(Path(sys.argv[1]), Path(sys.argv[2]), workers=2, progress=progress)
"""


def test_a_killed_league_run_again_gives_the_uninterrupted_table(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    suite, whole = reference  # the uninterrupted league (conftest), read only
    cut = tmp_path / "cut"
    process = subprocess.Popen([sys.executable, "-c", SELF_KILL, str(suite), str(cut)],
                               start_new_session=True)
    try:
        assert process.wait(timeout=300) == -signal.SIGKILL
    finally:
        with contextlib.suppress(ProcessLookupError):  # its orphaned pool workers go too
            os.killpg(process.pid, signal.SIGKILL)
    assert not (cut / "league.csv").exists()
    result = run_compare(suite, cut, workers=1)
    assert 0 < result.trials_run < result.suite.n_trials
    assert (cut / "league.csv").read_bytes() == (whole / "league.csv").read_bytes()
