"""Why the navigator is fragile to sonar noise (issue 30's question), measured on the
development worlds of :mod:`benchmarks.learnlab` (``dev``: 15 % clutter, seeds 201–204).

Gaussian range noise (``robot.sonar.noise_sd``) against the avoid-obstacle schema's
reflex: inside the safety margin (0.15 m) an echo repels with ``margin_magnitude`` (100
× v_max, the paper's "very large" value), not with the gain. A noisy reading of an
obstacle 0.3 m away falls inside the margin now and then; each time the robot is thrown
back. The first table is the fixed centre gains at each noise level and reflex
magnitude — time, physical collisions (bumps) and virtual collisions (the nearest echo
entering the margin, the paper's count on the real robot); the second the learners at one
noise level with and without the reflex, 30 trials each.

``make bench-noise`` writes ``benchmarks/noise.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from benchmarks.learnlab import arm_seed, world_set
from sins.config import SinsConfig
from sins.engine import LearnerJob, run_lockstep
from sins.learners import make_learner
from sins.sim.world import World
from sins.sweep.factors import set_path

ROOT_SEED = 2026
NOISE = (0.0, 0.05, 0.1, 0.2, 0.3)
"""Sonar range noise σ (m) of the first table."""
MAGNITUDES = (100.0, 10.0, 1.0)
"""Reflex magnitudes of the first table (100: the default)."""
LEARNING_NOISE = 0.1
"""The second table's noise σ (m)."""

Task = tuple[World, dict[str, Any], int, int]
"""World, dotted overrides of the defaults, seed, trials."""


def _config(overrides: dict[str, Any]) -> SinsConfig:
    data: dict[str, Any] = {}
    for path, value in overrides.items():
        set_path(data, path, value)
    return SinsConfig.model_validate(data)


def _run(batch: Sequence[Task]) -> list[list[tuple[float, bool, int, int]]]:
    """Learners in lockstep; per learner, per trial (time, reached, collisions, virtual)."""
    jobs = []
    for world, overrides, seed, trials in batch:
        config = _config(overrides)
        jobs.append(LearnerJob(world, config, make_learner(config), trials, seed))
    return [
        [
            (r.result.time, r.result.reached, r.result.collisions, r.result.virtual_collisions)
            for r in records
        ]
        for records in run_lockstep(jobs)
    ]


def _arm(
    pool: ProcessPoolExecutor,
    worlds: Sequence[World],
    overrides: dict[str, Any],
    learners: int,
    trials: int,
    tag: str,
) -> list[list[tuple[float, bool, int, int]]]:
    tasks: list[Task] = [
        (w, overrides, arm_seed(ROOT_SEED, tag, w.name, w.seed, i), trials)
        for w in worlds
        for i in range(learners)
    ]
    half = max(1, -(-len(tasks) // 2))
    return [out for part in pool.map(_run, [tasks[:half], tasks[half:]]) for out in part]


def _cells(runs: list[list[tuple[float, bool, int, int]]], trials: slice) -> tuple[float, ...]:
    rows = [row for run in runs for row in run[trials]]
    return (
        statistics.median(r[0] for r in rows),
        sum(r[1] for r in rows) / len(rows),
        statistics.mean(r[2] for r in rows),
        statistics.mean(r[3] for r in rows),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/noise.md"))
    parser.add_argument("--learners", type=int, default=3)
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--learning-trials", type=int, default=30)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    worlds = world_set("dev")
    start = time.perf_counter()
    fixed = {"learner.kind": "fixed"}
    lines = [
        "# Sonar noise and the safety margin's reflex (development worlds)",
        "",
        f"`make bench-noise`: sins, {platform.machine()}, {os.cpu_count()} cores, "
        f"{args.workers} workers, {time.strftime('%Y-%m-%d')}, WALL s wall; root seed "
        f"{ROOT_SEED}. Worlds: the `dev` set of `benchmarks/learnlab.py` (15 % clutter, "
        "seeds 201–204). Times are simulated seconds (300 when the goal is not reached); "
        "collisions are bumps, virtual collisions the nearest echo entering the 0.15 m "
        "safety margin (counted on the noisy readings, as a real robot counts them).",
        "",
        "## Fixed centre gains",
        "",
        f"{len(worlds)} worlds × {args.learners} learners × {args.trials} trials per row "
        "(each trial its own noise stream).",
        "",
        "| noise σ (m) | reflex magnitude | median time (s) | reached | collisions / trial "
        "| virtual collisions / trial |",
        "|---|---|---|---|---|---|",
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        for sd in NOISE:
            for magnitude in MAGNITUDES:
                over = {
                    **fixed,
                    "robot.sonar.noise_sd": sd,
                    "navigator.margin_magnitude": magnitude,
                }
                runs = _arm(pool, worlds, over, args.learners, args.trials, "fixed")
                t, reached, bumps, virtual = _cells(runs, slice(None))
                note = " (default)" if magnitude == 100.0 else ""
                lines.append(
                    f"| {sd:g} | {magnitude:g}{note} | {t:.1f} | {reached:.0%} | {bumps:.2f} "
                    f"| {virtual:.1f} |"
                )
        n = args.learning_trials
        lines += [
            "",
            f"## Learners at noise σ = {LEARNING_NOISE:g} m",
            "",
            f"{len(worlds)} worlds × {args.learners} learners × {n} trials, from nothing; "
            f"early is trials 1–5, late trials {n - 4}–{n}.",
            "",
            "| learner | reflex magnitude | early (s) | late (s) | late / early | "
            "late collisions / trial | late virtual collisions / trial |",
            "|---|---|---|---|---|---|---|",
        ]
        for kind in ("fixed", "sins", "momentum"):
            for magnitude in (100.0, 1.0):
                over = {
                    "learner.kind": kind,
                    "robot.sonar.noise_sd": LEARNING_NOISE,
                    "navigator.margin_magnitude": magnitude,
                }
                runs = _arm(pool, worlds, over, args.learners, n, "learning")
                early = _cells(runs, slice(0, 5))
                late = _cells(runs, slice(n - 5, n))
                lines.append(
                    f"| {kind} | {magnitude:g} | {early[0]:.1f} | {late[0]:.1f} | "
                    f"{late[0] / early[0]:.2f} | {late[2]:.2f} | {late[3]:.1f} |"
                )
    text = "\n".join(lines) + "\n"
    args.out.write_text(text.replace("WALL s", f"{time.perf_counter() - start:.0f} s"))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
