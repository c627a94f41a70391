"""The hand rule of issue 17 on the trap worlds of ``make bench-traps``: a reference ceiling.

A situation rule, not a learning method (and not a registered learner): every control
interval (:data:`CONTROL_INTERVAL`, SINS' default ``learner.control_interval``, 1 s) it
compares the robot's distance to the goal (odometry) with the distance one interval
earlier. An interval makes *progress* when that distance shrank. After :data:`PATIENCE`
intervals in a row without progress it holds the escape gains :data:`ESCAPE` for ``hold``
intervals, then goes back to :data:`NORMAL` and counts afresh; intervals inside a hold
are not counted. Gains as (obstacle gain, goal gain, noise
gain, noise persistence in steps), within the wide ranges (goal gain [0, 2], persistence
[1, 100] steps) that :data:`benchmarks.traps.WIDE_RANGES` names.

``python -m benchmarks.trap_handrule [--holds 5,15,30] [--episodes 4] [--sets dev,judge]``
runs it through the ordinary trial loop (:func:`sins.agent.trials.iter_trials`) on the trap
worlds of :mod:`benchmarks.traps` (both sets), ``episodes`` episodes per world, each with
the learner seed the benchmark's sweeps would give a fixed navigator with the wide ranges
in that world (:func:`sins.sweep.seeding.learner_seed`, root seed
:data:`benchmarks.traps.SEED`), and prints one Markdown row per set and hold: success
rate and median time (a failure counts as 300 s) with 95 % intervals from a bootstrap
over worlds, and the success per world. ``--paths PNG`` draws the failed episodes' paths
of the longest hold (holds in red). Results: ``benchmarks/traps-variants.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from benchmarks.traps import SEED, TIME_LIMIT, TRAP_SETS, _fixed, bootstrap, trap_worlds
from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Percept
from sins.agent.params import SchemaParams
from sins.agent.perception import Perceiver
from sins.agent.trials import iter_trials
from sins.cbr.settings import SinsSettings
from sins.config import SinsConfig
from sins.learners import IntervalSpec
from sins.sim.world import World
from sins.sweep.seeding import cell_identity, learner_seed
from sins.sweep.worlds import world_digest

NORMAL = SchemaParams(0.3, 2.0, 0.3, 10.0)
"""Gains outside a hold: goal-seeking (close to the clutter-tuned gains)."""
ESCAPE = SchemaParams(1.0, 0.0, 1.0, 100.0)
"""Gains of a hold: no goal attraction, strong noise held 10 s (100 steps of 0.1 s)."""
PATIENCE = 3
"""Intervals in a row without progress before a hold."""
HOLDS = (5, 15, 30)
"""Hold lengths (intervals) measured; the issue's rule holds 30."""
CONTROL_INTERVAL = SinsSettings().control_interval
"""The rule's control interval (s): SINS' default (the runs' learner is fixed gains,
which has none)."""


def config() -> SinsConfig:
    """The configuration of the runs: the benchmark's fixed navigator with the wide ranges
    on the paper's three schemas (a rule of gains alone: no avoid-past schema; robot, time
    limit and control interval at their defaults)."""
    return SinsConfig.model_validate(_fixed(three=True))


class HandRule:
    """The hand rule as a :class:`sins.learners.Learner` (not registered): :data:`NORMAL`,
    or :data:`ESCAPE` for ``hold`` control intervals after :data:`PATIENCE` intervals in a
    row in which the goal distance did not shrink. The trial loop hands it every finished
    interval of ``control_interval`` s; ``holds`` lists the start times (s) of this
    trial's holds."""

    kind = "hand-rule"
    experience = 0
    """It keeps nothing from one trial to the next."""

    def __init__(self, hold: int, control_interval: float = CONTROL_INTERVAL) -> None:
        self.hold = hold
        self.control_interval = control_interval
        self.intervals = IntervalSpec(control_interval)
        self.holds: list[float] = []
        self._goal = np.zeros(2)
        self._last = 0.0
        self._without = 0
        self._left = 0

    def _distance(self, percept: Percept) -> float:
        return math.hypot(
            float(self._goal[0] - percept.pose[0]), float(self._goal[1] - percept.pose[1])
        )

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        self._goal = np.asarray(goal, dtype=np.float64)
        self._last = self._distance(start)
        self._without = 0
        self._left = 0
        self.holds = []
        return NORMAL

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        distance = self._distance(percept)
        progress = distance < self._last
        self._last = distance
        if self._left:
            self._left -= 1
        else:
            self._without = 0 if progress else self._without + 1
            if self._without >= PATIENCE:
                self._without = 0
                self._left = self.hold
                self.holds.append(percept.time)
        return ESCAPE if self._left else NORMAL

    def end_trial(self, reached: bool) -> None:
        return None

    def dead_ends(self, place: str) -> DeadEnds | None:
        return None


@dataclass(frozen=True)
class Episode:
    world: str
    index: int
    hold: int
    reached: bool
    time: float
    holds: list[float]
    path: NDArray[np.float64]


def episode_seed(world: World, k: int) -> int:
    """The learner seed the benchmark's sweeps give learner ``k`` of :func:`config` in
    ``world``."""
    return learner_seed(SEED, cell_identity(config(), world_digest(world)), k)


def run_episode(task: tuple[World, int, int]) -> Episode:
    """One episode (one trial) of the hand rule holding ``hold`` intervals, learner ``k``."""
    world, k, hold = task
    cfg = config()
    rule = HandRule(hold)
    (record,) = iter_trials(world, cfg, rule, trials=1, seed=episode_seed(world, k))
    r = record.result
    return Episode(world.name, k, hold, r.reached, r.time, list(rule.holds), r.path)


def row(set_name: str, hold: int, episodes: list[Episode], worlds: list[World]) -> str:
    """One Markdown row: success and median time with bootstrap intervals, per world."""
    names = [w.name for w in worlds]
    per = [[e for e in episodes if e.world == n] for n in names]
    reached = np.array([[e.reached for e in p] for p in per], dtype=float)
    times = np.array([[e.time for e in p] for p in per])
    rate = bootstrap(reached, lambda a: 100.0 * float(np.mean(a)))
    median = bootstrap(times, lambda a: float(np.median(a)))
    worlds_text = " ".join(
        f"{n.removeprefix('traps-')}:{int(r.sum())}/{r.size}"
        for n, r in zip(names, reached, strict=True)
    )
    return (
        f"| {set_name} | hold {hold} | {rate[0]:.0f} [{rate[1]:.0f}, {rate[2]:.0f}] | "
        f"{median[0]:.1f} [{median[1]:.1f}, {median[2]:.1f}] | {worlds_text} |"
    )


def plot_failures(episodes: list[Episode], worlds: dict[str, World], path: Path) -> None:
    """The failed episodes' paths, one panel per world that has one (its first failure),
    the hold segments in red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sins.viz.plots import draw_world, save_figure

    failed: dict[str, Episode] = {}
    for e in episodes:
        if not e.reached and e.world not in failed:
            failed[e.world] = e
    if not failed:
        return
    n = len(failed)
    cols = min(n, 4)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    cfg = config()
    dt = cfg.robot.dt
    for ax, e in zip(axes.flat, failed.values(), strict=False):
        draw_world(ax, worlds[e.world])
        ax.plot(e.path[:, 0], e.path[:, 1], color="tab:blue", lw=0.8)
        for start in e.holds:
            i0 = round(start / dt)
            i1 = min(len(e.path), i0 + round(e.hold * CONTROL_INTERVAL / dt) + 1)
            ax.plot(e.path[i0:i1, 0], e.path[i0:i1, 1], color="tab:red", lw=0.8)
        ax.set_title(f"{e.world}, episode {e.index}: {len(e.holds)} holds", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=70)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--holds", default=",".join(str(h) for h in HOLDS))
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--sets", default="dev,judge")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument(
        "--paths", type=Path, default=None, help="PNG of the failures (longest hold)"
    )
    args = parser.parse_args()
    holds = [int(h) for h in args.holds.split(",")]
    print("| worlds | rule | success (%) | median time (s) | per world (reached / episodes) |")
    print("|---|---|---|---|---|")
    all_worlds: dict[str, World] = {}
    failures: list[Episode] = []
    with ProcessPoolExecutor(args.workers) as pool:
        for set_name in args.sets.split(","):
            worlds = [
                dataclasses.replace(w, name=f"traps-s{seed}")
                for w, seed in zip(trap_worlds(set_name), TRAP_SETS[set_name], strict=True)
            ]
            all_worlds.update({w.name: w for w in worlds})
            for hold in holds:
                tasks: list[Any] = [(w, k, hold) for w in worlds for k in range(args.episodes)]
                episodes = list(pool.map(run_episode, tasks))
                print(row(set_name, hold, episodes, worlds), flush=True)
                if hold == max(holds):
                    failures += [e for e in episodes if not e.reached]
                    for e in episodes:
                        print(
                            f"<!-- {e.world} ep{e.index} reached={e.reached} "
                            f"time={e.time:.1f} holds={len(e.holds)} -->",
                            flush=True,
                        )
    if args.paths is not None:
        plot_failures(failures, all_worlds, args.paths)
    assert TIME_LIMIT == config().trial.time_limit


if __name__ == "__main__":
    main()
