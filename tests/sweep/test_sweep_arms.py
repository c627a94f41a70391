"""A grid's named arms (issue 28: the league runs a family as one sweep of every arm):
cells are worlds × arms × factor levels, an ``arm`` column labels them, an arm is the
same learners as a grid of it alone, and two arms of one configuration are refused."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from sweep_helpers import numeric_rows, write_grid

from sins.errors import InputError
from sins.sweep import load_grid, run_sweep

ARMS: dict[str, Any] = {
    "version": 2,
    "worlds": ["tiny10.yaml"],
    "arms": {"SINS": {"learner": "sins"}, "SINS (paper)": {"preset": "paper"},
             "fixed": {"learner": {"kind": "fixed"}}},
    "learners": 2,
    "trials": 2,
    "seed": 5,
    "time_limit": 30,
}


def test_arms_are_cells_with_an_arm_column_and_the_seeds_of_a_grid_of_each(
    tmp_path: Path,
) -> None:
    grid = load_grid(write_grid(tmp_path, ARMS))
    assert [c.arm for c in grid.cells] == ["SINS", "SINS (paper)", "fixed"]
    assert grid.cells[1].config.learner == load_grid(write_grid(
        tmp_path, {**ARMS, "arms": {}, "base": {"preset": "paper"}}, "paper.yaml")).base.learner
    assert "arm" in grid.label_columns and "arm" in grid.extra_columns
    alone = load_grid(write_grid(tmp_path, {**ARMS, "arms": {}, "base": {"learner": "fixed"}},
                                 "fixed.yaml"))
    assert grid.cells[2].seed(grid.seed, 1) == alone.cells[0].seed(alone.seed, 1)
    out = tmp_path / "out"
    run_sweep(tmp_path / "grid.yaml", out, workers=1)
    rows = numeric_rows(out / "trials.csv")
    assert [r["arm"] for r in rows[::4]] == ["SINS", "SINS (paper)", "fixed"]
    assert {r["mode"] for r in rows if r["arm"] == "fixed"} == {"fixed"}
    cells = (out / "cells.csv").read_text(encoding="utf-8").splitlines()
    assert cells[0].split(",")[:4] == ["cell", "world", "clutter", "arm"]


@pytest.mark.parametrize(
    ("arms", "message"),
    [
        ({"a": {"learner": "fixed"}, "b": {"learner": {"kind": "fixed"}}},
         "arm=a and arm=b in tiny10 are the same configuration"),
        ({"a/b": {}}, "'a/b' is not an arm name"),
        ({"x": {"learner": "fixd"}}, "arms.x"),
        ({"x": {"preset": "nope"}}, "unknown configuration 'nope'"),
    ],
)
def test_a_bad_arm_is_one_line(tmp_path: Path, arms: dict[str, Any], message: str) -> None:
    path = write_grid(tmp_path, {**ARMS, "arms": arms})
    with pytest.raises(InputError) as err:
        load_grid(path)
    assert message in str(err.value) and "\n" not in str(err.value)
