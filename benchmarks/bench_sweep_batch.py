"""The batched engine through ``sins sweep``: what a trial costs at ``--batch 1`` against
the default batch, one worker, the whole command's path (``run_sweep``: the pool's start,
the per-trial checkpoints, the rows' assembly).

A grid of 4 cells × 16 learners × 8 trials on ``worlds/clutter15.yaml`` runs at each batch
size, and so does the same grid with 1 trial: the difference, over 7 trials, is what a
trial costs once the sweep is running, start-up (pool, imports, the first trial's
compiles) left out. Rounds are interleaved (batch 1, default, batch 1 with 1 trial,
default with 1 trial; the next round in the reverse order) and each round's ratio is its
own arms' ratio, so that the machine's drift between rounds cancels; the median of the
rounds' ratios is reported, with their range.

Then *where the difference goes*: the CPU of a learner-step at both batch sizes, inside
SINS' CBR cycle and outside it.

``python -m benchmarks.bench_sweep_batch [--rounds N] [--sweep-rounds N] [--out FILE]`` (``make
bench-sweep-batch`` writes ``benchmarks/sweep-batch.md``)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

import sins
from benchmarks.bench_engine import baseline_tree
from benchmarks.run import cpu_name, packages, yardstick
from sins.cbr import cycle
from sins.cbr.learner import SinsLearner
from sins.engine.cycles import LaneCycles
from sins.fileio import atomic_write_text
from sins.sweep import load_grid, run_sweep
from sins.sweep.execute import batch_size
from sins.sweep.tasks import learner_tasks, run_learners

ROOT = Path(__file__).resolve().parent.parent
WORLD = ROOT / "worlds" / "clutter15.yaml"

GRID: dict[str, Any] = {
    "version": 2,
    "worlds": [str(WORLD)],
    "factors": {"learner.max_cases": [10, 80], "learner.max_case_size": [5, 20]},
    "learners": 16,
    "trials": 8,
    "seed": 1,
}
TARGET = 10.0
"""The issue's target: a trial at the default batch ≥ 10× cheaper than at ``--batch 1``."""


def _wall(grid: Path, out: Path, batch: int | None) -> float:
    t0 = time.perf_counter()
    run_sweep(grid, out, workers=1, scheduler=None, progress=None, batch=batch)
    return time.perf_counter() - t0


def _numeric(out: Path) -> list[str]:
    """trials.csv lines without the wall_time column (the last)."""
    lines = (out / "trials.csv").read_text(encoding="utf-8").splitlines()
    return [line.rsplit(",", 1)[0] for line in lines]


def run(rounds: int = 3, sweep_rounds: int = 11) -> str:
    """The section: ``sweep_rounds`` rounds of the four sweeps (the default batch's arm is a
    difference of two runs of a few seconds each, which this shared machine's drift moves
    by tenths: more rounds than the rest), ``rounds`` of the comparison with earlier
    trees."""
    load_before = os.getloadavg()[0]
    stick_before = yardstick()
    with tempfile.TemporaryDirectory(prefix="bench-sweep-batch-") as tmp:
        folder = Path(tmp)
        full, short = folder / "full.yaml", folder / "short.yaml"
        full.write_text(yaml.safe_dump(GRID, sort_keys=False), encoding="utf-8")
        short.write_text(yaml.safe_dump({**GRID, "trials": 1}, sort_keys=False), "utf-8")
        grid = load_grid(full)
        default = batch_size(None, grid.n_learners, 1)
        walls: dict[str, list[float]] = {"b1": [], "bd": [], "b1-1": [], "bd-1": []}
        arms = [("b1", full, 1), ("bd", full, None), ("b1-1", short, 1), ("bd-1", short, None)]
        for r in range(sweep_rounds):  # each round in the order of the last reversed
            for arm, path, batch in arms:
                walls[arm].append(_wall(path, folder / f"{arm}-{r}", batch))
            arms.reverse()
        identical = _numeric(folder / "b1-0") == _numeric(folder / "bd-0")
    per_trial = {
        b: [(walls[b][r] - walls[f"{b}-1"][r]) / (GRID["trials"] - 1)
            for r in range(sweep_rounds)]
        for b in ("b1", "bd")
    }
    ratios = [per_trial["b1"][r] / per_trial["bd"][r] for r in range(sweep_rounds)]
    newcomer = [
        (walls["b1"][r] - walls["bd-1"][r]) / (walls["bd"][r] - walls["bd-1"][r])
        for r in range(sweep_rounds)
    ]

    def med(values: list[float]) -> float:
        return statistics.median(values)

    learners = grid.n_learners
    lines = [
        "## The batched engine through `sins sweep`",
        "",
        f"`run_sweep` (what `sins sweep GRID --workers 1 [--batch B]` calls) on a grid of "
        f"{len(grid.cells)} cells (max cases 10/80 × max case size 5/20) × "
        f"{GRID['learners']} learners × {GRID['trials']} trials = {grid.n_trials} trials on "
        f"`worlds/clutter15.yaml` (default SINS configuration), one worker; the default "
        f"batch here is {default} (all {learners} learners in one task). "
        f"{sweep_rounds} interleaved rounds, each in the order of the last reversed; load average "
        f"before {load_before:.2f}, after "
        f"{os.getloadavg()[0]:.2f}. `python -m benchmarks.bench_sweep_batch`; sins "
        f"{sins.__version__}, Python {platform.python_version()} on {platform.machine()} "
        f"({cpu_name()}), {os.cpu_count()} cores, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {packages()}. Yardstick "
        f"(`benchmarks/run.py`: `sum(range(10**7))`, fastest of 5, CPU) {stick_before:.0f} ms "
        f"before, {yardstick():.0f} ms after: the `--batch 1` arm is mostly per-call Python, "
        "which a faster or slower moment of this shared machine stretches more than the "
        "default batch, so the ratio moves with it.",
        "",
        "| | `--batch 1` | default batch |",
        "|---|---:|---:|",
        f"| wall, {GRID['trials']} trials (s, median) | {med(walls['b1']):.1f} | "
        f"{med(walls['bd']):.1f} |",
        f"| wall, 1 trial (s, median) | {med(walls['b1-1']):.1f} | {med(walls['bd-1']):.1f} |",
        f"| per trial round of {learners} learners (s, median) | "
        f"{med(per_trial['b1']):.2f} | {med(per_trial['bd']):.3f} |",
        "",
        f"* A trial at the default batch against `--batch 1`: **{med(ratios):.1f}×** "
        f"(rounds {min(ratios):.1f}–{max(ratios):.1f}×; target ≥ {TARGET:g}×): the two "
        "arms' 8-trial sweeps less their 1-trial sweeps.",
        f"* The same against the default batch's 1-trial sweep as start-up for both "
        f"(`(T₈(batch 1) − T₁(default)) / (T₈(default) − T₁(default))`): "
        f"{med(newcomer):.1f}× (rounds {min(newcomer):.1f}–{max(newcomer):.1f}×).",
        f"* Identical rows at both batch sizes: **{'yes' if identical else 'NO'}**.",
        "",
        breakdown(default),
        before_after(default, rounds),
        sweep_before_after(sweep_rounds),
    ]
    return "\n".join(lines)


def cycle_share(batch: int, trials: int = GRID["trials"]) -> dict[str, float]:
    """CPU µs per learner-step of the grid's learners run in-process
    (:func:`sins.sweep.tasks.run_learners`, in tasks of ``batch``) for ``trials`` trials:
    in all, inside SINS' CBR cycles, and the rest (the simulator, the navigator, the
    loop). A cycle runs packed with the batch's others (``LaneCycles.run``, one call per
    step for every lane due: ``sins.engine.cycles``) or as the learner's own call
    (``SinsLearner._cycle``: a library's first case, a block of draws used up); both are
    timed around each call, and the share and µs (wall clock) of each kind of cycle
    reported."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-cycle-") as tmp:
        path = Path(tmp) / "grid.yaml"
        path.write_text(yaml.safe_dump({**GRID, "trials": trials}, sort_keys=False), "utf-8")
        grid = load_grid(path)
    tasks = list(learner_tasks(grid, list(grid.learner_keys())))
    run_learners(tasks[:1])  # compiled, warmed
    spent = [0.0]
    paths = {"packed": [0.0, 0], "own": [0.0, 0]}
    original, packed_run = SinsLearner._cycle, LaneCycles.run

    def timed(self: SinsLearner, perceiver: Any, now: float) -> None:
        t0, w0 = time.process_time(), time.perf_counter()
        original(self, perceiver, now)
        spent[0] += time.process_time() - t0
        paths["own"][0] += time.perf_counter() - w0
        paths["own"][1] += 1

    def timed_run(self: LaneCycles, due: Any, *args: Any) -> Any:
        t0, w0 = time.process_time(), time.perf_counter()
        codes = packed_run(self, due, *args)
        spent[0] += time.process_time() - t0
        paths["packed"][0] += time.perf_counter() - w0
        n = int(self.packed[due].sum()) if codes is None else int(
            (codes == cycle.DONE).sum()
        )
        paths["packed"][1] += n
        return codes

    SinsLearner._cycle = timed  # type: ignore[method-assign]
    LaneCycles.run = timed_run  # type: ignore[method-assign]
    try:
        c0 = time.process_time()
        chunks = [tasks[k : k + batch] for k in range(0, len(tasks), batch)]
        results = [r for chunk in chunks for r in run_learners(chunk)]
        total = time.process_time() - c0
    finally:
        SinsLearner._cycle = original  # type: ignore[method-assign]
        LaneCycles.run = packed_run  # type: ignore[method-assign]
    steps = sum(int(row["steps"]) for r in results for row in r.rows)
    cycles = sum(n for _, n in paths.values())
    return {
        "total": total / steps * 1e6,
        "cycle": spent[0] / steps * 1e6,
        "rest": (total - spent[0]) / steps * 1e6,
        **{f"{k}_share": n / cycles for k, (_, n) in paths.items()},
        **{f"{k}_us": t / max(n, 1) * 1e6 for k, (t, n) in paths.items()},
    }


def breakdown(default: int) -> str:
    """Where a learner-step's CPU time goes at ``--batch 1`` and at the default batch."""
    one, many = cycle_share(1), cycle_share(default)
    return "\n".join([
        "### Where the difference goes",
        "",
        f"CPU µs per learner-step, the grid's {GRID['learners'] * 4} learners run in this "
        f"process (`sins.sweep.tasks.run_learners`) for the grid's {GRID['trials']} trials, "
        "SINS' CBR cycles (once per control interval) timed around each call:",
        "",
        "| | `--batch 1` | default batch | ratio |",
        "|---|---:|---:|---:|",
        *(
            f"| {label} | {one[key]:.1f} | {many[key]:.1f} | {one[key] / many[key]:.1f}× |"
            for key, label in (
                ("total", "a learner-step"),
                ("cycle", "in the CBR cycles"),
                ("rest", "the rest (simulator, navigator, loop)"),
            )
        ),
        "",
        f"At the default batch, {many['packed_share']:.1%} of the cycles ran packed, the "
        "cycles of every lane due at a step in one compiled call "
        "(`sins.engine.cycles.LaneCycles.run` → `sins.cbr.cycle.interval_ends`), "
        f"{many['packed_us']:.1f} µs a cycle (wall clock; at `--batch 1`, one lane a call, "
        f"{one['packed_us']:.1f} µs); the other {many['own_share']:.1%} were the "
        "learner's own (`SinsLearner._cycle`: a library's first case, a block of draws used "
        f"up), {many['own_us']:.1f} µs each.",
        "",
    ])


BEFORE = (
    ("93dd712", "each learner's cycle its own compiled call (stop 38's end)"),
    ("5cd56f1", "the cycles of a batch in one call (stop 39's end)"),
)
"""Earlier trees the learner-step is measured against (:func:`before_after`), oldest first."""

_STEP_COST = """
import json, sys, tempfile, time, yaml
from pathlib import Path
from sins.sweep import load_grid
from sins.sweep.tasks import learner_tasks, run_learners
grid_data, batch = json.loads(sys.argv[1]), int(sys.argv[2])
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "grid.yaml"
    path.write_text(yaml.safe_dump(grid_data, sort_keys=False), "utf-8")
    grid = load_grid(path)
tasks = list(learner_tasks(grid, list(grid.learner_keys())))
run_learners(tasks[:1])
cpu = time.process_time()
results = [r for k in range(0, len(tasks), batch) for r in run_learners(tasks[k : k + batch])]
cpu = time.process_time() - cpu
print(cpu / sum(int(row["steps"]) for r in results for row in r.rows) * 1e6)
"""
"""CPU µs per learner-step of the grid's learners, in tasks of a batch, in a tree of its
own (the script runs with that tree first on ``PYTHONPATH``)."""


def _step_cost(tree: Path, batch: int) -> float:
    out = subprocess.run(
        [sys.executable, "-c", _STEP_COST, json.dumps(GRID), str(batch)],
        capture_output=True, text=True, check=True, cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
    )
    return float(out.stdout.strip().splitlines()[-1])


def before_after(default: int, rounds: int) -> str:
    """CPU µs per learner-step at ``--batch 1`` and the default batch, this tree against
    each of :data:`BEFORE` (``git archive``), each in a subprocess, rounds interleaved;
    with no git history, nothing."""
    costs: dict[tuple[str, int], list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-before-") as tmp:
        trees = {commit: baseline_tree(Path(tmp), commit) for commit, _ in BEFORE}
        if any(tree is None for tree in trees.values()):
            return ""
        where = {**{c: t for c, t in trees.items() if t is not None}, "now": ROOT}
        for tree in where.values():
            _step_cost(tree, default)  # its kernels compiled into its tree's cache
        # the default batch's runs are short (seconds) and the machine drifts by tens of
        # per cent within a minute: three times the rounds, each in the order of the last
        # reversed, so that a drift through a round weighs on every tree alike
        order = list(where.items())
        for batch, n in ((1, rounds), (default, 3 * rounds)):
            for _ in range(n):
                for who, tree in order:
                    costs.setdefault((who, batch), []).append(_step_cost(tree, batch))
                order.reverse()

    def med(who: str, batch: int) -> float:
        return statistics.median(costs[who, batch])

    def paired(who: str, batch: int) -> list[float]:
        return [b / n for b, n in zip(costs[who, batch], costs["now", batch], strict=True)]

    def ratio(who: str) -> float:
        return med(who, 1) / med(who, default)

    labels = [(commit, f"`{commit}`: {label}") for commit, label in BEFORE]
    rows = [
        f"| {label} | {med(who, 1):.1f} | {med(who, default):.1f} | {ratio(who):.1f}× |"
        for who, label in (*labels, ("now", "now"))
    ]
    against = [
        f"* against `{commit}`: a learner-step at the default batch "
        f"**{statistics.median(paired(commit, default)):.2f}×** cheaper now (rounds "
        f"{min(paired(commit, default)):.2f}–{max(paired(commit, default)):.2f}×), at "
        f"`--batch 1` {statistics.median(paired(commit, 1)):.2f}× "
        f"({min(paired(commit, 1)):.2f}–{max(paired(commit, 1)):.2f}×)."
        for commit, _ in BEFORE
    ]
    return "\n".join([
        "### Against earlier trees",
        "",
        f"CPU µs per learner-step of the grid's {GRID['learners'] * 4} learners for its "
        f"{GRID['trials']} trials (`sins.sweep.tasks.run_learners`, no timers inside), in "
        f"tasks of one learner and of the default batch ({default}), this tree against "
        "earlier ones, each in a process of its own; interleaved rounds (at `--batch 1` "
        f"{rounds}, at the default batch {3 * rounds}, each round in the order of the last "
        "reversed), medians; the ratio is the medians'.",
        "",
        "| | `--batch 1` | default batch | ratio |",
        "|---|---:|---:|---:|",
        *rows,
        "",
        "Paired rounds:",
        "",
        *against,
        "",
    ])


SWEEP_BEFORE = BEFORE[-1]
"""The tree :func:`sweep_before_after` runs ``sins sweep`` of, beside this one."""

_SWEEP_COST = """
import json, sys, tempfile, time, yaml
from pathlib import Path
from sins.sweep import run_sweep

def main():
    grid_data = json.loads(sys.argv[1])
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        walls = {}
        for name, trials in (("warm", 1), ("full", grid_data["trials"]), ("short", 1)):
            path = folder / f"{name}.yaml"
            path.write_text(yaml.safe_dump({**grid_data, "trials": trials}), "utf-8")
            t0 = time.perf_counter()
            run_sweep(path, folder / name, workers=1, scheduler=None, progress=None)
            walls[name] = time.perf_counter() - t0
    print(json.dumps(walls))

if __name__ == "__main__":
    main()
"""
"""The default batch's 8- and 1-trial sweeps in a tree of its own (after a 1-trial sweep
that starts the fork server and loads the kernels): wall seconds of each."""


def _sweep_cost(tree: Path, folder: Path) -> dict[str, float]:
    script = folder / "sweep_cost.py"  # a file: the fork server's workers import __main__
    script.write_text(_SWEEP_COST, "utf-8")
    out = subprocess.run(
        [sys.executable, str(script), json.dumps(GRID)],
        capture_output=True, text=True, check=True, cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
    )
    walls: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return walls


def sweep_before_after(rounds: int) -> str:
    """A trial through ``sins sweep`` at the default batch, this tree against
    :data:`SWEEP_BEFORE`, each tree's sweeps in a process of its own, rounds interleaved;
    with no git history, nothing."""
    commit, label = SWEEP_BEFORE
    per_trial: dict[str, list[float]] = {commit: [], "now": []}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-tree-") as tmp:
        folder = Path(tmp)
        tree = baseline_tree(folder, commit)
        if tree is None:
            return ""
        order = [(commit, tree), ("now", ROOT)]
        for _ in range(rounds):
            for who, where in order:
                walls = _sweep_cost(where, folder)
                per_trial[who].append(
                    (walls["full"] - walls["short"]) / (GRID["trials"] - 1) / 64 * 1e3
                )
            order.reverse()
    paired = [b / n for b, n in zip(per_trial[commit], per_trial["now"], strict=True)]
    return "\n".join([
        "### Through `sins sweep`, against the last stop's tree",
        "",
        f"The default batch's sweep of the grid (8 trials less 1, as above), in a process "
        f"of its own for `{commit}` ({label}) and for this tree, {rounds} interleaved "
        "rounds: ms per trial (wall), medians.",
        "",
        "| | ms per trial |",
        "|---|---:|",
        f"| `{commit}` | {statistics.median(per_trial[commit]):.2f} |",
        f"| now | {statistics.median(per_trial['now']):.2f} |",
        "",
        f"* a trial at the default batch through `sins sweep` **{statistics.median(paired):.2f}×**"
        f" cheaper now (rounds {min(paired):.2f}–{max(paired):.2f}×).",
        "",
    ])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--sweep-rounds", type=int, default=11)
    parser.add_argument("--out", type=Path, help="Also write the section to this file.")
    args = parser.parse_args()
    section = run(args.rounds, args.sweep_rounds)
    print(section)
    if args.out is not None:
        atomic_write_text(args.out, section + "\n")


if __name__ == "__main__":
    main()
