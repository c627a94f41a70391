"""Issue 29's BARN check: does experience lower the success of SINS on BARN worlds?

BARN's worlds (Perille et al. 2020; the ICRA BARN Challenge) are not shipped but two
(``worlds/barn/``): give the folder of the challenge's Gazebo files
(``Daffan/the-barn-challenge``, ``jackal_helper/worlds/BARN/``) with ``--barn DIR``. Its
worlds are taken in the order of their number, those the league judges on
(``experiments/league.yaml``: worlds 1 and 111) left out, the first ``--worlds`` (50) of
the rest. Every arm learns on every world (``--learners`` per world × 10 trials, the
challenge's protocol: the goal within 1 m in 100 s, the default robot as large and as fast
as the challenge's Jackal baseline), through ``sins compare`` (a league of one family, no
headroom; resumable in ``--out``). Success is the challenge's: the goal reached with no
collision. Reported per arm: success on trial 1 and on trials 6–10 with 95 % intervals
(bootstrap over worlds), the change between them paired by world, the median time and the
challenge's mean score late.

``python -m benchmarks.barn --barn DIR`` (``make bench-barn BARN=DIR``) →
``benchmarks/barn.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from benchmarks.run import packages
from sins.fileio import atomic_write_text
from sins.league.compare import collect_trials, run_compare
from sins.league.suite import load_suite
from sins.maps.barn_metric import barn_score

ROOT = Path(__file__).resolve().parents[1]
LEAGUE_WORLDS = {1, 111}
"""The BARN worlds ``experiments/league.yaml`` judges on: left out here."""
ARMS = [
    {"label": "SINS", "learner": "sins"},
    {"label": "SINS (directed)", "learner": "sins", "config": {"preset": "directed"}},
    {"label": "Learning Momentum", "learner": "momentum"},
    {"label": "fixed", "learner": "fixed"},
]
TRIALS = 10
RESAMPLES = 2000


def barn_worlds(folder: Path, n: int) -> list[Path]:
    """The first ``n`` of ``folder``'s ``world_N.world`` files by ``N``, the league's left
    out; refused (``ValueError``) when there are fewer."""
    found = []
    for path in folder.glob("world_*.world"):
        match = re.fullmatch(r"world_(\d+)\.world", path.name)
        if match and int(match.group(1)) not in LEAGUE_WORLDS:
            found.append((int(match.group(1)), path.resolve()))
    if len(found) < n:
        raise ValueError(f"{folder} holds {len(found)} BARN worlds besides the league's, "
                         f"not {n}")
    return [path for _, path in sorted(found)[:n]]


def suite_document(worlds: list[Path], learners: int) -> dict[str, Any]:
    """The league of one family, the BARN worlds, with :data:`ARMS`."""
    return {
        "version": 1, "seed": 1, "trials": TRIALS, "learners": learners, "time_limit": 100,
        "early": 1, "late": 5, "reference": "SINS",
        "families": [{"name": "barn", "worlds": [str(w) for w in worlds], "time_limit": 100,
                      "config": {"trial": {"goal_tolerance": 1.0}}}],
        "arms": ARMS,
    }


def _interval(per_world: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """The 95 % bootstrap interval (over worlds) of the mean of ``per_world``."""
    picks = rng.integers(0, per_world.shape[0], size=(RESAMPLES, per_world.shape[0]))
    means = per_world[picks].mean(axis=1)
    return float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975))


def _never(trials: pd.DataFrame) -> int:
    """How many worlds no trial of any arm succeeds on (the goal reached, no collision)."""
    ok = trials["reached"].astype(bool) & (trials["collisions"] == 0)
    return int((~ok.groupby(trials["world"]).any()).sum())


def report(trials: pd.DataFrame, optimal: dict[str, float]) -> list[str]:
    """The table: per arm, success on trial 1 and trials 6–10, their change by world."""
    rng = np.random.default_rng(29)
    trials = trials.assign(success=trials["reached"].astype(bool) & (trials["collisions"] == 0))
    lines = [
        "| arm | success, trial 1 | success, trials 6–10 | late − trial 1 (by world) "
        "| median time 6–10 (s) | score 6–10 |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for arm, rows in trials.groupby("arm", sort=False):
        first = rows[rows["trial"] == 1].groupby("world")["success"].mean()
        late_rows = rows[rows["trial"] >= TRIALS - 4]
        late = late_rows.groupby("world")["success"].mean()
        change = (late - first).to_numpy()
        score = np.mean([
            barn_score(bool(ok), float(t), optimal[str(w)])
            for ok, t, w in zip(late_rows["success"], late_rows["time"], late_rows["world"],
                                strict=True)
        ])
        a, b = _interval(first.to_numpy(), rng)
        c, d = _interval(late.to_numpy(), rng)
        e, f = _interval(change, rng)
        lines.append(
            f"| {arm} | {first.mean():.0%} [{a:.0%}, {b:.0%}] | {late.mean():.0%} "
            f"[{c:.0%}, {d:.0%}] | {change.mean():+.1%} [{e:+.1%}, {f:+.1%}] "
            f"| {late_rows['time'].median():.1f} | {score:.3f} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--barn", type=Path, required=True,
                        help="the folder of BARN's world_N.world files")
    parser.add_argument("--worlds", type=int, default=50)
    parser.add_argument("--learners", type=int, default=2)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "bench-barn")
    parser.add_argument("--report", type=Path, default=ROOT / "benchmarks" / "barn.md")
    args = parser.parse_args()
    start = time.perf_counter()
    worlds = barn_worlds(args.barn, args.worlds)
    args.out.mkdir(parents=True, exist_ok=True)
    suite_path = args.out / "suite.yaml"
    atomic_write_text(suite_path, yaml.safe_dump(suite_document(worlds, args.learners),
                                                 sort_keys=False))
    run_compare(suite_path, args.out / "league", workers=args.workers,
                progress=lambda p: print(f"{p}", flush=True))
    suite = load_suite(suite_path)
    trials = collect_trials(suite, args.out / "league")
    family = suite.families[0]
    optimal = {w.name: float((w.world.generator or {})["optimal_time"]) for w in family.judging}
    names = [w.stem.removeprefix("world_") for w in worlds]
    lines = [
        "# BARN: does experience lower success? (issue 29)",
        "",
        f"`python -m benchmarks.barn --barn DIR` (`make bench-barn BARN=DIR`): sins, "
        f"{platform.machine()}, {os.cpu_count()} cores, workers: {args.workers}, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{time.perf_counter() - start:.0f} s wall (a rerun reads the finished league); "
        f"{packages()}.",
        "",
        f"{len(worlds)} BARN worlds (numbers {', '.join(names)}; the league's 1 and 111 "
        f"left out), {args.learners} learners per world and arm × {TRIALS} trials, each "
        "from nothing, through `sins compare` (one family, no headroom). The challenge's "
        "protocol: the goal within 1 m in 100 s, success = reached with no collision; "
        "its score = success × OT / clip(AT, 2·OT, 8·OT). Intervals: 95 %, bootstrap "
        f"over worlds ({RESAMPLES} resamples); the change is each world's success late "
        f"less on trial 1, averaged. {_never(trials)} of the {len(worlds)} worlds no arm "
        "succeeds on in any trial.",
        "",
        *report(trials, optimal),
        "",
    ]
    atomic_write_text(args.report, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
