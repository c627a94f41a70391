"""Helpers for the league tests: a tiny suite of small worlds and short trials."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from sins.sim.generate import generate_clutter
from sins.sim.world import save_world

TINY_SUITE: dict[str, Any] = {
    "version": 1,
    "seed": 4,
    "trials": 4,
    "learners": 2,
    "time_limit": 40,
    "early": 2,
    "late": 2,
    "reference": "SINS",
    "families": [
        {"name": "small", "generate": {"kind": "clutter", "clutter": 0.1, "width": 10,
                                       "height": 10},
         "development": [1], "judging": [21, 22]},
        {"name": "file", "worlds": ["tiny10.yaml"]},
    ],
    "arms": [
        {"label": "SINS", "learner": "sins"},
        {"label": "LM", "learner": "momentum"},
        {"label": "fixed", "learner": "fixed"},
    ],
    "quick": {"trials": 2, "learners": 1, "judging": 1, "families": ["small"]},
}
"""2 families (2 + 1 judging worlds) × 3 arms × 2 learners × 4 trials of at most 40 s."""


def write_suite(folder: Path, data: dict[str, Any], name: str = "suite.yaml") -> Path:
    """Write a suite file (and the tiny world it names) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    world = folder / "tiny10.yaml"
    if not world.exists():
        made = generate_clutter(0.15, 1, width=10, height=10, start=(1.5, 1.5), goal=(8.5, 8.5))
        save_world(made, world)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path
