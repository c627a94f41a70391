"""Benchmark of ``sins.cbr.retrieve.retrieve`` (paper 4.2: exhaustive retrieval, the
paper's bottleneck, must be fast).

``run()`` returns a Markdown section: median time of one ``retrieve`` call for
libraries of N full-length cases (L = 20 associations of D = 8 values) against an H = 20
deep environment history, the straightforward numpy loop over positions as a baseline at
N = 10,000, and the peak temporary memory (tracemalloc) at N = 10,000. BLAS is pinned to one
thread while timing (threadpoolctl), so the numbers are for one core.

Run directly with ``python benchmarks/bench_retrieve.py``.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import time
import tracemalloc
from collections.abc import Callable, Iterator
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.cbr.retrieve import retrieve

SIZES = (10, 100, 1000, 3000, 10_000)
L, H, D = 20, 20, 8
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
    n_cases: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    cases = rng.random((n_cases, L, D))
    lengths = np.full(n_cases, L, dtype=np.intp)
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


def run() -> str:
    """Time ``retrieve`` and the naive baseline; return a Markdown section."""
    rng = np.random.default_rng(SEED)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    timings: dict[int, _Timing] = {}
    with _one_blas_thread() as (blas, pinned):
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
    unpinned = _time(partial(retrieve, cases, lengths, env, H, w), min_seconds=0.5)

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

    # Memory is measured without timing; tracemalloc sees numpy's allocations.
    library_bytes = cases.nbytes
    peak_fast = _peak_temporary_bytes(partial(retrieve, cases, lengths, env, H, w))
    peak_naive = _peak_temporary_bytes(partial(naive_retrieve, cases, lengths, env, H, w))

    # "One core" = CPU time of the calling thread with BLAS pinned to one thread; unpinned,
    # BLAS worker threads' time would be missing from it, so fall back to wall time.
    judged = top.cpu_median if pinned else top.wall_median
    verdict = "meets" if judged <= TARGET_MS else "MISSES"
    mb = 1024.0**2
    lines = [
        "## Retrieval kernel (`sins.cbr.retrieve.retrieve`)",
        "",
        f"Exhaustive best match over N full-length cases, L = {L} associations of D = {D} "
        f"values, environment history H = {H} deep (every position of every case scored). "
        f"Times of one call after warm-up, calls back to back (at least {MIN_REPS} and "
        f"{MIN_SECONDS:g} s per row): wall-clock median and min, and the median CPU time of "
        "the calling thread, which excludes waiting for a core on a shared machine. "
        f"BLAS: {blas}; `OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '')!s}` "
        f"(empty = unset); numpy {np.__version__}; {os.cpu_count()} CPUs, 1-min load "
        f"average {load:.2f} at start.",
        "",
        "| N cases | wall median (ms) | wall min (ms) | CPU median (ms) | reps "
        "| naive loop over p: wall / CPU median (ms) | speed-up (CPU medians) |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *rows,
        "",
        f"Target ≤ {TARGET_MS:.0f} ms at N = 10,000 on one core: **{verdict}** "
        f"(CPU median {top.cpu_median:.2f} ms, wall median {top.wall_median:.2f} ms). "
        f"Without pinning BLAS (default threads): wall median {unpinned.wall_median:.2f} ms. "
        "Cold caches: a 64 MiB buffer is streamed before each call. NaN padding: a block "
        "holding NaN beyond the lengths is recomputed from a garbage-zeroed copy.",
        "",
        f"Peak temporary memory at N = 10,000 (tracemalloc, includes the internal (N, L) "
        f"score matrix): retrieve {peak_fast / mb:.2f} MiB = "
        f"{peak_fast / library_bytes:.2f}× the library ({library_bytes / mb:.2f} MiB); "
        f"naive loop {peak_naive / mb:.2f} MiB = {peak_naive / library_bytes:.2f}×.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
