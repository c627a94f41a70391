"""Find and trace the failures of a patched arm on fresh clutter worlds (run inside a tree
with ``avoid-past-scale-by-noise-gain.diff`` applied; ``README.md`` here says how).

``python benchmarks/patches/trace_failures.py [SEED …]`` runs the ``scale`` G = 6 arm of
``benchmarks/traps-variants.md`` (4 learners × 30 trials, seeded as
``benchmarks.trap_variants`` seeds them) on the ``generate_clutter`` worlds of those seeds
(default: the four clutter-fresh worlds where it failed), then reruns each failing learner
alone with its cycles traced and prints, for the failing trial: where it ended, how near
the goal it came and when, and the push's cap against the goal gain (6 G_n / G_g) over its
last 120 s and over the learner's earlier trials.
"""

from __future__ import annotations

import dataclasses
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from benchmarks.learnlab import Arm, arm_seed, map_learners
from benchmarks.trap_variants import SEED, arm_overrides
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.trace import TraceRecorder
from sins.sim.generate import generate_clutter

ARM = "set:navigator.avoid_past.scale_by=noise_gain;navigator.avoid_past.gain=6"
LEARNERS, TRIALS, CAP = 4, 30, 6.0


def main() -> None:
    seeds = [int(s) for s in sys.argv[1:]] or [719, 720, 733, 751]
    worlds = [
        dataclasses.replace(generate_clutter(0.15, s, min_gap=1.0), name=f"clutter{s}")
        for s in seeds
    ]
    arm = Arm(ARM, arm_overrides(ARM)[0])
    tasks = [
        (arm, None, w, arm_seed(SEED, w.name, i), TRIALS) for w in worlds for i in range(LEARNERS)
    ]
    with ProcessPoolExecutor(2) as pool:
        results = map_learners(pool, tasks)
    fails = [
        (w, seed, k)
        for (_, _, w, seed, _), r in zip(tasks, results, strict=True)
        for k, ok in enumerate(r["reached"])
        if not ok
    ]
    print(f"{len(fails)} failures of {len(tasks) * TRIALS} trials")
    config = arm.config()
    for w, seed, k in fails:
        learner = SinsLearner(config)
        recorder = TraceRecorder()
        learner.on_cycle = recorder
        result = list(iter_trials(w, config, learner, trials=k + 1, seed=seed))[k].result
        now = [r for r in recorder.rows if r["experience"] == k + 1][-120:]
        before = [r for r in recorder.rows if r["experience"] <= k]

        def ratio(rows: list[dict[str, float]]) -> float:
            return float(
                np.median([CAP * r["used_noise_gain"] / r["used_goal_gain"] for r in rows])
            )

        d = np.hypot(*(result.path[:, :2] - w.goal).T)
        print(
            f"{w.name}, learner seed {seed}, trial {k + 1}: nearest the goal {d.min():.1f} m "
            f"at {np.argmin(d) * config.robot.dt:.0f} s, {d[-1]:.1f} m at the end; "
            f"6 G_n / G_g over the last 120 s {ratio(now):.2f}, "
            f"in earlier trials {ratio(before) if before else float('nan'):.2f}"
        )


if __name__ == "__main__":
    main()
