"""The tuners in a sweep (issue 28): a sweep over ``learner.kind: [tpe, cmaes]`` gives
each learner the rows of ``sins run``, and one interrupted mid-batch continues from every
learner's last trial (its checkpoint holds the tuner's history) with the rows of an
uninterrupted run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from sweep_helpers import assert_same_results, numeric_rows, write_grid

import sins
from sins.learners import make_learner
from sins.sweep import SweepProgress, run_sweep

GRID: dict[str, Any] = {
    "version": 2,
    "worlds": ["tiny10.yaml"],
    "factors": {"learner.kind": ["tpe", "cmaes"]},
    "learners": 2,
    "trials": 5,
    "seed": 3,
    "time_limit": 40,
}


def test_an_interrupted_sweep_of_tuners_continues_each_from_its_history(
    tmp_path: Path, serial_sweeps: None
) -> None:
    grid = write_grid(tmp_path, GRID)
    whole = tmp_path / "whole"
    run_sweep(grid, whole, batch=4)
    rows = numeric_rows(whole / "trials.csv")
    assert {r["mode"] for r in rows} == {"tpe", "cmaes"}

    seen = 0

    def stop(p: SweepProgress) -> None:
        nonlocal seen
        if p.event == "trial":
            seen += 1
            if seen == 11:
                raise KeyboardInterrupt

    cut = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, cut, batch=4, progress=stop)
    assert list((cut / "partial").glob("*.ckpt"))
    again: list[SweepProgress] = []
    run_sweep(grid, cut, batch=1, progress=again.append)
    assert again[0].trials_done == 11  # no finished trial is run again
    assert len([p for p in again if p.event == "trial"]) == 20 - 11
    assert_same_results(whole, cut)


def test_a_sweeps_tuner_runs_the_trials_of_sins_run(tmp_path: Path) -> None:
    grid = write_grid(tmp_path, {**GRID, "factors": {"learner.kind": ["cmaes"]}, "learners": 1})
    out = tmp_path / "out"
    run_sweep(grid, out, workers=1)
    swept = [float(r["time"]) for r in numeric_rows(out / "trials.csv")]
    config = sins.Config(learner={"kind": "cmaes"}, trial={"time_limit": 40})
    seed = int(numeric_rows(out / "trials.csv")[0]["seed"])
    alone = sins.run_trials(tmp_path / "tiny10.yaml", make_learner(config), trials=5, seed=seed)
    assert swept == [r.time for r in alone]
