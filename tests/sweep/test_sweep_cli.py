"""``sins sweep`` through typer's test runner, on a throwaway app holding the command
(as ``sins.cli.app`` registers it)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import typer
from click.testing import Result
from typer.testing import CliRunner

from sins.cli.sweep import default_out, sweep_command
from sins.sweep.executors import CONNECT_TIMEOUT

app = typer.Typer(add_completion=False, pretty_exceptions_enable=False)


@app.callback()
def _root() -> None:
    """Test app."""


app.command("sweep")(sweep_command)
runner = CliRunner()


def invoke(*args: object) -> Result:
    return runner.invoke(app, ["sweep", *(str(a) for a in args)])


def _one_line_exit_2(result: Result) -> str:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert "Traceback" not in result.output
    return lines[0]


def test_sweep_runs_and_prints_the_table(make_grid: Callable[..., Path], tmp_path: Path) -> None:
    out = tmp_path / "cli"
    result = invoke(make_grid(learners=2, trials=2), "--out", out, "--workers", "1")
    assert result.exit_code == 0, (result.stdout, result.stderr, result.exception)
    assert "median time (s) per cell" in result.stdout
    assert "E=1" in result.stdout and "E=2" in result.stdout
    assert (out / "trials.csv").is_file() and (out / "cells.csv").is_file()
    again = invoke(make_grid(learners=2, trials=2), "--out", out)
    assert again.exit_code == 0
    assert "resumed: 4 of 4 learners" in again.stdout


def test_bad_grid_is_one_line_exit_2(make_grid: Callable[..., Path], tmp_path: Path) -> None:
    line = _one_line_exit_2(
        invoke(make_grid(factors={"learner.max_cses": [1]}), "--out", tmp_path / "o")
    )
    assert "did you mean 'learner.max_cases'" in line
    line = _one_line_exit_2(invoke(tmp_path / "absent.yaml", "--out", tmp_path / "o"))
    assert "no such file" in line
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_exit_2_within_seconds(
    make_grid: Callable[..., Path], tmp_path: Path
) -> None:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    result = invoke(make_grid(), "--out", tmp_path / "o", "--scheduler", f"tcp://127.0.0.1:{port}")
    line = _one_line_exit_2(result)
    # bounded by the named connect timeout (not a wall-clock window: the machine may be busy)
    assert f"no Dask scheduler answered within {CONNECT_TIMEOUT:g} s" in line
    assert not (tmp_path / "o").exists()  # refused before any work or any file


def test_default_out() -> None:
    assert default_out(Path("experiments/study1.yaml")) == Path("out/study1")


def test_a_one_cell_sweep_prints_its_early_and_late_medians(
    make_grid: Callable[..., Path], tmp_path: Path
) -> None:
    """The figure the README quotes is the one the command prints: the median over the
    first trials against the last, every learner's, the same numbers as trials.csv's."""
    import csv

    import numpy as np

    grid = make_grid(learners=2, trials=4, factors={})
    out = tmp_path / "one"
    result = invoke(grid, "--out", out, "--workers", "1")
    assert result.exit_code == 0, (result.stdout, result.stderr)
    with open(out / "trials.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    early = np.median([float(r["time"]) for r in rows if int(r["experience"]) <= 2])
    late = np.median([float(r["time"]) for r in rows if int(r["experience"]) >= 3])
    line = next(ln for ln in result.stdout.splitlines() if ln.startswith("median time:"))
    assert line == (
        f"median time: trials 1–2 {early:.1f} s → trials 3–4 {late:.1f} s "
        f"({late / early:.2f}×; medians of 4 trials each)"
    )
    assert "E=1–2" in result.stdout and "late/early" in result.stdout
    assert "(1 cell, 2 learners)" in result.stdout
