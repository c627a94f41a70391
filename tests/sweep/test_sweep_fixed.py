"""A fixed navigator as a sweep cell: ``cbr.enabled: false`` (docs/sweep.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from sins.agent.trials import iter_trials, static_tuner
from sins.config import SinsConfig
from sins.sim.world import load_world
from sins.sweep import load_grid, run_sweep


def test_a_disabled_cbr_is_the_fixed_navigator(make_grid: Callable[..., Path],
                                                tmp_path: Path) -> None:
    grid_path = make_grid(factors={"cbr.enabled": [True, False]})
    summary = run_sweep(grid_path, tmp_path / "out", workers=1)
    assert summary.learners_total == 6
    trials = pd.read_csv(tmp_path / "out" / "trials.csv")
    learning = trials[trials["cbr.enabled"].astype(str) == "True"]
    fixed = trials[trials["cbr.enabled"].astype(str) == "False"]
    assert set(learning["mode"]) == {"learning"} and (learning["n_cases"] > 0).all()
    assert set(fixed["mode"]) == {"static"} and (fixed["n_cases"] == 0).all()
    # the same trials as the fixed navigator run directly with that learner's seed
    grid = load_grid(grid_path)
    cell = grid.cells[1]
    world = load_world(tmp_path / "out" / "worlds" / f"{cell.world.name}.yaml")
    seed = cell.seed(grid.seed, 0)
    direct = [r.result.time for r in iter_trials(world, cell.config, static_tuner(cell.config),
                                                 trials=grid.trials, seed=seed)]
    ours = fixed[fixed["learner"] == 0].sort_values("trial")["time"].tolist()
    assert ours == [round(t, 6) for t in direct]
    assert SinsConfig().cbr.enabled is True
