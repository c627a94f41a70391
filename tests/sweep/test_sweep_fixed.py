"""A fixed navigator as a sweep cell: ``learner.kind: fixed`` (docs/sweep.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from sins.agent.trials import iter_trials
from sins.config import SinsConfig
from sins.learners.fixed import FixedGains
from sins.sim.world import load_world
from sins.sweep import load_grid, run_sweep


def test_fixed_gains_are_the_fixed_navigator(make_grid: Callable[..., Path],
                                             tmp_path: Path) -> None:
    grid_path = make_grid(factors={"learner.kind": ["sins", "fixed"]})
    summary = run_sweep(grid_path, tmp_path / "out", workers=1)
    assert summary.learners_total == 6
    trials = pd.read_csv(tmp_path / "out" / "trials.csv")
    learning = trials[trials["mode"] == "sins"]
    fixed = trials[trials["mode"] == "fixed"]
    assert len(learning) == len(fixed) == 9
    assert (learning["n_cases"] > 0).all()
    assert (fixed["n_cases"] == 0).all()
    # the same trials as the fixed navigator run directly with that learner's seed
    grid = load_grid(grid_path)
    cell = grid.cells[1]
    assert cell.config.learner.kind == "fixed"
    world = load_world(tmp_path / "out" / "worlds" / f"{cell.world.name}.yaml")
    seed = cell.seed(grid.seed, 0)
    direct = [r.result.time for r in iter_trials(world, cell.config, FixedGains(cell.config),
                                                 trials=grid.trials, seed=seed)]
    ours = fixed[fixed["learner"] == 0].sort_values("trial")["time"].tolist()
    assert ours == [round(t, 6) for t in direct]
    assert SinsConfig().learner.kind == "sins"
