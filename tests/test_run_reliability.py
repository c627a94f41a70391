"""``sins run``: nothing lost (issue 11). Two runs never write one library or one ``--out``
at once; after a crash anywhere — ``kill -9`` between any two writes, a file-size limit —
the same command continues; a symlinked ``--library`` is written through. See
docs/reliability.md."""

from __future__ import annotations

import csv
import os
import re
import resource
import shutil
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sins.cbr.library import load_library
from sins.cli import app
from sins.sim.generate import generate_clutter
from sins.sim.world import save_world

runner = CliRunner()
ENV = {**os.environ, "MPLBACKEND": "Agg"}
TEMP = re.compile(r"\.tmp$|\.pending$")

KILL_BEFORE_REPLACE = """
import os, signal, sys
n, root, count = int(os.environ["KILL_AT"]), os.environ["KILL_ROOT"], 0
real_replace = os.replace
def replace(src, dst, *args, **kwargs):  # kill -9 just before the n-th rename under root
    global count
    if os.fspath(dst).startswith(root):
        count += 1
        if count == n:
            os.kill(os.getpid(), signal.SIGKILL)
    return real_replace(src, dst, *args, **kwargs)
os.replace = replace
from sins.cli import main
main(sys.argv[1:])
"""

CTRL_C_AFTER = """
import os, signal, sys
import sins.runner as run
n, count = int(os.environ["STOP_AFTER"]), 0
def after(write):
    def written(*args, **kwargs):  # a real SIGINT (Ctrl-C) once the n-th trial is written
        global count
        write(*args, **kwargs)
        count += 1
        if count == n:
            os.kill(os.getpid(), signal.SIGINT)
    return written
run.commit_trial = after(run.commit_trial)
run.write_trials_csv = after(run.write_trials_csv)
from sins.cli import main
main(sys.argv[1:])
"""


def ctrl_c_after(n: int, args: list[str]) -> str:
    """Run ``sins ARGS`` and press Ctrl-C right after its ``n``-th trial is written;
    return its stderr."""
    stopped = subprocess.run(
        [sys.executable, "-c", CTRL_C_AFTER, *args],
        env={**ENV, "STOP_AFTER": str(n)},
        capture_output=True,
        text=True,
    )
    assert stopped.returncode == 130, stopped.stderr
    return stopped.stderr


@pytest.fixture
def world(tmp_path: Path) -> Path:
    path = tmp_path / "w.yaml"
    save_world(generate_clutter(0.1, 3, width=8, height=8, start=(0.8, 0.8), goal=(7.2, 7.2)), path)
    return path


def run_args(world: Path, lib: Path | None, out: Path, trials: int, *extra: object) -> list[str]:
    args = ["run", world, "--trials", trials, "--time-limit", 3, "--out", out]
    if lib is not None:
        args += ["--library", lib]
    return [str(a) for a in [*args, *extra]]


def sins(*args: str, **kwargs: object) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "sins.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
        **kwargs,  # type: ignore[call-overload]
    )


def experiences(out: Path) -> list[int]:
    with (out / "trials.csv").open(newline="") as fh:
        return [int(r["experience"]) for r in csv.DictReader(fh)]


def wait_for(path: Path, proc: subprocess.Popen[str], timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"no {path} after {timeout} s"
        time.sleep(0.02)


def kill(proc: subprocess.Popen[str]) -> None:
    proc.kill()
    proc.communicate(timeout=10)


def leftovers(*folders: Path) -> list[str]:
    """Temp files, journals and lock files left in ``folders``."""
    return sorted(
        p.name for f in folders for p in f.iterdir() if TEMP.search(p.name) or ".lock" in p.name
    )


def assert_consistent(out: Path, lib: Path) -> list[int]:
    """``trials.csv`` is 1, 2, … and ends at the library's experience."""
    exps = experiences(out)
    assert exps == list(range(1, len(exps) + 1)), exps
    assert load_library(lib).experience == exps[-1]
    return exps


def flat(text: str) -> str:
    """``text`` with its line breaks and runs of spaces as one space (a console wraps)."""
    return " ".join(text.split())


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]


# ---------------------------------------------------------------- locks


@pytest.mark.slow
def test_a_library_in_use_is_refused_even_through_a_symlink(tmp_path: Path, world: Path) -> None:
    """Two runs on one library both exited 0 and it kept the trials of only one."""
    lib = tmp_path / "lib.npz"
    first = sins(*run_args(world, lib, tmp_path / "o1", 100000))
    try:
        wait_for(tmp_path / "o1" / "trials.csv", first)
        link = tmp_path / "link.npz"
        link.symlink_to(lib.name)
        for path in (lib, link):
            result = runner.invoke(app, run_args(world, path, tmp_path / "o2", 2))
            assert result.exit_code == 2, (result.stdout, result.stderr)
            line = one_line(result.stderr)
            assert "another run is using this case library" in line, line
            assert f"(process {first.pid})" in line and "--wait" in line, line
            assert not (tmp_path / "o2" / "trials.csv").exists()
    finally:
        kill(first)
    # killed anywhere (-9): the same command continues, and nothing is left over
    again = runner.invoke(app, run_args(world, lib, tmp_path / "o1", 2))
    assert again.exit_code == 0, (again.stdout, again.stderr)
    assert_consistent(tmp_path / "o1", lib)
    assert leftovers(tmp_path, tmp_path / "o1") == []


@pytest.mark.slow
@pytest.mark.parametrize("option", ["--trace", "--animate"])
def test_a_trace_or_animation_outside_out_in_use_is_refused(
    tmp_path: Path, world: Path, option: str
) -> None:
    """Two runs given one --trace (or --animate) file outside their --out: the second is
    refused like a second run on one --out, before it writes anything."""
    shared = tmp_path / "shared" / ("t.csv" if option == "--trace" else "a.gif")
    first = sins(*run_args(world, None, tmp_path / "o1", 100000, option, shared))
    try:
        wait_for(tmp_path / "o1" / "trials.csv", first)
        result = runner.invoke(app, run_args(world, None, tmp_path / "o2", 1, option, shared))
        assert result.exit_code == 2, (result.stdout, result.stderr)
        line = one_line(result.stderr)
        what = "trace" if option == "--trace" else "animation"
        assert f"{shared}: another run is writing this {what}" in line, line
        assert f"(process {first.pid})" in line and "--wait" in line, line
        assert not (tmp_path / "o2").exists()
    finally:
        kill(first)


@pytest.mark.slow
def test_an_out_directory_in_use_is_refused(tmp_path: Path, world: Path) -> None:
    """Two runs into one --out both said they wrote trials.csv; the first one's rows were
    gone."""
    out = tmp_path / "o"
    first = sins(*run_args(world, None, out, 100000, "--learner", "fixed", "--seed", 1))
    try:
        wait_for(out / "trials.csv", first)
        args = run_args(world, None, out, 2, "--learner", "fixed", "--seed", 9, "--fresh")
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (result.stdout, result.stderr)
        line = one_line(result.stderr)
        assert "another run is writing its results there" in line, line
    finally:
        kill(first)
    with (out / "trials.csv").open(newline="") as fh:
        assert {r["seed"] for r in csv.DictReader(fh)} == {"1"}


@pytest.mark.slow
def test_wait_blocks_until_the_other_run_ends(tmp_path: Path, world: Path) -> None:
    """--wait waits for the lock (the OS frees it even on kill -9), then continues the
    library from where the other run left it."""
    lib = tmp_path / "lib.npz"
    first = sins(*run_args(world, lib, tmp_path / "o1", 100000))
    second = None
    try:
        wait_for(tmp_path / "o1" / "trials.csv", first)
        second = sins(*run_args(world, lib, tmp_path / "o2", 3, "--wait"))
        assert second.stderr is not None
        line = second.stderr.readline()
        assert line.startswith("waiting:") and f"(process {first.pid})" in line, line
        time.sleep(0.5)
        assert second.poll() is None  # still waiting
        assert not (tmp_path / "o2" / "trials.csv").exists()
        first.send_signal(signal.SIGKILL)
        _, err = second.communicate(timeout=60)
    finally:
        kill(first)
        if second is not None and second.poll() is None:
            kill(second)
    assert second.returncode == 0, err
    exps = experiences(tmp_path / "o2")
    assert len(exps) == 3 and exps == list(range(exps[0], exps[0] + 3))
    assert load_library(lib).experience == exps[-1]


# ---------------------------------------------------------------- crashes


@pytest.mark.slow
@pytest.mark.parametrize("kill_at", range(1, 7))
def test_rerun_after_kill_9_before_any_write_continues(
    tmp_path: Path, world: Path, kill_at: int
) -> None:
    """kill -9 just before the n-th rename of a 2-trial run (a temp file is then left
    behind too): rerunning the same command continues, repairs and leaves nothing over.
    Before, trials.csv could end one trial ahead of the library and the rerun was
    refused."""
    lib, out = tmp_path / "lib" / "lib.npz", tmp_path / "out"
    args = run_args(world, lib, out, 2)
    env = {**ENV, "KILL_AT": str(kill_at), "KILL_ROOT": str(tmp_path)}
    crashed = subprocess.run(
        [sys.executable, "-c", KILL_BEFORE_REPLACE, *args], env=env, capture_output=True
    )
    assert crashed.returncode in (-signal.SIGKILL, 0), crashed.stderr
    again = runner.invoke(app, args)
    assert again.exit_code == 0, (again.stdout, again.stderr)
    exps = assert_consistent(out, lib)
    assert exps[-1] >= 2
    assert leftovers(out, lib.parent) == []
    notes = [line for line in again.stderr.splitlines() if line.startswith("note:")]
    assert all(len(n) < 300 for n in notes), notes


def test_trials_csv_ahead_of_the_library_is_cut_back(tmp_path: Path, world: Path) -> None:
    """What an older sins left when killed between writing trials.csv and saving the
    library: the rows beyond the library's experience are dropped, with a note."""
    lib, out = tmp_path / "lib.npz", tmp_path / "out"
    assert runner.invoke(app, run_args(world, lib, out, 1)).exit_code == 0
    shutil.copy(lib, tmp_path / "lib1.npz")
    assert runner.invoke(app, run_args(world, lib, out, 2)).exit_code == 0
    shutil.copy(tmp_path / "lib1.npz", lib)  # trials.csv: 1, 2, 3; library: 1
    result = runner.invoke(app, run_args(world, lib, out, 1))
    assert result.exit_code == 0, (result.stdout, result.stderr)
    notes = [line for line in result.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and "dropped 2 row(s) beyond the library's experience 1" in notes[0]
    assert assert_consistent(out, lib) == [1, 2]


def test_trials_csv_behind_the_library_is_refused(tmp_path: Path, world: Path) -> None:
    """Rows missing (no crash makes that: the library is saved only after the journal
    holding its rows): refused in one line, nothing touched."""
    lib, out = tmp_path / "lib.npz", tmp_path / "out"
    assert runner.invoke(app, run_args(world, lib, out, 2)).exit_code == 0
    text = (out / "trials.csv").read_text()
    (out / "trials.csv").write_text("".join(text.splitlines(keepends=True)[:2]))
    before = (lib.read_bytes(), (out / "trials.csv").read_bytes())
    result = runner.invoke(app, run_args(world, lib, out, 1))
    assert result.exit_code == 2
    assert "ends at experience 1 but the case library is at 2" in one_line(result.stderr)
    assert (lib.read_bytes(), (out / "trials.csv").read_bytes()) == before


@pytest.mark.slow
def test_rerun_after_a_file_size_limit_continues(tmp_path: Path, world: Path) -> None:
    """A write failing (here the library, on RLIMIT_FSIZE) left trials.csv one trial ahead."""
    lib, out = tmp_path / "lib.npz", tmp_path / "out"
    assert runner.invoke(app, run_args(world, lib, out, 1)).exit_code == 0
    args = run_args(world, lib, out, 2)  # another command: two trials more
    limit = lib.stat().st_size - 1  # trials.csv fits, the library does not

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))

    failed = subprocess.run(
        [sys.executable, "-m", "sins.cli", *args],
        env=ENV,
        capture_output=True,
        text=True,
        preexec_fn=small_files,
    )
    assert failed.returncode == 1, failed.stderr
    # one line naming the file and the cause (it was "internal error: OSError")
    errors = [line for line in failed.stderr.splitlines() if line.startswith("error:")]
    assert errors == [f"error: {lib}: could not be written (File too large); the file is as "
                      "it was before"], failed.stderr
    assert "internal error" not in failed.stderr
    again = runner.invoke(app, args)
    assert again.exit_code == 0, (again.stdout, again.stderr)
    assert assert_consistent(out, lib) == [1, 2, 3]
    assert leftovers(tmp_path, out) == []


# ---------------------------------------------------------------- symlinks


def test_a_symlinked_library_is_written_through(tmp_path: Path, world: Path) -> None:
    """The link was replaced by a regular file and the file it pointed to left stale."""
    (tmp_path / "store").mkdir()
    real = tmp_path / "store" / "lib.npz"
    link = tmp_path / "lib.npz"
    link.symlink_to(Path("store") / "lib.npz")  # dangling until the first save
    for trials in (2, 3):
        result = runner.invoke(app, run_args(world, link, tmp_path / "out", trials))
        assert result.exit_code == 0, (result.stdout, result.stderr)
        assert link.is_symlink() and os.readlink(link) == os.path.join("store", "lib.npz")
    assert load_library(real).experience == 5
    assert experiences(tmp_path / "out") == [1, 2, 3, 4, 5]
    assert leftovers(tmp_path, tmp_path / "store") == []


# ---------------------------------------------------------------- Ctrl-C, then the same command


def column(out: Path, name: str) -> list[str]:
    with (out / "trials.csv").open(newline="") as fh:
        return [r[name] for r in csv.DictReader(fh)]


@pytest.mark.slow
def test_ctrl_c_then_the_same_command_finishes_the_trials_asked(
    tmp_path: Path, world: Path
) -> None:
    """Ctrl-C at 2/4, the same command: it runs trials 3–4 (not 4 more), says so, and the
    rows read 1–4; once finished, the same command runs nothing and shows those rows, exit
    0; a new --out continues the library with its own trial numbers."""
    lib, out = tmp_path / "lib.npz", tmp_path / "out"
    args = run_args(world, lib, out, 4)
    stderr = ctrl_c_after(2, args)
    assert "interrupted after 2 of 4 trials: the same command finishes the run" in stderr
    assert experiences(out) == [1, 2]
    again = runner.invoke(app, args)
    assert again.exit_code == 0, (again.stdout, again.stderr)
    assert "(4 trials: 2 now, 2 before the interruption;" in again.stdout
    assert assert_consistent(out, lib) == [1, 2, 3, 4]
    assert column(out, "trial") == ["1", "2", "3", "4"]
    files = {p: p.read_bytes() for p in (lib, out / "trials.csv", out / "run.json")}
    pasted = runner.invoke(app, args)  # finished: pasted twice, it runs nothing
    assert pasted.exit_code == 0, pasted.stderr
    assert "nothing to run: " in flat(pasted.stdout)
    assert "finished results of this command (4 trials" in flat(pasted.stdout)
    assert {p: p.read_bytes() for p in files} == files
    times = column(out, "time")
    early, late = (statistics.median(float(t) for t in half) for half in (times[:2], times[2:]))
    assert (
        f"median time: trials 1–2 {early:.1f} s → trials 3–4 {late:.1f} s "
        f"({late / early:.2f}×; medians of 2 trials each)"
    ) in flat(pasted.stdout)
    elsewhere = runner.invoke(app, run_args(world, lib, tmp_path / "more", 2))
    assert elsewhere.exit_code == 0, elsewhere.stderr
    assert experiences(tmp_path / "more") == [5, 6]
    assert column(tmp_path / "more", "trial") == ["1", "2"]


@pytest.mark.slow
def test_after_ctrl_c_another_trials_count_is_another_run(tmp_path: Path, world: Path) -> None:
    """The same command finishes a run; with another --trials it is a new run from the
    library's experience (here 2 more, after 3 of 5)."""
    lib, out = tmp_path / "lib.npz", tmp_path / "out"
    ctrl_c_after(3, run_args(world, lib, out, 5))
    result = runner.invoke(app, run_args(world, lib, out, 2))
    assert result.exit_code == 0, result.stderr
    assert "(2 trials; 5 rows in all;" in result.stdout
    assert assert_consistent(out, lib) == [1, 2, 3, 4, 5]


@pytest.mark.slow
def test_an_interrupted_learner_without_library_cannot_continue(
    tmp_path: Path, world: Path
) -> None:
    out = tmp_path / "out"
    args = run_args(world, None, out, 4)
    stderr = ctrl_c_after(2, args)
    assert "interrupted after 2 of 4 trials: this learner had no --library" in stderr
    before = (out / "trials.csv").read_bytes()
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    line = one_line(result.stderr)
    assert "holds 2 trial(s) of an interrupted run whose learner lived in memory only" in line
    assert "--fresh" in line and "--library FILE.npz" in line
    assert (out / "trials.csv").read_bytes() == before
    assert runner.invoke(app, [*args, "--fresh"]).exit_code == 0
    assert experiences(out) == [1, 2, 3, 4]


@pytest.mark.slow
def test_an_interrupted_fixed_gain_run_continues_as_if_never_stopped(
    tmp_path: Path, world: Path
) -> None:
    """Fixed gains learn nothing: trials 3–4 after Ctrl-C are the uninterrupted run's."""
    whole, out = tmp_path / "whole", tmp_path / "out"
    assert runner.invoke(app, run_args(world, None, whole, 4, "--learner", "fixed")).exit_code == 0
    args = run_args(world, None, out, 4, "--learner", "fixed")
    ctrl_c_after(2, args)
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.stderr
    for name in ("trial", "experience", "time", "path_length", "collisions"):
        assert column(out, name) == column(whole, name), name
    before = (out / "trials.csv").read_bytes()
    again = runner.invoke(app, args)  # finished: nothing to continue, nothing replaced
    assert again.exit_code == 0, again.stderr
    assert "already holds the finished results of this command" in flat(again.stdout)
    assert (out / "trials.csv").read_bytes() == before
