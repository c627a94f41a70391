"""run_sweep end to end on the local pool: determinism, outputs, resuming, refusals."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sweep_helpers import TINY_GRID, ProgressLog, assert_same_results, numeric_rows

from sins.agent.trials import TRIAL_COLUMNS, iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.library import load_library
from sins.errors import InputError
from sins.sweep import SweepProgress, SweepSummary, load_grid, run_sweep

Reference = tuple[Path, Path, SweepSummary]


def test_outputs(reference: Reference) -> None:
    grid_path, out, summary = reference
    assert summary.learners_run == 6 and summary.learners_resumed == 0
    assert sorted(p.name for p in (out / "learners").iterdir()) == [
        f"{c:04d}-{k:03d}.csv" for c in range(2) for k in range(3)
    ]
    trials = pd.read_csv(out / "trials.csv")
    assert list(trials.columns[:2]) == ["cell", "learner"]
    assert set(TRIAL_COLUMNS) <= set(trials.columns) and trials.columns[-1] == "wall_time"
    assert len(trials) == 18
    keys = list(zip(trials["cell"], trials["learner"], trials["experience"], strict=True))
    assert keys == sorted(keys)
    assert (trials["trial"] == trials["experience"]).all()
    assert set(trials["max_cases"]) == {5, 10} and (trials["mode"] == "sins").all()
    # Each learner has its own seed; its trials share it.
    assert trials.groupby(["cell", "learner"])["seed"].nunique().eq(1).all()
    assert trials["seed"].nunique() == 6

    cells = pd.read_csv(out / "cells.csv")
    assert list(cells.columns) == [
        "cell",
        "world",
        "clutter",
        "max_cases",
        "experience",
        "median",
        "mean",
        "q1",
        "q3",
        "iqr",
        "n",
        "n_reached",
    ]
    grouped = trials.groupby(["cell", "experience"])["time"]
    expected = grouped.median().round(6).to_numpy()
    np.testing.assert_array_equal(cells["median"].to_numpy(), expected)
    np.testing.assert_allclose(cells["q1"], grouped.quantile(0.25).round(6).to_numpy())
    np.testing.assert_allclose(cells["mean"], grouped.mean().round(6).to_numpy())
    assert (cells["n"] == 3).all()

    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["grid_sha256"] == load_grid(grid_path).sha256
    assert manifest["runs"][-1]["status"] == "complete"
    assert {"numpy", "pymunk", "dask"} <= set(manifest["dependencies"])
    assert load_grid(out / "grid.yaml").sha256 == manifest["grid_sha256"]
    assert [c.first.experience for c in summary.cells] == [1, 1]
    assert [c.last.experience for c in summary.cells] == [3, 3]


def test_a_learner_is_its_seed_replayed(reference: Reference) -> None:
    grid_path, out, _ = reference
    grid = load_grid(grid_path)
    cell = grid.cells[1]
    rows = [r for r in numeric_rows(out / "trials.csv") if r["cell"] == "1" and r["learner"] == "2"]
    learner = SinsLearner(cell.config)
    seed = int(rows[0]["seed"])
    replay = iter_trials(cell.world.world, cell.config, learner, trials=3, seed=seed)
    assert [str(round(r.result.time, 6)) for r in replay] == [r["time"] for r in rows]


def test_two_workers_give_identical_results(reference: Reference, tmp_path: Path) -> None:
    grid_path, ref_out, _ = reference
    summary = run_sweep(
        grid_path, tmp_path / "two", workers=2, scheduler=None, save_libraries=False, progress=None
    )
    assert summary.learners_run == 6
    # The promise is the results, not the schedule: how the OS shares six learners between
    # two processes is its business (under load one process may take all six).
    assert 1 <= len(summary.workers) <= 2
    assert sum(w.learners for w in summary.workers.values()) == 6
    assert_same_results(ref_out, tmp_path / "two")


def test_interrupt_then_resume(
    reference: Reference, tmp_path: Path, make_grid: Callable[..., Path]
) -> None:
    grid_path, ref_out, _ = reference
    out = tmp_path / "out"
    seen: list[SweepProgress] = []

    def stop_after_two(p: SweepProgress) -> None:
        seen.append(p)
        if p.done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            grid_path, out, workers=2, scheduler=None, save_libraries=False, progress=stop_after_two
        )
    assert seen[0].last is None and seen[0].total == 6
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "learners").iterdir()}
    assert len(kept) == 2 and not (out / "trials.csv").exists()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["runs"][-1]["status"] == "interrupted"

    resumed: list[SweepProgress] = []
    summary = run_sweep(
        grid_path, out, workers=1, scheduler=None, save_libraries=False, progress=resumed.append
    )
    # learners whose checkpoint held every trial are written out, not run again
    assert summary.learners_resumed >= 2
    assert summary.learners_run + summary.learners_resumed == 6
    assert resumed[0].done == summary.learners_resumed and resumed[-1].done == 6
    for name, mtime in kept.items():  # finished learners are never redone
        assert (out / "learners" / name).stat().st_mtime_ns == mtime
    assert_same_results(ref_out, out)
    again = run_sweep(
        grid_path, out, workers=1, scheduler=None, save_libraries=False, progress=None
    )
    assert again.learners_run == 0 and again.executor == "nothing to run"
    runs = json.loads((out / "manifest.json").read_text())["runs"]
    assert [r["status"] for r in runs] == ["interrupted", "complete", "complete"]


def test_different_grid_into_same_out_is_refused(
    reference: Reference, make_grid: Callable[..., Path]
) -> None:
    _, ref_out, _ = reference
    before = (ref_out / "trials.csv").read_bytes()
    other = make_grid(factors={"learner.max_cases": [5, 20]})
    differs = r"different grid \(differs in: factors.learner.max_cases\)"
    with pytest.raises(InputError, match=differs):
        run_sweep(other, ref_out, workers=1, scheduler=None, save_libraries=False, progress=None)
    assert (ref_out / "trials.csv").read_bytes() == before


def test_foreign_directory_is_refused(make_grid: Callable[..., Path], tmp_path: Path) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a sweep's results directory"):
        run_sweep(make_grid(), out, workers=1, scheduler=None, save_libraries=False, progress=None)
    with pytest.raises(InputError, match="not both"):
        run_sweep(
            make_grid(),
            tmp_path / "x",
            workers=1,
            scheduler="tcp://127.0.0.1:1",
            save_libraries=False,
            progress=None,
        )


def test_stale_temp_files_are_removed(reference: Reference, tmp_path: Path) -> None:
    grid_path, ref_out, _ = reference
    out = tmp_path / "out"
    (out / "learners").mkdir(parents=True)
    run_sweep(grid_path, out, workers=1, scheduler=None, save_libraries=False, progress=None)
    (out / "learners" / "0000-000.csv").unlink()
    half = out / "learners" / ".0000-000.csv.abc123.tmp"
    half.write_text("cell,learner\n0,0")  # what a kill -9 mid-write leaves
    summary = run_sweep(
        grid_path, out, workers=1, scheduler=None, save_libraries=False, progress=None
    )
    assert summary.learners_run == 1 and not half.exists()
    assert_same_results(ref_out, out)


def test_save_libraries(make_grid: Callable[..., Path], tmp_path: Path) -> None:
    grid = make_grid(learners=1, trials=2)
    out = tmp_path / "libs"
    run_sweep(grid, out, workers=1, scheduler=None, save_libraries=True, progress=None)
    libraries = sorted((out / "libraries").glob("*.npz"))
    assert [p.name for p in libraries] == ["0000-000.npz", "0001-000.npz"]
    library = load_library(libraries[1])
    assert library.experience == 2 and library.shape.max_cases == 10
    trials = pd.read_csv(out / "trials.csv")
    assert library.n_cases == trials.loc[trials["cell"] == 1, "n_cases"].iloc[-1]


def test_extra_factor_columns_and_analysis_reads_them(
    make_grid: Callable[..., Path], tmp_path: Path
) -> None:
    from sins.analysis.data import describe_study, load_trials

    grid = make_grid(factors={"learner.temperature": [0.1, 1.0]}, learners=2, trials=3)
    out = tmp_path / "temp"
    run_sweep(grid, out, workers=1, scheduler=None, save_libraries=False, progress=None)
    trials = pd.read_csv(out / "trials.csv")
    assert trials.columns[-2:].tolist() == ["learner.temperature", "wall_time"]
    cells = pd.read_csv(out / "cells.csv")
    assert "learner.temperature" in cells.columns
    study = describe_study(load_trials(out), out / "trials.csv")
    assert study.factor_names == ["learner.temperature"]
    assert study.n_learners == 4


def test_trials_csv_shape_matches_cells(reference: Reference) -> None:
    _, out, summary = reference
    assert summary.trials_per_learner == TINY_GRID["trials"]
    assert (
        len(numeric_rows(out / "trials.csv")) == summary.learners_total * summary.trials_per_learner
    )


def test_pool_workers_report_every_trial(reference: Reference, tmp_path: Path) -> None:
    """Per-trial progress from the local pool's workers (a manager queue): the trials bar
    moves with each trial, not with each learner, and the numbers do not change."""
    grid_path, ref_out, ref = reference
    out = tmp_path / "out"
    log = ProgressLog()
    run_sweep(grid_path, out, workers=2, scheduler=None, save_libraries=False, progress=log)
    log.check(ref.learners_total, ref.trials_per_learner)
    assert_same_results(ref_out, out)
    resumed = ProgressLog()  # nothing left to run: the count starts at the total
    run_sweep(grid_path, out, workers=2, scheduler=None, save_libraries=False, progress=resumed)
    assert [p.trials_done for p in resumed.reports] == [ref.learners_total * ref.trials_per_learner]
