"""The executor interface: the local pool yields every result, reports a failing task,
and run_sweep works over any implementation of the protocol (here an in-process fake)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import pytest
from sweep_helpers import assert_same_results

from sins.errors import InputError, RunFailure
from sins.sweep import LocalPool, SweepSummary, make_executor, run_sweep
from sins.sweep.executors import TaskError

T = TypeVar("T")
R = TypeVar("R")


class InProcess:
    """A fake executor: runs tasks one by one in this process, in reverse order."""

    description = "in-process fake"
    slots = 1

    def __init__(self, fail_on: tuple[int, int] | None = None) -> None:
        self.fail_on = fail_on

    def imap_unordered(
        self, fn: Callable[..., R], tasks: Iterable[T], on_event: Any = None
    ) -> Iterator[R]:
        for task in reversed(list(tasks)):
            # a sweep's task is a batch of learners (a tuple): key it by its first
            first = task[0] if isinstance(task, tuple) else task
            if self.fail_on is not None and getattr(first, "key", None) == self.fail_on:
                raise TaskError(task, ZeroDivisionError("division by zero"))
            yield fn(task) if on_event is None else fn(task, on_event)

    def close(self) -> None:
        pass


def test_local_pool_yields_every_result() -> None:
    pool = LocalPool(2)
    assert pool.slots == 2 and pool.description == "local pool, 2 workers"
    assert sorted(pool.imap_unordered(math.sqrt, [1.0, 4.0, 9.0, 16.0, 25.0])) == [1, 2, 3, 4, 5]


def test_local_pool_reports_the_failing_task() -> None:
    pool = LocalPool(1)
    with pytest.raises(TaskError) as info:
        list(pool.imap_unordered(math.sqrt, [4.0, -1.0, 9.0]))
    assert info.value.task == -1.0
    assert isinstance(info.value.__cause__, ValueError)


def test_options_are_checked() -> None:
    """Errors name the parameters (``workers``), never a command-line flag; the CLI
    spells them as its options (``--workers``)."""
    from sins.cli.support import error_line

    with pytest.raises(InputError, match=r"^workers must be an integer in \[1, 256\], got 0"):
        LocalPool(0)
    with pytest.raises(InputError, match="not both") as info:
        make_executor(2, "tcp://127.0.0.1:8786")
    assert str(info.value).startswith("give workers or scheduler, not both")
    assert error_line(info.value).startswith("give --workers or --scheduler, not both")


def test_any_executor_gives_the_same_results(
    reference: tuple[Path, Path, SweepSummary], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid, ref_out, _ = reference
    monkeypatch.setattr("sins.sweep.execute.make_executor", lambda *a: InProcess())
    summary = run_sweep(
        grid, tmp_path / "o", workers=1, scheduler=None, save_libraries=False, progress=None
    )
    assert summary.executor == "in-process fake"
    assert_same_results(ref_out, tmp_path / "o")


def test_a_failing_learner_is_a_run_failure(
    reference: tuple[Path, Path, SweepSummary], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid, _, _ = reference
    fake: Any = InProcess(fail_on=(0, 1))
    monkeypatch.setattr("sins.sweep.execute.make_executor", lambda *a: fake)
    with pytest.raises(RunFailure, match=r"learner 0000-001 \(tiny10 max_cases=5\) failed"):
        run_sweep(
            grid,
            tmp_path / "o",
            workers=1,
            scheduler=None,
            save_libraries=False,
            progress=None,
            batch=1,  # one learner per task, so the fake can fail that one
        )
    manifest = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert manifest["runs"][-1]["status"] == "failed"
    assert manifest["runs"][-1]["learners_run"] == 4  # the ones after it, in reverse order


def _pid(_: object) -> int:
    import os

    return os.getpid()


def test_a_persistent_pool_keeps_its_workers_between_calls() -> None:
    pool = LocalPool(1, persistent=True)
    try:
        first = set(pool.imap_unordered(_pid, [1, 2]))
        second = set(pool.imap_unordered(_pid, [3]))
        assert len(first) == 1 and first == second  # the same worker process ran both
    finally:
        pool.close()
    fresh = LocalPool(1)
    again = set(fresh.imap_unordered(_pid, [1]))
    assert again.isdisjoint(first)


def test_run_sweep_takes_an_executor_and_leaves_it_open(
    reference: tuple[Path, Path, SweepSummary], tmp_path: Path
) -> None:
    grid, ref_out, _ = reference
    pool = LocalPool(1, persistent=True)
    try:
        run_sweep(grid, tmp_path / "a", executor=pool)
        run_sweep(grid, tmp_path / "b", executor=pool)
        assert pool._pool is not None  # still running: the caller closes it
    finally:
        pool.close()
    assert_same_results(ref_out, tmp_path / "a")
    assert_same_results(ref_out, tmp_path / "b")
    with pytest.raises(InputError, match="not both"):
        run_sweep(grid, tmp_path / "c", workers=1, executor=LocalPool(1))


def _sleep(seconds: float) -> int:
    import os
    import time

    time.sleep(seconds)
    return os.getpid()


def test_a_pool_stopped_early_leaves_no_worker_running() -> None:
    """What the sweep and `sins reproduce`'s emulated stage do on Ctrl-C or SIGTERM: the
    tasks still running are not waited for, their processes are terminated."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from sins.sweep.executors import stop_pool

    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    future = pool.submit(_sleep, 600.0)
    with pytest.raises(TimeoutError):
        future.result(timeout=1.0)  # running (a ten-minute task), not finished
    processes = list(pool._processes.values())  # type: ignore[attr-defined]
    stop_pool(pool, graceful=False)
    assert processes and not any(p.is_alive() for p in processes)
