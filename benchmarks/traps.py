"""``make bench-traps``: who escapes traps? Results in ``benchmarks/traps.md`` (+ ``traps.png``).

The protocol of issue 17 (*SINS must learn to escape traps*), on worlds nothing was tuned on:

* **Trap worlds** from ``sins world generate --kind traps`` (:mod:`sins.sim.traps`: box
  canyons, cups and dead-end corridors, one to three in a row across the start–goal
  line, 5 % clutter). Two disjoint sets of seeds: ``dev`` (:data:`TRAP_SETS`) is what
  fixed gains are grid-tuned on and what learning variants may be designed on;
  ``judge`` is what every arm is judged on and nothing is ever tuned on.
* **Clutter worlds**: the 15 % ``test`` worlds of ``benchmarks/learning.md``
  (:data:`benchmarks.learnlab.WORLD_SETS`), so that a gain in traps is not paid for in
  clutter.
* **Arms** (:data:`ARMS`, a list of :class:`BenchArm`: data, so another arm is one more
  entry): SINS default and ``--config paper``, the default before the traps work (the
  paper's three schemas and no stuck outcome), SINS without the dead ends kept from
  trial to trial (``keep: trial``, the default before configuration version 3), SINS
  with its library and its dead ends reset every trial, SINS with ranges that can
  express an escape (goal gain [0, 2], persistence [1, 100]), Learning Momentum on the
  default navigator and on the three schemas with the wide ranges, fixed gains
  grid-tuned on the dev trap worlds (:data:`GRID`, chosen by success rate then median
  time on ``dev`` only) with and without avoid-past, and the gains tuned on clutter
  (``benchmarks/learning.md``) with and without it. Each arm runs ``LEARNERS`` learners
  × ``TRIALS`` trials in every world, each learner from nothing.
* **Measures**, pooled over worlds and learners, per arm: the success rate and the median
  time (a failure counts as the 300 s limit) of trials 1–2 and of trials 6–10, each with
  a 95 % interval from a bootstrap over worlds (trials in one world are not independent),
  and a figure of success against trial.

Every run goes through :func:`sins.sweep.run_sweep` (one sweep per arm and world set,
into ``out/bench-traps/``): it uses every core, shows a progress bar, and an interrupted
benchmark resumes where it stopped (delete ``out/bench-traps`` to start afresh).
``python -m benchmarks.traps --quick`` runs a small version (2 worlds, 2 learners,
3 trials) to check the machinery.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from benchmarks.learnlab import WORLD_SETS
from benchmarks.run import cpu_name, packages
from sins import __version__
from sins.agent.params import PARAM_NAMES
from sins.fileio import atomic_write_text
from sins.sim.generate import generate_clutter
from sins.sim.traps import generate_traps
from sins.sim.world import World, save_world
from sins.sweep.execute import SweepProgress, run_sweep

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "bench-traps"

TRAP_SETS: dict[str, tuple[int, ...]] = {
    "dev": tuple(range(401, 409)),
    "judge": tuple(range(501, 511)),
}
"""Seeds of ``generate_traps`` (all other parameters at their defaults): ``dev`` for
tuning and design, ``judge`` for judging only."""

TRIALS = 10
LEARNERS = 4
SEED = 17
"""Root seed of every sweep."""
TIME_LIMIT = 300.0
EARLY, LATE = (1, 2), (6, 10)
"""Trials (experience levels, inclusive) of the early and late columns."""

WIDE_RANGES = {"goal_gain": [0.0, 2.0], "noise_persistence": [1.0, 100.0]}
"""Ranges that can express an escape (goal gain down to 0, noise held up to 10 s): the
fixed-gain grid needs them, since its points lie outside the default ranges."""

GRID: dict[str, tuple[float, ...]] = {
    "obstacle_gain": (0.3, 1.0),
    "goal_gain": (0.3, 1.0, 2.0),
    "noise_gain": (0.5, 1.0),
    "noise_persistence": (10.0, 100.0),
}
"""The fixed gains tried on the dev trap worlds (24 points)."""
GRID_TRIALS = 1
"""Trials per grid point and dev world (eight dev worlds: eight trials per point)."""

TUNED_CLUTTER = (0.3, 2.0, 0.5, 10.0)
"""The fixed gains grid-tuned on ``worlds/clutter15.yaml`` (``benchmarks/learning.md``)."""


@dataclass(frozen=True)
class BenchArm:
    """One navigator of the benchmark: a partial configuration over the defaults
    (``{"preset": "paper"}``, ``{"learner": {"memory": "reset"}}`` …). A ``dev_tuned`` arm's
    configuration is the base of a grid search (:data:`GRID`) on the dev trap worlds, and
    the arm runs the best point."""

    name: str
    """Short name: the sweep's directory and the figure's legend."""
    label: str
    config: dict[str, Any] = field(default_factory=dict)
    dev_tuned: bool = False


KEEP_TRIAL = {"navigator": {"avoid_past": {"keep": "trial"}}}
"""Every trial's memory begins empty (configuration version 2): nothing of a learner's
earlier trials is kept but its library."""

THREE_SCHEMAS = {"navigator": {"avoid_past": {"gain": 0.0}}}
"""The paper's three schemas: no avoid-past schema."""
PREVIOUS = {**THREE_SCHEMAS, "learner": {"stuck_window": 0}}
"""The defaults from before the traps work: the paper's three schemas (no avoid-past
schema), no stuck outcome. The ``-3`` arms run on them (fixed gains and Learning
Momentum have no stuck outcome: theirs run on :data:`THREE_SCHEMAS` alone)."""


def _fixed(params: Sequence[float] | None = None, *, three: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {"learner": {"kind": "fixed"}, "ranges": dict(WIDE_RANGES)}
    if params is not None:
        out["params"] = dict(zip(PARAM_NAMES, (float(p) for p in params), strict=True))
    if three:
        out = _merge(out, THREE_SCHEMAS)
    return out


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out.get(key, {}), value) if isinstance(value, dict) else value
    return out


def with_params(config: dict[str, Any], params: Sequence[float]) -> dict[str, Any]:
    """``config`` with fixed gains ``params``."""
    return {**config, "params": dict(zip(PARAM_NAMES, (float(p) for p in params), strict=True))}


ARMS: list[BenchArm] = [
    BenchArm("sins", "SINS, default configuration"),
    BenchArm("directed", "SINS, --config directed (Learning Momentum's steps in the cases)",
             {"preset": "directed"}),
    BenchArm("paper", "SINS, paper configuration (--config paper)", {"preset": "paper"}),
    BenchArm(
        "sins-3",
        "SINS, the previous default (three schemas, no stuck outcome)",
        dict(PREVIOUS),
    ),
    BenchArm(
        "sins-trial",
        "SINS, dead ends not kept (keep: trial, the previous default)",
        dict(KEEP_TRIAL),
    ),
    BenchArm(
        "reset",
        "SINS default, library and dead ends reset every trial",
        _merge({"learner": {"memory": "reset"}}, KEEP_TRIAL),
    ),
    BenchArm("momentum", "Learning Momentum (ballooning)", {"learner": {"kind": "momentum"}}),
    BenchArm(
        "momentum-3",
        "Learning Momentum (ballooning), wide ranges, three schemas",
        _merge({"learner": {"kind": "momentum"}, "ranges": dict(WIDE_RANGES)}, THREE_SCHEMAS),
    ),
    BenchArm("sins-wide", "SINS default, wide ranges", {"ranges": dict(WIDE_RANGES)}),
    BenchArm("fixed-dev", "fixed gains, grid-tuned on the dev trap worlds", _fixed(), True),
    BenchArm(
        "fixed-dev-3",
        "fixed gains, grid-tuned on the dev trap worlds, three schemas",
        _fixed(three=True),
        True,
    ),
    BenchArm("fixed-clutter", "fixed gains tuned on clutter", _fixed(TUNED_CLUTTER)),
    BenchArm(
        "fixed-clutter-3",
        "fixed gains tuned on clutter, three schemas",
        _fixed(TUNED_CLUTTER, three=True),
    ),
]
"""The arms, in table order (append a :class:`BenchArm` to add one)."""


# ------------------------------------------------------------------ worlds


def trap_worlds(name: str) -> list[World]:
    """The trap worlds of set ``name`` (:data:`TRAP_SETS`)."""
    return [generate_traps(seed) for seed in TRAP_SETS[name]]


def clutter_worlds() -> list[World]:
    """The 15 % clutter test worlds of ``benchmarks/learning.md``."""
    return [generate_clutter(c, s, min_gap=g) for c, s, g in WORLD_SETS["test"]]


def write_worlds(worlds: Sequence[World], folder: Path, prefix: str) -> list[str]:
    """Save ``worlds`` as ``folder/<prefix>-s<seed>.yaml`` (unchanged files are left
    alone, so a resumed sweep sees the same grid); returns the file names."""
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for world in worlds:
        path = folder / f"{prefix}-s{world.seed}.yaml"
        if not path.exists():
            save_world(world, path)
        names.append(path.name)
    return names


# ------------------------------------------------------------------ sweeps


class Bar:
    """One rich progress bar over every sweep of the benchmark (trials)."""

    def __init__(self, total: int) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn("{task.description:<28}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        self.task = self.progress.add_task("bench-traps", total=total)
        self.offset = 0

    def sweep(self, label: str, trials: int) -> Any:
        """The progress callback of one sweep of ``trials`` trials."""
        offset = self.offset
        self.offset += trials

        def on_progress(p: SweepProgress) -> None:
            done = p.trials_done
            self.progress.update(self.task, completed=offset + done, description=label)

        return on_progress


def run_grid(
    folder: Path,
    base: dict[str, Any],
    worlds: list[str],
    *,
    learners: int,
    trials: int,
    factors: dict[str, list[Any]] | None = None,
    workers: int,
    on_progress: Any,
) -> list[dict[str, str]]:
    """Run (or resume) the sweep of one grid in ``folder``; returns its ``trials.csv``."""
    folder.mkdir(parents=True, exist_ok=True)
    grid = {
        "version": 2,
        "base": base,
        "factors": factors or {},
        "worlds": [f"../worlds/{w}" for w in worlds],
        "learners": learners,
        "trials": trials,
        "seed": SEED,
        "time_limit": TIME_LIMIT,
    }
    path = folder / "grid.yaml"
    text = yaml.safe_dump(grid, sort_keys=True)
    if not path.exists() or path.read_text() != text:
        atomic_write_text(path, text)
    run_sweep(path, folder / "results", workers=workers, progress=on_progress)
    with (folder / "results" / "trials.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def grid_points() -> list[tuple[float, ...]]:
    return list(itertools.product(*GRID.values()))


def best_grid_point(rows: list[dict[str, str]]) -> tuple[tuple[float, ...], float, float]:
    """The grid point with the highest success rate, ties broken by the lower median time
    (failures at the limit); returns it, its rate and its median."""
    by_point: dict[tuple[float, ...], list[tuple[bool, float]]] = {}
    for r in rows:
        point = tuple(float(r[n]) for n in PARAM_NAMES)
        by_point.setdefault(point, []).append((r["reached"] == "True", float(r["time"])))
    scored = []
    for point, results in by_point.items():
        rate = float(np.mean([ok for ok, _ in results]))
        median = float(np.median([t for _, t in results]))
        scored.append((-rate, median, point))
    scored.sort()
    neg_rate, median, point = scored[0]
    return point, -neg_rate, median


# ------------------------------------------------------------------ measures


@dataclass(frozen=True)
class Outcome:
    """One arm in one world set: ``reached`` and ``time`` ``(worlds, learners, trials)``."""

    reached: np.ndarray
    time: np.ndarray


def outcome(rows: list[dict[str, str]], worlds: list[str], learners: int, trials: int) -> Outcome:
    index = {w.removesuffix(".yaml"): i for i, w in enumerate(worlds)}
    reached = np.zeros((len(worlds), learners, trials), dtype=bool)
    times = np.full((len(worlds), learners, trials), np.nan)
    for r in rows:
        w, k, t = index[r["world"]], int(r["learner"]), int(r["experience"]) - 1
        reached[w, k, t] = r["reached"] == "True"
        times[w, k, t] = float(r["time"])
    if np.isnan(times).any():
        raise RuntimeError("a sweep's trials.csv is missing trials")
    return Outcome(reached, times)


def _window(a: np.ndarray, span: tuple[int, int]) -> np.ndarray:
    """Trials ``span`` (inclusive, 1-based) of ``a`` ``(worlds, learners, trials)``; a
    short run (``--quick``) keeps at least its last trial."""
    lo, hi = span
    n = a.shape[2]
    return a[:, :, min(lo, n) - 1 : min(hi, n)]


def bootstrap(
    values: np.ndarray, stat: Any, reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """``stat`` of ``values`` ``(worlds, …)`` and its 95 % percentile interval from
    resampling worlds with replacement."""
    rng = np.random.default_rng(seed)
    n = values.shape[0]
    draws = [stat(values[rng.integers(0, n, n)]) for _ in range(reps)]
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return float(stat(values)), float(lo), float(hi)


def summary(o: Outcome) -> dict[str, tuple[float, float, float]]:
    """Success rate (%) and median time (s) of the early and late trials, with intervals."""
    out = {}
    for label, span in (("early", EARLY), ("late", LATE)):
        out[f"{label}_rate"] = bootstrap(
            _window(o.reached, span), lambda a: 100.0 * float(np.mean(a))
        )
        out[f"{label}_median"] = bootstrap(_window(o.time, span), lambda a: float(np.median(a)))
    return out


# ------------------------------------------------------------------ report


def _cell(v: tuple[float, float, float], digits: int = 0) -> str:
    return f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"


def table(arms: list[BenchArm], results: dict[str, Outcome]) -> list[str]:
    lines = [
        f"| arm | success, trials {EARLY[0]}–{EARLY[1]} (%) | success, trials "
        f"{LATE[0]}–{LATE[1]} (%) | median time, {EARLY[0]}–{EARLY[1]} (s) | median time, "
        f"{LATE[0]}–{LATE[1]} (s) | late / early median |",
        "|---|---|---|---|---|---|",
    ]
    for arm in arms:
        s = summary(results[arm.name])
        ratio = s["late_median"][0] / s["early_median"][0]
        lines.append(
            f"| {arm.label} | {_cell(s['early_rate'])} | {_cell(s['late_rate'])} | "
            f"{_cell(s['early_median'], 1)} | {_cell(s['late_median'], 1)} | {ratio:.2f} |"
        )
    return lines


def criteria(results: dict[str, dict[str, Outcome]]) -> list[str]:
    """The *done when* of issue 17 that this benchmark measures, for SINS' default arm
    (``sins``) against the others present: each as measured, met or not."""
    judge, clutter = results["judge"], results["clutter"]
    if "sins" not in judge:
        return []
    s = summary(judge["sins"])
    early, late = s["early_rate"][0], s["late_rate"][0]
    rows: list[tuple[str, str, bool]] = [
        (f"late success ≥ 85 % (trials {LATE[0]}–{LATE[1]})", f"{late:.0f} %", late >= 85.0)
    ]
    if "fixed-dev" in judge:
        fixed = summary(judge["fixed-dev"])["late_rate"][0]
        rows.append(
            (
                "≥ 30 points above the dev-tuned fixed gains",
                f"{late:.0f} − {fixed:.0f} = {late - fixed:+.0f}",
                late - fixed >= 30.0,
            )
        )
    rows.append(
        (
            f"≥ 20 points above its own trials {EARLY[0]}–{EARLY[1]}",
            f"{late:.0f} − {early:.0f} = {late - early:+.0f}",
            late - early >= 20.0,
        )
    )
    if "reset" in judge:
        reset = summary(judge["reset"])
        rate = reset["late_rate"][0]
        rows.append(
            ("the reset-every-trial arm stays below", f"{rate:.0f} % vs {late:.0f} %", rate < late)
        )
        med, own = reset["late_median"][0], s["late_median"][0]
        rows.append(
            (
                "(not asked) late median time below the reset-every-trial arm's",
                f"{own:.0f} s vs {med:.0f} s",
                own < med,
            )
        )
    if "momentum" in judge:
        lm = summary(judge["momentum"])["late_rate"][0]
        rows.append(
            ("at least Learning Momentum's rate", f"{late:.0f} % vs {lm:.0f} %", late >= lm)
        )
    ratio = s["late_median"][0] / s["early_median"][0]
    rows.append(
        (
            "late median time ≤ 0.6 × early",
            f"{s['late_median'][0]:.0f} / {s['early_median'][0]:.0f} s = {ratio:.2f}",
            ratio <= 0.6,
        )
    )
    if "sins" in clutter:
        med = summary(clutter["sins"])["late_median"][0]
        rows.append(("15 % clutter: late median ≤ 100 s", f"{med:.1f} s", med <= 100.0))
    lines = ["| criterion (SINS, default configuration) | measured | met |", "|---|---|---|"]
    lines += [f"| {c} | {m} | {'yes' if ok else 'no'} |" for c, m, ok in rows]
    return lines


def figure(arms: list[BenchArm], panels: list[tuple[str, dict[str, Outcome]]], path: Path) -> None:
    """Success rate (top) and median time (bottom; a failure counts as the limit) against
    trial, one column per world set, one line per arm (its own colour and marker)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(panels)
    fig, axes = plt.subplots(2, n, figsize=(6.5 * n, 8.5), squeeze=False, sharex=True)
    colours = plt.get_cmap("tab20").colors
    markers = "os^vD<>pPX*h"
    for col, (title, results) in enumerate(panels):
        top, bottom = axes[0][col], axes[1][col]
        for k, arm in enumerate(arms):
            o = results[arm.name]
            trials = np.arange(1, o.reached.shape[2] + 1)
            style = {
                "color": colours[(2 * k) % 20 + (2 * k) // 20],
                "marker": markers[k % len(markers)],
                "label": arm.name,
                "markersize": 4,
            }
            top.plot(trials, 100.0 * o.reached.mean(axis=(0, 1)), **style)
            bottom.plot(trials, np.median(o.time.reshape(-1, trials.size), axis=0), **style)
        top.set_title(title)
        top.set_ylabel("success rate (%)")
        top.set_ylim(-3, 103)
        bottom.set_ylabel(f"median time (s; a failure counts as {TIME_LIMIT:.0f})")
        bottom.set_xlabel("trial (experience)")
        bottom.set_ylim(0, TIME_LIMIT * 1.03)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    axes[1][0].legend(fontsize=8, loc="center right", bbox_to_anchor=(1.0, 0.62), ncol=2)
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def sweep_minutes(folder: Path) -> float:
    """Wall minutes the runs of a sweep took (its manifest), whatever resumed it."""
    import json
    from datetime import datetime

    manifest = json.loads((folder / "results" / "manifest.json").read_text())
    total = 0.0
    for run in manifest.get("runs", []):
        if run.get("started") and run.get("finished"):
            start = datetime.fromisoformat(run["started"])
            total += (datetime.fromisoformat(run["finished"]) - start).total_seconds()
    return total / 60.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--quick", action="store_true", help="2 worlds, 2 learners, 3 trials")
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--report", type=Path, default=ROOT / "benchmarks" / "traps.md")
    parser.add_argument(
        "--arms", help="comma-separated arm names to run (default: all of ARMS, in order)"
    )
    args = parser.parse_args()
    arms = ARMS
    if args.arms:
        wanted = args.arms.split(",")
        unknown = sorted(set(wanted) - {a.name for a in ARMS})
        if unknown:
            parser.error(
                f"unknown arm(s) {', '.join(unknown)}; known: {', '.join(a.name for a in ARMS)}"
            )
        arms = [a for a in ARMS if a.name in wanted]
    quick = args.quick
    learners, trials = (2, 3) if quick else (LEARNERS, TRIALS)
    grid_trials = 1 if quick else GRID_TRIALS
    out: Path = args.out / ("quick" if quick else "full")
    t0 = time.perf_counter()

    sets = {
        "dev": trap_worlds("dev"),
        "judge": trap_worlds("judge"),
        "clutter": clutter_worlds(),
    }
    if quick:
        sets = {k: v[:2] for k, v in sets.items()}
    names = {
        k: write_worlds(v, out / "worlds", "traps" if k != "clutter" else "clutter15")
        for k, v in sets.items()
    }
    points = grid_points()
    per_arm = trials * learners * (len(names["judge"]) + len(names["clutter"]))
    grid_total = len(points) * len(names["dev"]) * grid_trials
    tuned_arms = [arm for arm in arms if arm.dev_tuned]
    total = grid_total * len(tuned_arms) + len(arms) * per_arm
    bar = Bar(total)
    tuned: dict[str, tuple[tuple[float, ...], float, float]] = {}
    with bar.progress:
        for arm in tuned_arms:
            tuning = run_grid(
                out / f"grid-{arm.name}",
                arm.config,
                names["dev"],
                learners=1,
                trials=grid_trials,
                factors={f"params.{n}": list(v) for n, v in GRID.items()},
                workers=args.workers,
                on_progress=bar.sweep(f"grid {arm.name} on dev", grid_total),
            )
            tuned[arm.name] = best_grid_point(tuning)
        results: dict[str, dict[str, Outcome]] = {"judge": {}, "clutter": {}}
        # Every arm on the trap worlds first: the main table is complete first.
        for where, arm in itertools.product(("judge", "clutter"), arms):
            base = with_params(arm.config, tuned[arm.name][0]) if arm.dev_tuned else arm.config
            rows = run_grid(
                out / f"{arm.name}-{where}",
                base,
                names[where],
                learners=learners,
                trials=trials,
                workers=args.workers,
                on_progress=bar.sweep(
                    f"{arm.name} on {where}", trials * learners * len(names[where])
                ),
            )
            results[where][arm.name] = outcome(rows, names[where], learners, trials)
    elapsed = time.perf_counter() - t0
    measured = sum(sweep_minutes(out / f"grid-{arm.name}") for arm in tuned_arms) + sum(
        sweep_minutes(out / f"{arm.name}-{where}") for arm in arms for where in results
    )
    png = args.report.with_suffix(".png")
    figure(
        arms,
        [
            (f"judging trap worlds ({len(names['judge'])})", results["judge"]),
            (f"15 % clutter test worlds ({len(names['clutter'])})", results["clutter"]),
        ],
        png,
    )
    report = render(
        arms,
        results,
        names,
        {arm.label: tuned[arm.name] for arm in tuned_arms},
        learners=learners,
        trials=trials,
        grid_trials=grid_trials,
        minutes=measured,
        workers=args.workers,
        png=png.name,
    )
    atomic_write_text(args.report, report)
    print(f"wrote {args.report} and {png} ({elapsed:.0f} s)")


def render(
    arms: list[BenchArm],
    results: dict[str, dict[str, Outcome]],
    names: dict[str, list[str]],
    tuned: dict[str, tuple[tuple[float, ...], float, float]],
    *,
    learners: int,
    trials: int,
    grid_trials: int,
    minutes: float,
    workers: int,
    png: str,
) -> str:
    picks = "; ".join(
        f"{label}: **"
        + ", ".join(f"{n} {v:g}" for n, v in zip(PARAM_NAMES, best, strict=True))
        + f"** (success {100 * rate:.0f} %, median {median:.0f} s on dev)"
        for label, (best, rate, median) in tuned.items()
    )
    judge = ", ".join(n.removesuffix(".yaml") for n in names["judge"])
    dev = ", ".join(n.removesuffix(".yaml") for n in names["dev"])
    lines = [
        "# Trap benchmark (`make bench-traps`)",
        "",
        "Generated by `benchmarks/traps.py` (its docstring states the protocol); numbers are "
        "as measured, nothing was tuned on the judging worlds.",
        "",
        f"* Judging trap worlds: {judge} (`sins world generate --kind traps --seed N`).",
        f"* Development trap worlds (fixed-gain grids only): {dev}.",
        "* Clutter worlds: the 15 % test worlds of `benchmarks/learning.md` (seeds "
        + ", ".join(str(s) for _, s, _ in WORLD_SETS["test"])
        + ").",
        f"* {learners} learners × {trials} trials per arm and world, each learner from "
        f"nothing; {TIME_LIMIT:.0f} s per trial, a failure counts as {TIME_LIMIT:.0f} s.",
        f"* Fixed gains grid-tuned on the dev trap worlds ({len(grid_points())} points, "
        f"{grid_trials} trials per point and world, wide ranges goal_gain [0, 2], "
        f"noise_persistence [1, 100]): {picks}. Clutter-tuned gains: "
        + ", ".join(f"{n} {v:g}" for n, v in zip(PARAM_NAMES, TUNED_CLUTTER, strict=True))
        + ".",
        "* Intervals: 95 %, bootstrap over worlds (2000 resamples).",
        f"* Run: {minutes:.1f} min wall in its sweeps (their manifests) on {workers} "
        f"worker(s) of a {os.cpu_count()}-core machine ({cpu_name()}) shared with other jobs, sins "
        f"{__version__}, Python {platform.python_version()}; {packages()}.",
        "",
        "## Judging trap worlds",
        "",
        *table(arms, results["judge"]),
        "",
        "### Issue 17's criteria, as measured",
        "",
        *criteria(results),
        "",
        "## 15 % clutter test worlds",
        "",
        *table(arms, results["clutter"]),
        "",
        f"![success rate and median time against trial]({png})",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
