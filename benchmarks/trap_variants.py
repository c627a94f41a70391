"""Learning variants for traps, on development worlds only (results: ``traps-variants.md``).

``python -m benchmarks.trap_variants --set canyons|dev [--arm NAME …] [--learners 3]``
runs each arm (:data:`ARMS`) as ``learners`` independent learners × 10 trials in every
world of the set and prints, per arm, the success rate of trials 1–2 and 6–10, the
median time of both (a failure counts as the 300 s limit) and the success per world.

World sets, both for development (nothing here is judged; ``make bench-traps`` judges on
its own ``judge`` worlds):

* ``canyons`` — ``worlds/box-canyon.yaml`` and five hand-made traps without clutter
  (:func:`canyon_worlds`): box canyons 6 × 4, 7 × 5 (off the line), 9 × 3 and 5 × 6 m
  facing the start, and a 2.4 m wide dead-end corridor 9 m deep beside a wall;
* ``dev`` — the first four development worlds of ``make bench-traps``
  (``generate_traps`` seeds 401–404, named ``trap401`` …: traps in a row in 5 % clutter).

Learners are seeded as in :mod:`benchmarks.learnlab` (common random numbers: every arm
sees the same trial seeds).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from benchmarks.learnlab import ROOT, Arm, arm_seed, map_learners
from sins.sim.traps import generate_traps
from sins.sim.world import World, load_world, world_from_dict

TRIALS = 10
SEED = 2026
WIDE = {"ranges.goal_gain": [0.0, 2.0], "ranges.noise_persistence": [1.0, 100.0]}
"""Ranges that can express an escape: goal gain down to 0, noise held up to 10 s."""
STUCK = {"cbr.stuck_window": 10}

ARMS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {"preset": "paper"},
    "wide": WIDE,
    "best": {"cbr.motion": "best"},
    "best+wide": {"cbr.motion": "best", **WIDE},
    "stuck10": STUCK,
    "stuck10+wide": {**STUCK, **WIDE},
    "stuck10+hold10+wide": {**STUCK, "cbr.stuck_hold": 10, **WIDE},
    "stuck10+hold30+wide": {**STUCK, "cbr.stuck_hold": 30, **WIDE},
    "stuck10+hold30": {**STUCK, "cbr.stuck_hold": 30},
    "stuck10+hold30+wide+pool1": {
        **STUCK,
        "cbr.stuck_hold": 30,
        "cbr.reward_pooling": 1.0,
        **WIDE,
    },
    "stuck10+hold30+wide+shared": {
        **STUCK,
        "cbr.stuck_hold": 30,
        "cbr.stuck_table": "shared",
        **WIDE,
    },
    "stuck10+hold30+wide+shared+select-best": {
        **STUCK,
        "cbr.stuck_hold": 30,
        "cbr.stuck_table": "shared",
        "cbr.adaptation": "select-best",
        **WIDE,
    },
    "stuck10+hold15+wide+shared+select-best": {
        **STUCK,
        "cbr.stuck_hold": 15,
        "cbr.stuck_table": "shared",
        "cbr.adaptation": "select-best",
        **WIDE,
    },
    "wide@1.0,1.0,1.0,100": WIDE,
    "cautious+wide@1.0,1.0,1.0,100": {"preset": "cautious", **WIDE},
    "stuck10+hold30+wide+shared+select-best@1.0,1.0,1.0,100": {
        **STUCK,
        "cbr.stuck_hold": 30,
        "cbr.stuck_table": "shared",
        "cbr.adaptation": "select-best",
        **WIDE,
    },
    "fixed@1.0,1.0,1.0,100": WIDE,
    "fixed@1.0,0.5,1.0,20": {},
    "fixed@0.3,2.0,0.5,10": {},
}
"""Arms by name; ``fixed@G_o,G_g,G_n,P_n`` is the fixed navigator with those gains (and
the ranges of its overrides); ``NAME@G_o,…`` a learner started from them."""


def _canyon(name: str, width: float, depth: float, cx: float, bottom: float) -> World:
    half = width / 2
    wall = [[cx - half, bottom], [cx - half, bottom + depth]]
    wall += [[cx + half, bottom + depth], [cx + half, bottom]]
    return _world(name, [wall])


def _world(name: str, walls: list[list[list[float]]]) -> World:
    data = {
        "format": "sins-world",
        "version": 1,
        "units": "m",
        "meta": {"kind": "hand-trap"},
        "arena": {"width": 30.0, "height": 30.0},
        "start": [15.0, 3.0],
        "goal": [15.0, 27.0],
        "obstacles": [],
        "walls": walls,
    }
    return world_from_dict(data, name, name=name)


def canyon_worlds() -> list[World]:
    """The ``canyons`` set (start (15, 3), goal (15, 27) in a 30 × 30 m arena)."""
    corridor = [[[13.8, 9.0], [13.8, 18.0], [16.2, 18.0], [16.2, 9.0]], [[10.8, 8.0], [10.8, 14.0]]]
    return [
        load_world(ROOT / "worlds" / "box-canyon.yaml"),
        _canyon("c6x4", 6.0, 4.0, 15.0, 12.0),
        _canyon("c7x5off", 7.0, 5.0, 16.5, 12.0),
        _canyon("c9x3", 9.0, 3.0, 15.0, 13.0),
        _canyon("c5x6", 5.0, 6.0, 14.0, 11.0),
        _world("corridor", corridor),
    ]


def world_set(name: str) -> list[World]:
    if name == "canyons":
        return canyon_worlds()
    # Named by seed: learners are seeded by world name (and the results name worlds).
    return [dataclasses.replace(generate_traps(s), name=f"trap{s}") for s in range(401, 405)]


def run(pool: ProcessPoolExecutor, name: str, worlds: list[World], learners: int) -> str:
    """One arm's line of results."""
    overrides = ARMS[name]
    fixed = name.startswith("fixed@")
    start = name.partition("@")[2]
    gains = tuple(float(g) for g in start.split(",")) if start else None
    arm = Arm(name, overrides, fixed=fixed)
    tasks = [
        (arm, gains, w, arm_seed(SEED, w.name, i), TRIALS) for w in worlds for i in range(learners)
    ]
    results = map_learners(pool, tasks)
    shape = (len(worlds), learners, TRIALS)
    t = np.array([r["time"] for r in results]).reshape(shape)
    ok = np.array([r["reached"] for r in results]).reshape(shape)
    early, late = slice(0, 2), slice(5, 10)
    per_world = " ".join(f"{w.name}:{ok[i].mean():.0%}" for i, w in enumerate(worlds))
    return (
        f"| {name} | {ok[..., early].mean():.0%} | {ok[..., late].mean():.0%} | "
        f"{np.median(t[..., early]):.1f} | {np.median(t[..., late]):.1f} | {per_world} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="canyons", choices=["canyons", "dev"])
    parser.add_argument("--arm", action="append", choices=list(ARMS), default=[])
    parser.add_argument("--learners", type=int, default=3)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    worlds = world_set(args.set)
    print("| arm | success 1–2 | success 6–10 | median 1–2 (s) | median 6–10 (s) | per world |")
    print("|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        for name in args.arm or list(ARMS):
            t0 = time.perf_counter()
            print(
                run(pool, name, worlds, args.learners), f"<!-- {time.perf_counter() - t0:.0f} s -->"
            )


if __name__ == "__main__":
    main()
