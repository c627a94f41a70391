"""Benchmark of ``sins.cbr.retrieve.retrieve`` (paper 4.2: exhaustive retrieval, the
paper's bottleneck, must be fast).

``run()`` returns a Markdown section: median time of one ``retrieve`` call for the SINS learner's
default library (20 and 50 cases of L = 10) and for libraries of N full-length cases
(L = 20 associations of D = 8 values) against an H = 20 deep environment history, the
straightforward numpy loop over positions as a baseline at N = 10,000, and the peak
temporary memory (tracemalloc) at N = 10,000. BLAS (used by the baseline only) is pinned to
one thread while timing (threadpoolctl), so the numbers are for one core.

Run directly with ``python -m benchmarks.bench_retrieve``; with ``--against FILE`` it
instead times another implementation of ``retrieve`` (e.g. main's, saved with
``git show main:sins/cbr/retrieve.py > FILE``) against this tree's, µs per call.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import os
import statistics
import time
import timeit
import tracemalloc
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.cbr.retrieve import retrieve

SIZES = (10, 100, 1000, 3000, 10_000)
L, H, D = 20, 20, 8
SMALL = (20, 50)
"""Library sizes of the SINS learner's default shape (``max_cases`` 20, ``max_case_size`` 10)."""
SMALL_L = 10
SMALL_TARGET_US = 15.0
COMPARE_SHAPES = ((20, 10), (50, 10), (10_000, 20))
"""``(N, L)`` rows of ``--against`` (H = 20, D = 8)."""
TARGET_MS = 5.0
MIN_REPS = 20
MIN_SECONDS = 1.0  # per row: small libraries get many more repetitions than MIN_REPS
COLD_FLUSH_BYTES = 64 * 2**20
SEED = 20240601


def naive_retrieve(
    cases: NDArray[np.float64],
    lengths: NDArray[np.intp],
    env: NDArray[np.float64],
    env_length: int,
    weights: NDArray[np.float64],
) -> tuple[int, int, float]:
    """Baseline: the formula vectorised over cases, one numpy pass per position ``p``."""
    n_cases, max_len, _ = cases.shape
    l_e = env_length - 1
    sm = np.full((n_cases, max_len), np.inf)
    for p in range(max_len):
        m = min(p, l_e)
        window = cases[:, p - m : p + 1][:, ::-1]  # window[:, i] = C(p - i)
        diff = env[None, : m + 1] - window
        sm[:, p] = ((diff * diff) @ weights).sum(axis=1) / (p + 1)
    sm[np.arange(max_len)[None, :] >= lengths[:, None]] = np.inf
    k = int(np.argmin(sm))
    return k // max_len, k % max_len, float(sm.flat[k])


def _library(
    n_cases: int, rng: np.random.Generator, max_len: int = L
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    cases = rng.random((n_cases, max_len, D))
    lengths = np.full(n_cases, max_len, dtype=np.intp)
    env = rng.random((H, D))
    return cases, lengths, env, np.ones(D)


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[tuple[str, bool]]:
    """Pin BLAS (and OpenMP) pools to one thread; yields (description of the BLAS, pinned)."""
    try:
        from threadpoolctl import threadpool_info, threadpool_limits
    except ImportError:
        yield "threadpoolctl not installed: BLAS threads NOT pinned", False
        return
    info = [p for p in threadpool_info() if p.get("user_api") == "blas"]
    desc = ", ".join(
        f"{p.get('internal_api')} {p.get('version')} ({p.get('architecture')} kernels, "
        f"default {p.get('num_threads')} threads)"
        for p in info
    )
    with threadpool_limits(limits=1):
        yield f"{desc or 'unknown BLAS'}; pinned to 1 thread", True


class _Timing:
    """Per-call wall-clock and calling-thread CPU times (ms) of one benchmarked function."""

    def __init__(self, wall: list[float], cpu: list[float]) -> None:
        self.wall, self.cpu = wall, cpu
        self.reps = len(wall)
        self.wall_median = statistics.median(wall)
        self.wall_min = min(wall)
        self.cpu_median = statistics.median(cpu)


def _time(
    fn: Callable[[], Any],
    min_reps: int = MIN_REPS,
    min_seconds: float = MIN_SECONDS,
    before: Callable[[], Any] | None = None,
) -> _Timing:
    """Call ``fn`` back to back after a warm-up; ``before`` (untimed) runs before each call.

    The CPU time is the calling thread's (``time.thread_time``): with BLAS pinned to one
    thread all the work is there, and it excludes time the thread waits for a core while
    other processes run, which inflates wall-clock medians on a shared machine.
    """
    for _ in range(3):  # warm-up: page in the data, let BLAS allocate its buffers
        fn()
    wall: list[float] = []
    cpu: list[float] = []
    start = time.perf_counter()
    while len(wall) < min_reps or time.perf_counter() - start < min_seconds:
        if before is not None:
            before()
        c0, t0 = time.thread_time(), time.perf_counter()
        fn()
        t1, c1 = time.perf_counter(), time.thread_time()
        wall.append(1e3 * (t1 - t0))
        cpu.append(1e3 * (c1 - c0))
    return _Timing(wall, cpu)


def _peak_temporary_bytes(fn: Callable[[], Any]) -> int:
    """Peak bytes allocated during ``fn()`` above what was live before it (tracemalloc)."""
    fn()  # warm-up outside tracing
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak - before


def _small_timings() -> dict[int, _Timing]:
    """The SINS learner's default library shape: ``SMALL`` cases of ``SMALL_L`` associations (its
    own seed, so the rows of ``SIZES`` keep their data)."""
    rng = np.random.default_rng(SEED + 1)
    out: dict[int, _Timing] = {}
    for n in SMALL:
        cases, lengths, env, w = _library(n, rng, SMALL_L)
        out[n] = _time(partial(retrieve, cases, lengths, env, H, w))
    return out


def run() -> str:
    """Time ``retrieve`` and the naive baseline; return a Markdown section."""
    rng = np.random.default_rng(SEED)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    timings: dict[int, _Timing] = {}
    with _one_blas_thread() as (blas, pinned):
        small = _small_timings()
        for n in SIZES:
            cases, lengths, env, w = _library(n, rng)
            timings[n] = _time(partial(retrieve, cases, lengths, env, H, w))

        # The N = 10,000 library of the loop above from here on.
        n = SIZES[-1]
        fast = retrieve(cases, lengths, env, H, w)
        slow = naive_retrieve(cases, lengths, env, H, w)
        if fast[:2] != slow[:2] or not np.isclose(fast[2], slow[2], rtol=1e-9, atol=1e-12):
            raise AssertionError(f"fast {fast} and naive {slow} disagree")
        naive = _time(partial(naive_retrieve, cases, lengths, env, H, w), min_seconds=0.0)

        # Caches flushed before every call, as when a control loop touches other data between
        # retrievals: streams a buffer well beyond the L2 caches and this VM's share of L3.
        flush = np.ones(COLD_FLUSH_BYTES // 8)
        cold = _time(
            partial(retrieve, cases, lengths, env, H, w),
            before=partial(np.add, flush, 1.0, out=flush),
        )
        del flush

        ragged = rng.integers(1, L + 1, n).astype(np.intp)
        nan_pad = cases.copy()
        nan_pad[np.arange(L)[None, :] >= ragged[:, None]] = np.nan
        zero_pad = np.where(np.isnan(nan_pad), 0.0, nan_pad)
        nan_t = _time(partial(retrieve, nan_pad, ragged, env, H, w), min_seconds=0.5)
        zero_t = _time(partial(retrieve, zero_pad, ragged, env, H, w), min_seconds=0.5)
        # Every case a copy of case 0: each one ties with the best, so the scan's early exit
        # abandons few positions (its slow case; a library the learner would never build).
        same = np.repeat(cases[:1], n, axis=0)
        same_t = _time(partial(retrieve, same, lengths, env, H, w), min_seconds=0.5)
        del same

    def row(label: str, t: _Timing, extra: str = "| | |") -> str:
        return (
            f"| {label} | {t.wall_median:.3f} | {t.wall_min:.3f} | {t.cpu_median:.3f} "
            f"| {t.reps} {extra}"
        )

    top = timings[n]
    rows = [row(f"{m:,}", timings[m]) for m in SIZES[:-1]]
    rows.append(
        row(
            f"{n:,}",
            top,
            f"| {naive.wall_median:.1f} / {naive.cpu_median:.1f} ({naive.reps} reps) "
            f"| {naive.cpu_median / top.cpu_median:.0f}× |",
        )
    )
    rows.append(row(f"{n:,}, cold caches", cold))
    rows.append(row(f"{n:,}, random lengths, zero padding", zero_t))
    rows.append(row(f"{n:,}, random lengths, NaN padding", nan_t))
    rows.append(row(f"{n:,} identical cases", same_t))
    small_rows = [
        f"| {m} | {SMALL_L} | {1e3 * t.cpu_median:.1f} | {1e3 * t.wall_median:.1f} | {t.reps} |"
        for m, t in small.items()
    ]

    # Memory is measured without timing; tracemalloc sees numpy's allocations.
    library_bytes = cases.nbytes
    peak_fast = _peak_temporary_bytes(partial(retrieve, cases, lengths, env, H, w))
    peak_naive = _peak_temporary_bytes(partial(naive_retrieve, cases, lengths, env, H, w))

    # "One core" = CPU time of the calling thread; retrieve itself is single-threaded, but
    # unpinned BLAS threads would run the baseline's time elsewhere, so then use wall time.
    judged = top.cpu_median if pinned else top.wall_median
    verdict = "meets" if judged <= TARGET_MS else "MISSES"
    small_us = 1e3 * small[SMALL[0]].cpu_median
    small_verdict = "meets" if small_us <= SMALL_TARGET_US else "MISSES"
    mb = 1024.0**2
    lines = [
        "## Retrieval kernel (`sins.cbr.retrieve.retrieve`)",
        "",
        "One compiled scan (numba, no fastmath) scores every position of every case with the "
        "paper's formula in a fixed order, so the answer is the same bits on any CPU. "
        f"Environment history H = {H} deep, D = {D} values per association. "
        f"Times of one call after warm-up, calls back to back (at least {MIN_REPS} and "
        f"{MIN_SECONDS:g} s per row): wall-clock median and min, and the median CPU time of "
        "the calling thread, which excludes waiting for a core on a shared machine. "
        f"BLAS (the naive baseline's): {blas}; "
        f"`OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '')!s}` "
        f"(empty = unset); numpy {np.__version__}; {os.cpu_count()} CPUs, 1-min load "
        f"average {load:.2f} at start.",
        "",
        "The SINS learner's default library (`max_cases` 20, `max_case_size` 10), called once per "
        "control interval by every learner:",
        "",
        "| N cases | L | CPU median (µs) | wall median (µs) | reps |",
        "|---:|---:|---:|---:|---:|",
        *small_rows,
        "",
        f"Target ≤ {SMALL_TARGET_US:.0f} µs at N = {SMALL[0]}: **{small_verdict}**.",
        "",
        f"Large libraries of N full-length cases, L = {L}:",
        "",
        "| N cases | wall median (ms) | wall min (ms) | CPU median (ms) | reps "
        "| naive loop over p: wall / CPU median (ms) | speed-up (CPU medians) |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *rows,
        "",
        f"Target ≤ {TARGET_MS:.0f} ms at N = 10,000 on one core: **{verdict}** "
        f"(CPU median {top.cpu_median:.2f} ms, wall median {top.wall_median:.2f} ms). "
        "Cold caches: a 64 MiB buffer is streamed before each call. Padding beyond the "
        "lengths is never read, NaN or not. Identical cases: every case ties with the best, "
        "so the scan abandons few positions early.",
        "",
        f"Peak temporary memory at N = 10,000 (tracemalloc): retrieve {peak_fast / mb:.2f} MiB "
        f"= {peak_fast / library_bytes:.2f}× the library ({library_bytes / mb:.2f} MiB); "
        f"naive loop {peak_naive / mb:.2f} MiB = {peak_naive / library_bytes:.2f}×.",
        "",
    ]
    return "\n".join(lines)


def _load_module(path: Path) -> Any:
    """Import the Python file ``path`` as a module of its own (not via ``sys.path``)."""
    spec = importlib.util.spec_from_file_location("retrieve_under_comparison", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compare(other_path: Path, repeat: int = 15) -> str:
    """µs per ``retrieve`` call at ``COMPARE_SHAPES``: ``other_path``'s against this tree's.

    Each figure is the median over ``repeat`` ``timeit`` runs (calling-thread CPU time,
    BLAS pinned to one thread) of the mean per call within a run. The two must return the
    same case and position, and ``SM`` within 1e-12.
    """
    other = _load_module(other_path).retrieve
    rng = np.random.default_rng(SEED)
    lines = [
        f"| N | L | {other_path.name} (µs) | this tree (µs) | ratio |",
        "|---:|---:|---:|---:|---:|",
    ]
    with _one_blas_thread():
        for n, max_len in COMPARE_SHAPES:
            cases, lengths, env, w = _library(n, rng, max_len)
            a, b = other(cases, lengths, env, H, w), retrieve(cases, lengths, env, H, w)
            if a[:2] != b[:2] or abs(a[2] - b[2]) > 1e-12:
                raise AssertionError(f"{other_path} {a} and this tree {b} disagree")
            number = 2000 if n < 1000 else 20
            us = []
            for fn in (other, retrieve):
                timer = timeit.Timer(partial(fn, cases, lengths, env, H, w), timer=time.thread_time)
                timer.timeit(max(1, number // 10))  # warm-up
                runs = timer.repeat(repeat=repeat, number=number)
                us.append(1e6 * statistics.median(runs) / number)
            lines.append(
                f"| {n:,} | {max_len} | {us[0]:.1f} | {us[1]:.1f} | {us[0] / us[1]:.1f}× |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument(
        "--against", type=Path, help="another retrieve.py to time against this tree's"
    )
    args = parser.parse_args()
    print(compare(args.against) if args.against else run())


if __name__ == "__main__":
    main()
