"""``make bench-tuners``: do the black-box tuners improve a bad setting? → ``benchmarks/tuners.md``.

Issue 28's criterion: ``tpe`` and ``cmaes`` improve a deliberately bad starting setting
on ``worlds/clutter15.yaml`` within 30 trials. Every arm runs ``--learners`` independent
learners (seeds 0, 1, …) × 30 trials from the same bad ``params``; the report gives the
median time of trials 1–5, 6–10, 11–20 and 21–30 (a trial that misses the goal counts
the time limit, 300 s), beside fixed gains at the bad setting and at the centre gains
(the configuration's defaults: SINS' start). Each learner runs in its own process
(``sins.run_trials``); nothing depends on the number of workers.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import sins
from sins.fileio import atomic_write_text

WORLD = Path(__file__).resolve().parents[1] / "worlds" / "clutter15.yaml"
BAD = {"obstacle_gain": 0.95, "goal_gain": 0.55, "noise_gain": 1.0, "noise_persistence": 2.0}
"""The bad start: a high obstacle gain, the lowest goal gain, the most noise, redrawn
almost every step."""
TRIALS = 30
BLOCKS = ((1, 5), (6, 10), (11, 20), (21, 30))
ARMS = {
    "TPE (`--learner tpe`), from the bad setting": ("tpe", BAD),
    "CMA-ES (`--learner cmaes`), from the bad setting": ("cmaes", BAD),
    "fixed gains at the bad setting": ("fixed", BAD),
    "fixed gains at the centre (SINS' start)": ("fixed", {}),
}


def _learner(job: tuple[str, dict[str, float], int]) -> list[float]:
    kind, params, seed = job
    config = sins.Config(learner={"kind": kind}, params=params)
    return [r.time for r in sins.run_trials(WORLD, sins.make_learner(config), trials=TRIALS,
                                            seed=seed)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/tuners.md"))
    parser.add_argument("--learners", type=int, default=5)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    started = time.perf_counter()
    jobs = [(kind, params, seed) for kind, params in ARMS.values() for seed in range(args.learners)]
    with ProcessPoolExecutor(args.workers) as pool:
        times = list(pool.map(_learner, jobs))
    by_arm = {
        label: np.array(times[i * args.learners : (i + 1) * args.learners])
        for i, label in enumerate(ARMS)
    }
    lines = [
        "# The tuners from a bad setting",
        "",
        f"sins {sins.__version__}; Python {platform.python_version()} on {platform.machine()}, "
        f"{os.cpu_count()} cores; written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
        f"by `make bench-tuners` ({time.perf_counter() - started:.0f} s).",
        "",
        f"`worlds/clutter15.yaml`, {args.learners} learners × {TRIALS} trials per arm, every "
        "learner from the same bad `params` (obstacle 0.95, goal 0.55, noise 1.0, persistence "
        "2; the default configuration otherwise). Median time of the trials in each block, "
        "pooled over learners; a trial that misses the goal counts the 300 s limit; success "
        "is the share of trials 21–30 that reached it.",
        "",
        "| arm | " + " | ".join(f"trials {a}–{b}" for a, b in BLOCKS) + " | success, 21–30 |",
        "|---|" + "---:|" * (len(BLOCKS) + 1),
    ]
    for label, held in by_arm.items():
        cells = [f"{np.median(held[:, a - 1 : b]):.1f} s" for a, b in BLOCKS]
        success = float(np.mean(held[:, 20:] < 300.0))
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {success:.0%} |")
    tpe, cma = by_arm[next(iter(ARMS))], by_arm[list(ARMS)[1]]
    lines += [
        "",
        f"Trials 21–30 against 1–5: TPE {np.median(tpe[:, 20:]) / np.median(tpe[:, :5]):.2f}×, "
        f"CMA-ES {np.median(cma[:, 20:]) / np.median(cma[:, :5]):.2f}× (below 1: faster).",
        "",
    ]
    atomic_write_text(args.out, "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
