"""The offline learners' headroom on clutter 15 %: ``tuned`` and ``policy`` trained on
development worlds, judged on unseen ones against the centre gains (issue 28).

Three development worlds and four judging worlds are generated as ``sins world generate
--kind clutter --clutter 0.15 --seed N`` makes them, from disjoint seeds (an overlap is
refused, and so is judging a policy on a world its file names as a development world).
``tuned`` (``sins policy train --kind fixed``) and ``policy`` (``--kind linear``) are
searched on the development worlds by CMA-ES over the vector env, each within its CPU
budget; then every arm — the centre gains (``fixed`` at the configuration's ``params``),
``tuned`` and ``policy`` — runs the same trials on each judging world through the
deployed path (``sins.engine.run_lockstep``, what ``sins run`` and sweeps run: trial k of
every arm has the same random stream). The time of a trial that does not reach the goal
is the time limit (300 s).

``python -m benchmarks.bench_policy [--out FILE] [--generations G] [--tuned-generations G]
[--judging-trials N]`` (``make bench-policy`` writes ``benchmarks/policy.md``).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import sins
from benchmarks.run import cpu_name, packages
from sins.agent.params import PARAM_LABELS, PARAM_NAMES
from sins.config import SinsConfig
from sins.engine import LearnerJob, run_lockstep
from sins.errors import InputError
from sins.fileio import atomic_write_text
from sins.learners import make_learner
from sins.policy.file import save_policy
from sins.policy.search import SearchBudget, TrainedPolicy, check_judging_worlds, train_policy
from sins.sim.generate import generate_clutter
from sins.sim.world import World

CLUTTER = 0.15
DEV_SEEDS = (101, 102, 103)
JUDGE_SEEDS = (201, 202, 203, 204)
TRAIN_SEED = 1
JUDGE_SEED = 7
POLICY = SearchBudget(generations=200, population=16, episodes=8)
"""The policy's search: 200 × 16 candidates × 8 episodes × 3 worlds (76,800 episodes)."""
TUNED = SearchBudget(generations=60, population=8, episodes=16)
"""Fixed gains have 4 numbers, not 20: a smaller population, more episodes per candidate
(the ranking of close settings is what noise spoils)."""
JUDGING_TRIALS = 25
"""Trials per arm and judging world."""
FILES = Path("out/bench-policy")
"""Where the trained files are kept (``sins policy show out/bench-policy/policy.npz``)."""
CPU_BUDGET = 600.0
"""The issue's bound on a training: 10 min of CPU."""


def worlds(seeds: tuple[int, ...], label: str) -> list[World]:
    """The clutter-15 % worlds of ``sins world generate --seed N`` for each seed, named."""
    made = []
    for seed in seeds:
        world = generate_clutter(CLUTTER, seed, start=(3.0, 3.0), goal=(27.0, 27.0))
        made.append(dataclasses.replace(world, name=f"{label}-{seed}"))
    return made


@dataclass(frozen=True)
class Arm:
    label: str
    config: SinsConfig


def judge(arms: list[Arm], judging: list[World], trials: int) -> dict[str, np.ndarray]:
    """``(worlds, trials)`` times of each arm: ``trials`` trials per judging world, every
    arm's trial k of a world on the same random stream (seed :data:`JUDGE_SEED`)."""
    jobs = [LearnerJob(w, a.config, make_learner(a.config), trials=trials, seed=JUDGE_SEED)
            for a in arms for w in judging]
    records = run_lockstep(jobs)
    times: dict[str, np.ndarray] = {}
    for i, arm in enumerate(arms):
        rows = records[i * len(judging) : (i + 1) * len(judging)]
        times[arm.label] = np.array([[r.result.time for r in row] for row in rows])
    return times


def _gains(values: np.ndarray) -> str:
    return ", ".join(f"{PARAM_LABELS[n]} {v:.3g}"
                     for n, v in zip(PARAM_NAMES, values.tolist(), strict=True))


def run(
    policy_budget: SearchBudget, tuned_budget: SearchBudget, trials: int, files: Path = FILES
) -> str:
    """Train both learners into ``files`` (their ``.npz``), judge them with the centre
    gains, and return the report (Markdown)."""
    if set(DEV_SEEDS) & set(JUDGE_SEEDS):
        raise InputError(f"development seeds {DEV_SEEDS} overlap judging seeds {JUDGE_SEEDS}")
    load_before = os.getloadavg()[0]
    config = SinsConfig()
    dev, judging = worlds(DEV_SEEDS, "dev"), worlds(JUDGE_SEEDS, "judge")
    trained: dict[str, TrainedPolicy] = {}
    arms = [Arm("centre", SinsConfig(learner="fixed"))]
    for label, kind, budget in (("tuned", "fixed", tuned_budget),
                                ("policy", "linear", policy_budget)):
        print(f"training {label}: {budget}", file=sys.stderr, flush=True)
        found = train_policy(dev, kind=kind, budget=budget, seed=TRAIN_SEED, config=config)
        check_judging_worlds(found.policy, judging)
        path = files / f"{label}.npz"
        save_policy(found.policy, path)
        trained[label] = found
        arms.append(Arm(label, SinsConfig(learner={"kind": label, "policy": str(path)})))
        print(f"  {found.cpu_seconds:.0f} CPU s: {path}", file=sys.stderr, flush=True)
    print(f"judging: {len(arms)} arms × {len(judging)} worlds × {trials} trials",
          file=sys.stderr, flush=True)
    t0 = time.process_time()
    times = judge(arms, judging, trials)
    judge_cpu = time.process_time() - t0
    return report(trained, times, judging, trials, load_before, judge_cpu, config)


def report(
    trained: dict[str, TrainedPolicy],
    times: dict[str, np.ndarray],
    judging: list[World],
    trials: int,
    load_before: float,
    judge_cpu: float,
    config: SinsConfig,
) -> str:
    limit = config.trial.time_limit
    centre = times["centre"]
    lines = [
        "## Offline learners on clutter 15 %: `tuned` and `policy` against the centre gains",
        "",
        f"Development worlds: clutter {CLUTTER:.0%} seeds {', '.join(map(str, DEV_SEEDS))}; "
        f"judging worlds: seeds {', '.join(map(str, JUDGE_SEEDS))} (`sins world generate "
        f"--kind clutter --clutter {CLUTTER} --seed N`), {trials} trials per arm and judging "
        f"world through the deployed learners (`sins.engine.run_lockstep`, trial k of every "
        f"arm on the same random stream); time limit {limit:g} s (a trial that fails counts "
        f"it). `python -m benchmarks.bench_policy` (`make bench-policy`); sins "
        f"{sins.__version__}, Python {platform.python_version()} on {platform.machine()} "
        f"({cpu_name()}), {os.cpu_count()} cores, load average before {load_before:.2f}, "
        f"after {os.getloadavg()[0]:.2f}; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {packages()}.",
        "",
        "### Training (on the development worlds)",
        "",
        "| learner | searched | budget | episodes | CPU s | dev: params → found (mean s) |",
        "|---|---|---|---:|---:|---|",
    ]
    for label, found in trained.items():
        spent = found.policy.training
        searched = "b (4)" if found.policy.kind == "fixed" else "W, b (20)"
        budget = (f"{spent['generations']} gen × {spent['population']} × {spent['episodes']} "
                  "ep × 3 worlds")
        within = "" if found.cpu_seconds <= CPU_BUDGET else " (over the 600 s budget)"
        lines.append(
            f"| `{label}` | {searched} | {budget} | {spent['episodes_total']:,} | "
            f"{found.cpu_seconds:.0f}{within} | {found.start_time:.1f} → "
            f"{found.policy_time:.1f} |"
        )
    tuned = trained["tuned"].policy
    policy = trained["policy"].policy
    lines += [
        "",
        f"`tuned` found: {_gains(tuned.gains(np.zeros(4)))}. `policy` at x = 0.5: "
        f"{_gains(policy.gains(np.full(4, 0.5)))}; the centre gains: "
        f"{_gains(config.params.to_params().as_array())}.",
        "",
        f"### Judging ({len(judging)} unseen worlds × {trials} trials = "
        f"{len(judging) * trials} per arm; {judge_cpu:.0f} CPU s)",
        "",
        "| arm | median time (s) | mean time (s) | reached | faster than centre, paired "
        "| median per world (s) |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for label, t in times.items():
        flat = t.ravel()
        paired = "—" if label == "centre" else f"{np.mean(flat < centre.ravel()):.0%}"
        per_world = ", ".join(f"{statistics.median(row.tolist()):.1f}" for row in t)
        lines.append(
            f"| `{label}` | **{statistics.median(flat.tolist()):.1f}** | {flat.mean():.1f} | "
            f"{np.mean(flat < limit):.0%} | {paired} | {per_world} |"
        )
    base = statistics.median(centre.ravel().tolist())
    lines.append("")
    for label in ("tuned", "policy"):
        ratio = statistics.median(times[label].ravel().tolist()) / base
        mean_ratio = times[label].mean() / centre.mean()
        lines.append(f"* `{label}` / centre: median time **{ratio:.3f}**, mean time "
                     f"{mean_ratio:.3f}")
    policy_t, tuned_t = times["policy"].ravel(), times["tuned"].ravel()
    lines.append(
        f"* `policy` against `tuned`, trial by trial: faster in "
        f"{np.mean(policy_t < tuned_t):.0%}, slower in {np.mean(policy_t > tuned_t):.0%}; "
        f"median difference {statistics.median((policy_t - tuned_t).tolist()):+.1f} s"
    )
    lines += [
        "",
        "Issue 29's reference (4 other unseen worlds × 4 episodes, tuned on 3 other worlds): "
        "centre 83.5 s, best fixed setting by CMA-ES 80.3 s, σ(W·x + b) policy 75.6 s.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=None, help="write the report here (Markdown)")
    p.add_argument("--generations", type=int, default=POLICY.generations,
                   help="the policy search's generations")
    p.add_argument("--tuned-generations", type=int, default=TUNED.generations,
                   help="the fixed-gains search's generations")
    p.add_argument("--judging-trials", type=int, default=JUDGING_TRIALS,
                   help="trials per arm and judging world")
    args = p.parse_args()
    policy = dataclasses.replace(POLICY, generations=args.generations)
    tuned = dataclasses.replace(TUNED, generations=args.tuned_generations)
    try:
        text = run(policy, tuned, args.judging_trials)
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    if args.out is None:
        print(text)
    else:
        atomic_write_text(args.out, text)
        print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
