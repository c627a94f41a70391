"""The unit of work: one learner, from an empty library (or where an interrupted run
left it, :class:`Checkpoint`) through its trials in order.

:func:`run_learners` is the one task function every executor runs (a local process or a
Dask worker): a batch of learners in lockstep (:mod:`sins.engine`). It takes everything
it needs in its :class:`LearnerTask` s (configuration, world, seed), touches no file and
no global state, and returns the learners' rows, so neither where it runs nor which
learners share its batch can change what it computes.
"""

from __future__ import annotations

import os
import resource
import socket
import sys
import time as wallclock
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import psutil

from sins.agent.avoid_past import DeadEnds
from sins.agent.contract import Learner
from sins.agent.trials import TRIAL_COLUMNS, kept_memory
from sins.cbr.library import library_bytes
from sins.config import SinsConfig, config_digest
from sins.engine import MAX_BATCH, LearnerJob, iter_lockstep
from sins.learners import entry, make_learner
from sins.sim.world import World
from sins.sweep.grid import Grid


def sweep_columns(extra: tuple[str, ...]) -> tuple[str, ...]:
    """Columns of a sweep's ``trials.csv``: ``cell``, ``learner``, the ``sins run`` columns,
    the extra factor columns, and ``wall_time`` last (the only non-deterministic one)."""
    core = tuple(c for c in TRIAL_COLUMNS if c != "wall_time")
    return ("cell", "learner", *core, *extra, "wall_time")


@dataclass(frozen=True)
class LearnerTask:
    """One learner: cell ``cell``, index ``learner`` (0-based within the cell)."""

    cell: int
    learner: int
    seed: int
    trials: int
    config: SinsConfig
    world: World
    extra: tuple[tuple[str, Any], ...]
    """Extra factor columns and their (CSV) values."""
    save_library: bool = False
    start: Checkpoint | None = None
    """Where an interrupted run of this learner stopped: it continues from there."""

    @property
    def key(self) -> tuple[int, int]:
        return self.cell, self.learner


@dataclass(frozen=True)
class Checkpoint:
    """A learner as of its last finished trial: enough to continue it exactly (its trials
    depend on the seed, the experience and what it carries — its case library, or the
    dead ends it keeps without one)."""

    experience: int
    """Trials finished."""
    library: bytes | None = None
    """Its case library (:func:`~sins.cbr.library.library_snapshot`), for a learner that
    has one."""
    kept: DeadEnds | None = None
    """The dead ends it keeps, for a learner without a library (Learning Momentum)."""


@dataclass(frozen=True)
class LearnerResult:
    """A finished learner: its rows in experience order, optionally its final library
    (``.npz`` bytes), and where and how it ran (not part of the results)."""

    cell: int
    learner: int
    rows: tuple[dict[str, Any], ...]
    library: bytes | None
    wall_time: float
    cpu_time: float
    """CPU seconds the learner used (its process's user + system time)."""
    worker: str
    rss: int
    """Resident memory of the worker process when the learner finished (bytes)."""
    peak_rss: int
    """High-water mark of the worker process's resident memory so far (bytes)."""

    @property
    def key(self) -> tuple[int, int]:
        return self.cell, self.learner


@dataclass(frozen=True)
class TrialDone:
    """What a running learner reports after each trial: its row and where it stands
    (the parent keeps them, so an interrupted sweep loses no finished trial)."""

    cell: int
    learner: int
    experience: int
    time: float
    """The trial's time (simulated s)."""
    row: dict[str, Any] | None = None
    """The trial's ``trials.csv`` row."""
    checkpoint: Checkpoint | None = None
    """The learner after this trial."""

    @property
    def key(self) -> tuple[int, int]:
        return self.cell, self.learner


def peak_rss_bytes() -> int:
    """This process's peak resident set size (``ru_maxrss``; KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def run_learner(
    task: LearnerTask, report: Callable[[TrialDone], None] | None = None
) -> LearnerResult:
    """Run one learner: :func:`run_learners` on a batch of one."""
    return run_learners((task,), report)[0]


def run_learners(
    batch: Sequence[LearnerTask], report: Callable[[TrialDone], None] | None = None
) -> tuple[LearnerResult, ...]:
    """Run a batch of learners in lockstep (:func:`sins.engine.iter_lockstep`), each a fresh
    learner of the kind its configuration names (:func:`sins.learners.make_learner`:
    ``learner.kind``) through ``task.trials`` trials seeded ``task.seed``: each learner's rows are
    those of ``sins.agent.trials.iter_trials`` for it alone, whatever the batch. ``report``
    hears of each trial as it ends; it cannot change what is computed.

    The results come in the batch's order. A learner's ``wall_time`` and ``cpu_time`` are
    the batch's shared equally among its learners; a learner that raises fails the batch
    with :class:`~sins.engine.LearnerError` naming it."""
    if not 1 <= len(batch) <= MAX_BATCH:
        raise ValueError(f"a batch holds 1..{MAX_BATCH} learners, not {len(batch)}")
    t0, cpu0 = wallclock.perf_counter(), wallclock.process_time()
    made = [_learner(task) for task in batch]
    kept = [
        kept_memory(task.config, learner, task.world)
        for task, learner in zip(batch, made, strict=True)
    ]
    for task, held in zip(batch, kept, strict=True):
        if task.start is not None and task.start.kept is not None and held is not None:
            _restore(held, task.start.kept)
    starts = [0 if task.start is None else task.start.experience for task in batch]
    learners = [
        LearnerJob(
            task.world, task.config, learner, task.trials - start, task.seed,
            experience_start=start, kept=held,
        )
        for task, learner, start, held in zip(batch, made, starts, kept, strict=True)
    ]
    modes = [task.config.learner.kind for task in batch]
    digests = [config_digest(task.config) for task in batch]  # once, not once a trial
    rows: list[list[dict[str, Any]]] = [[] for _ in batch]
    for i, record in iter_lockstep(learners):
        task = batch[i]
        row = {
            "cell": task.cell,
            "learner": task.learner,
            **record.row(task.config, task.world, modes[i], digests[i]),
            **dict(task.extra),
        }
        row["trial"] = record.experience  # a sweep's learner starts empty: trial = experience
        rows[i].append(row)
        if report is not None:
            state = _checkpoint(record.experience, made[i], kept[i])
            report(TrialDone(task.cell, task.learner, record.experience, float(row["time"]),
                             row, state))
    share = 1.0 / len(batch)
    wall = (wallclock.perf_counter() - t0) * share
    cpu = (wallclock.process_time() - cpu0) * share
    worker = f"{socket.gethostname()}:{os.getpid()}"
    rss, peak = int(psutil.Process().memory_info().rss), peak_rss_bytes()
    return tuple(
        LearnerResult(
            cell=task.cell,
            learner=task.learner,
            rows=tuple(rows[i]),
            library=final_file(learner, task.save_library),
            wall_time=wall,
            cpu_time=cpu,
            worker=worker,
            rss=rss,
            peak_rss=peak,
        )
        for i, (task, learner) in enumerate(zip(batch, made, strict=True))
    )


def _learner(task: LearnerTask) -> Learner:
    """A new learner for ``task``, or the one its checkpoint holds."""
    start = task.start
    if start is None or start.library is None:
        return make_learner(task.config)
    return checkpoint_learner(start.library, task.config, "checkpoint")


def checkpoint_learner(state: bytes, config: SinsConfig, name: str) -> Learner:
    """The learner whose ``snapshot()`` a checkpoint holds (``name`` names it in messages)."""
    return make_learner(config, entry(config.learner.kind).restore_state(state, config, name))


def final_file(learner: Learner, save_library: bool) -> bytes | None:
    """The file a finished learner leaves in ``libraries/`` when asked: SINS' case library."""
    library = getattr(learner, "library", None)
    return library_bytes(library) if save_library and library is not None else None


def _checkpoint(experience: int, learner: Learner, kept: DeadEnds | None) -> Checkpoint:
    """``learner`` after its trial at ``experience``, as a :class:`Checkpoint`: its
    snapshot when it persists (SINS' library holds its dead ends too), else the dead ends
    it keeps."""
    snapshot = getattr(learner, "snapshot", None)  # a PersistentLearner (isinstance: ~40 µs)
    if snapshot is not None:
        return Checkpoint(experience, snapshot())
    if kept is None or kept.origin is None:
        return Checkpoint(experience)
    copy = DeadEnds(kept.origin.copy(), kept.cells.copy(), kept.time.copy())
    return Checkpoint(experience, kept=copy)


def _restore(held: DeadEnds, saved: DeadEnds) -> None:
    """Put the dead ends ``saved`` into the learner's own ``held`` (the object its trials
    update)."""
    held.origin = None if saved.origin is None else saved.origin.copy()
    held.cells = saved.cells.copy()
    held.time = saved.time.copy()


def learner_batches(tasks: Iterable[LearnerTask], size: int) -> Iterator[tuple[LearnerTask, ...]]:
    """``tasks`` in consecutive batches of ``size`` (the last may be smaller)."""
    if not 1 <= size <= MAX_BATCH:
        raise ValueError(f"a batch holds 1..{MAX_BATCH} learners, not {size}")
    batch: list[LearnerTask] = []
    for task in tasks:
        batch.append(task)
        if len(batch) == size:
            yield tuple(batch)
            batch = []
    if batch:
        yield tuple(batch)


def learner_tasks(
    grid: Grid,
    keys: list[tuple[int, int]],
    save_library: bool = False,
    starts: dict[tuple[int, int], Checkpoint] | None = None,
) -> Iterator[LearnerTask]:
    """The tasks of the learners ``keys`` of ``grid``, in the order given, each from its
    checkpoint in ``starts`` if it has one."""
    for cell_index, learner in keys:
        cell = grid.cells[cell_index]
        labels = grid.cell_labels(cell)
        yield LearnerTask(
            cell=cell_index,
            learner=learner,
            seed=cell.seed(grid.seed, learner),
            trials=grid.trials,
            config=cell.config,
            world=cell.world.world,
            extra=tuple((c, labels[c]) for c in grid.extra_columns),
            save_library=save_library,
            start=(starts or {}).get((cell_index, learner)),
        )
