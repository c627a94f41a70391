"""Helpers for the sweep tests: the tiny grid, writing it, comparing results."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import yaml

from sins.sim.generate import generate_clutter
from sins.sim.world import save_world

TINY_GRID: dict[str, Any] = {
    "version": 2,
    "worlds": ["tiny10.yaml"],
    "factors": {"learner.max_cases": [5, 10]},
    "learners": 3,
    "trials": 3,
    "seed": 7,
    "time_limit": 40,
}
"""2 cells × 3 learners × 3 trials of at most 40 simulated seconds (~0.1 s a learner)."""


def write_grid(folder: Path, data: dict[str, Any], name: str = "grid.yaml") -> Path:
    """Write a grid file (and the tiny world it names) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    world = folder / "tiny10.yaml"
    if not world.exists():
        made = generate_clutter(0.15, 1, width=10, height=10, start=(1.5, 1.5), goal=(8.5, 8.5))
        save_world(made, world)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def numeric_rows(path: Path) -> list[dict[str, str]]:
    """A results CSV's rows as text, without the one non-deterministic column."""
    with path.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        row.pop("wall_time", None)
    return rows


def assert_same_results(a: Path, b: Path) -> None:
    """Two results directories hold identical trials (bit for bit except wall_time)."""
    assert numeric_rows(a / "trials.csv") == numeric_rows(b / "trials.csv")
    assert (a / "cells.csv").read_bytes() == (b / "cells.csv").read_bytes()


class ProgressLog:
    """A sweep's progress callback that keeps every report, and checks what per-trial
    progress promises: every trial reported once per run of its learner, each learner's
    trials before the learner itself, and a trial count that only grows to the total."""

    def __init__(self) -> None:
        self.reports: list[Any] = []

    def __call__(self, p: Any) -> None:
        self.reports.append(p)

    def check(self, learners: int, trials: int) -> None:
        assert self.reports[0].event == "start"
        events = [p for p in self.reports if p.event == "trial"]
        assert len(events) >= learners * trials
        done = [p.trials_done for p in self.reports]
        assert done == sorted(done) and done[-1] == learners * trials
        seen: dict[Any, int] = {}
        for p in self.reports[1:]:
            if p.event == "trial":
                seen[p.last] = seen.get(p.last, 0) + 1
            else:
                assert seen.get(p.last, 0) >= trials, (p.last, seen)
        assert sum(p.event == "learner" for p in self.reports) == learners
