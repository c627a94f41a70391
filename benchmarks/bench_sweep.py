"""Sweep throughput: the same learners on 1 and 2 local workers and a 2-worker Dask cluster.

A fixed grid (4 corner cells of study 1 × 2 learners × 20 trials on the 15 % world) runs
end to end through ``run_sweep`` (pool or client start-up included) on each executor;
trials per second, the 2-worker speed-up, Dask against the local pool and each worker's
memory come from those runs. The wall time of ``experiments/study1.yaml`` is projected
from a measured sample of it: learner 0 of each of its 16 cells, all 30 trials, on two
workers — the very tasks of the full study (seeds do not depend on the learner count),
one fifth of them.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from sins.fileio import atomic_write_text
from sins.sweep import SweepSummary, load_grid, run_sweep

ROOT = Path(__file__).resolve().parent.parent
STUDY1 = ROOT / "experiments" / "study1.yaml"
WORLD = ROOT / "worlds" / "clutter15.yaml"
MB = 1024 * 1024

FIXED_GRID: dict[str, Any] = {
    "version": 2,
    "worlds": [str(WORLD)],
    "factors": {"learner.max_cases": [10, 80], "learner.max_case_size": [5, 20]},
    "learners": 8,
    "trials": 20,
    "seed": 1,
    "time_limit": 300,
}

BATCH = 8
"""Learners per task in every run here, so that one and two workers run the same tasks
(4 of them) and the speed-up measures the workers, not the batch size."""


def _numeric(out: Path) -> list[str]:
    """trials.csv lines without the wall_time column (the last)."""
    lines = (out / "trials.csv").read_text(encoding="utf-8").splitlines()
    return [line.rsplit(",", 1)[0] for line in lines]


def _timed(grid: Path, out: Path, **kw: Any) -> tuple[float, SweepSummary]:
    t0 = time.perf_counter()
    summary = run_sweep(grid, out, save_libraries=False, progress=None, **kw)
    return time.perf_counter() - t0, summary


def _best(grid: Path, out: Path, repeats: int, **kw: Any) -> tuple[float, SweepSummary]:
    """The fastest of ``repeats`` runs, each into a fresh directory (``out``-0, -1, …).

    The minimum estimates the cost without interference from other load on the machine."""
    runs = [_timed(grid, out.with_name(f"{out.name}-{i}"), **kw) for i in range(repeats)]
    return min(runs, key=lambda r: r[0])


def _memory_rows(label: str, summary: SweepSummary) -> list[str]:
    rows = []
    for i, (_, w) in enumerate(sorted(summary.workers.items())):
        share = w.cpu_time / w.busy_time if w.busy_time else float("nan")
        rows.append(
            f"| {label} | {i} | {w.learners} | {w.first_rss / MB:.0f} | "
            f"{w.last_rss / MB:.0f} | {w.peak_rss / MB:.0f} | {w.cpu_time:.1f} | {share:.2f} |"
        )
    return rows


def _overhead(wall: float, summary: SweepSummary) -> float:
    """Wall time not spent in the busiest worker's learners: start-up, writes, assembly."""
    return wall - max((w.busy_time for w in summary.workers.values()), default=0.0)


def _row(label: str, wall: float, n_trials: int, summary: SweepSummary) -> str:
    return (
        f"| {label} | {wall:.1f} | {n_trials / wall:.2f} | {_overhead(wall, summary):.2f} | "
        f"{_cpu_share(summary):.2f} |"
    )


def _cpu_share(summary: SweepSummary) -> float:
    """CPU seconds the learners got per wall second they ran (1.0: a core each, unshared)."""
    busy = sum(w.busy_time for w in summary.workers.values())
    return sum(w.cpu_time for w in summary.workers.values()) / busy if busy else float("nan")


def _dask_run(grid: Path, out: Path, repeats: int) -> tuple[float, SweepSummary]:
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        return _best(
            grid, out, repeats, workers=None, scheduler=cluster.scheduler_address, batch=BATCH
        )


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f} (1 min), {five:.2f} (5 min)"


def run(repeats: int = 2) -> str:
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        folder = Path(tmp)
        grid = folder / "fixed.yaml"
        grid.write_text(yaml.safe_dump(FIXED_GRID, sort_keys=False), encoding="utf-8")
        n_trials = load_grid(grid).n_trials

        load_before = _load()
        wall1, s1 = _best(grid, folder / "w1", repeats, workers=1, scheduler=None, batch=BATCH)
        wall2, s2 = _best(grid, folder / "w2", repeats, workers=2, scheduler=None, batch=BATCH)
        wall_dask, s_dask = _dask_run(grid, folder / "dask", repeats)
        outs = [folder / f"{name}-0" for name in ("w1", "w2", "dask")]
        identical = _numeric(outs[0]) == _numeric(outs[1]) == _numeric(outs[2])

        study = yaml.safe_load(STUDY1.read_text(encoding="utf-8"))
        full_trials = load_grid(STUDY1).n_trials
        sample = {
            **study,
            "learners": 1,
            "worlds": [str((STUDY1.parent / w).resolve()) for w in study["worlds"]],
        }
        sample_grid = folder / "study1-sample.yaml"
        sample_grid.write_text(yaml.safe_dump(sample, sort_keys=False), encoding="utf-8")
        sample_trials = load_grid(sample_grid).n_trials
        wall_sample, s_sample = _timed(sample_grid, folder / "sample", workers=2, scheduler=None)

    rate1, rate2, rate_dask = n_trials / wall1, n_trials / wall2, n_trials / wall_dask
    projected = wall_sample * full_trials / sample_trials
    peak = max(w.peak_rss for s in (s1, s2, s_sample) for w in s.workers.values())
    dask_rss = max(w.last_rss for w in s_dask.workers.values())
    dask_peak = max(w.peak_rss for w in s_dask.workers.values())
    speedup = rate2 / rate1
    dask_ratio = rate_dask / rate2
    lines = [
        "## Sweep (`sins sweep`)",
        "",
        f"Fixed grid: 4 cells (max cases 10/80 × max case size 5/20) × 8 learners × 20 trials "
        f"= {n_trials} trials on `worlds/clutter15.yaml`, time limit 300 s, in tasks of "
        f"{BATCH} learners run in lockstep (`--batch {BATCH}`: the same 4 tasks on one worker "
        "and on two); wall time of the "
        f"whole `run_sweep` (start-up included), fastest of {repeats} runs each, "
        f"{os.cpu_count()} cores. Load average before: {load_before}; after: {_load()} "
        "(other work on the machine slows the parallel runs most).",
        "",
        "| executor | wall (s) | trials / s | overhead (s) | CPU share |",
        "|---|---:|---:|---:|---:|",
        _row("local pool, 1 worker", wall1, n_trials, s1),
        _row("local pool, 2 workers", wall2, n_trials, s2),
        _row("Dask LocalCluster, 2 worker processes × 1 thread", wall_dask, n_trials, s_dask),
        "",
        "Overhead: wall time outside the busiest worker's learners (process start-up, imports, "
        "writes, assembly; the Dask cluster was already running). CPU share: CPU seconds the "
        "learners got per wall second they ran — 1.00 means each worker had a core to itself, "
        "lower means other processes took part of the machine.",
        "",
        f"* 2 workers / 1 worker: **{speedup:.2f}×** (target ≥ 1.8×).",
        f"* Dask / local pool (2 workers each): **{dask_ratio:.2f}** (target ≥ 0.85).",
        f"* Identical numeric results across the three: **{'yes' if identical else 'NO'}**.",
        f"* Study 1 (`experiments/study1.yaml`, {full_trials} trials): a measured sample of "
        f"{sample_trials} of its trials (learner 0 of each of its 16 cells) took "
        f"{wall_sample:.1f} s on 2 workers ⇒ projected **{projected / 60:.1f} min** for the "
        "whole study (target ≤ 10 min).",
        f"* Peak worker RSS: **{max(peak, dask_rss) / MB:.0f} MB** (target ≤ 300 MB): local "
        f"pool workers' peak {peak / MB:.0f} MB; Dask workers resident {dask_rss / MB:.0f} MB "
        f"(their `ru_maxrss` reads {dask_peak / MB:.0f} MB: on Linux it keeps the size of the "
        "process the worker was forked from, before its exec). A worker now also holds numba "
        "and its LLVM (about 90 MB), and runs a batch of learners at once for it.",
        "",
        "Each worker: memory (MB) — resident after its first and its last learner, and peak "
        "— and the CPU seconds its learners used, with their CPU share:",
        "",
        "| run | worker | learners | RSS first | RSS last | peak | CPU (s) | CPU share |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
        *_memory_rows("pool ×1", s1),
        *_memory_rows("pool ×2", s2),
        *_memory_rows("dask ×2", s_dask),
        *_memory_rows("study 1 sample, pool ×2", s_sample),
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, help="Also write the section to this file.")
    args = parser.parse_args()
    section = run()
    print(section)
    if args.out is not None:
        atomic_write_text(args.out, section + "\n")


if __name__ == "__main__":
    main()
