"""``run_sweep``: validate a grid, run its missing learners on an executor, assemble.

Everything is checked before any work: the grid (:func:`~sins.sweep.grid.load_grid`),
the output directory (a sweep of the same grid, or new), the executor (a Dask
scheduler must answer within seconds). Then each learner still missing runs as one
task; the parent writes each finished learner's file as it arrives; when all are done it
assembles ``trials.csv`` and ``cells.csv``. Interrupted at any point, the same call
resumes: finished learners are kept, never redone.
"""

from __future__ import annotations

import logging
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import sins
from sins.agent.trials import EarlyLate, early_late, rows_to_csv
from sins.config import SinsConfig, check_number
from sins.engine import MAX_BATCH, LearnerError
from sins.engine.kernels import compile_kernels, kernels_cached
from sins.errors import InputError, RunFailure, param
from sins.fileio import check_writable_directory
from sins.sweep.cells import CellStats, cell_stats, cells_columns
from sins.sweep.executors import MAX_WORKERS, Executor, TaskError, check_address, make_executor
from sins.sweep.grid import Grid, identity_diff, load_grid
from sins.sweep.manifest import end_run, new_manifest, start_run
from sins.sweep.results import ResultsDir, learner_name, write_csv
from sins.sweep.tasks import (
    Checkpoint,
    LearnerResult,
    LearnerTask,
    TrialDone,
    checkpoint_learner,
    final_file,
    learner_batches,
    learner_tasks,
    run_learners,
    sweep_columns,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepProgress:
    """What the progress callback is told: once at the start (``event`` ``"start"``,
    ``last`` is ``None``), after each trial a worker finishes (``"trial"``), and after each
    learner is safely on disk (``"learner"``)."""

    total: int
    """Learners in the grid."""
    done: int
    """Learners finished, counting those from earlier runs."""
    resumed: int
    """Learners that were already finished when this run started."""
    trials_per_learner: int
    executor: str
    last: tuple[int, int] | None = None
    """``(cell, learner)`` that just finished."""
    last_label: str = ""
    last_time: float | None = None
    """The time of its trial just finished (``"trial"``), or at its last experience level
    (``"learner"``), simulated s."""
    event: Literal["start", "trial", "learner"] = "start"
    trials_done: int = 0
    """Trials finished, counting those of learners finished earlier."""


ProgressCallback = Callable[[SweepProgress], None]


@dataclass
class WorkerStats:
    """One worker process over the sweep, from its learners' reports: memory (bytes) and
    time (s)."""

    learners: int = 0
    first_rss: int = 0
    last_rss: int = 0
    peak_rss: int = 0
    busy_time: float = 0.0
    """Wall seconds spent running learners."""
    cpu_time: float = 0.0
    """CPU seconds those learners used (below ``busy_time`` when the machine is contended)."""

    def add(self, result: LearnerResult) -> None:
        if self.learners == 0:
            self.first_rss = result.rss
        self.learners += 1
        self.busy_time += result.wall_time
        self.cpu_time += result.cpu_time
        self.last_rss = result.rss
        self.peak_rss = max(self.peak_rss, result.peak_rss)


@dataclass(frozen=True)
class CellSummary:
    """A cell's median time (s) at its first and last experience level, and over its
    first and last trials (:func:`~sins.agent.trials.early_late`: trials 1–5 against
    26–30 of a 30-trial sweep, every learner's)."""

    cell: int
    labels: dict[str, object]
    first: CellStats
    last: CellStats
    early_late: EarlyLate | None = None


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did and wrote."""

    out: Path
    grid_sha256: str
    executor: str
    learners_total: int
    learners_run: int
    learners_resumed: int
    trials_per_learner: int
    wall_time: float
    cells: tuple[CellSummary, ...]
    label_columns: tuple[str, ...]
    workers: dict[str, WorkerStats] = field(default_factory=dict)
    files: tuple[Path, ...] = ()
    """``trials.csv``, ``cells.csv``, ``grid.yaml`` and ``manifest.json``, in that order."""
    trials_total: int = 0
    """Rows of ``trials.csv`` (every learner's trials)."""
    started_by: str | None = None
    """The sins version that started this directory, when it is not this one."""
    libraries_missing: int = 0
    """With ``save_libraries``: learners finished earlier without a saved library."""
    notes: tuple[str, ...] = ()
    """What was repaired on the way: a learner whose checkpoint could not be continued
    from (cut short by a power cut, edited) started again."""

    @property
    def trials_run(self) -> int:
        return self.learners_run * self.trials_per_learner


def _check_out(results: ResultsDir, grid: Grid) -> bool:
    """Whether ``results`` holds this grid's sweep already; refuse another grid's."""
    if not results.check_usable():
        return False
    manifest = results.read_manifest()
    if manifest.get("grid_sha256") != grid.sha256:
        old = manifest.get("grid_identity")
        diff = identity_diff(old, grid.identity()) if isinstance(old, dict) else []
        what = f" (differs in: {', '.join(diff[:6])})" if diff else ""
        raise InputError(
            f"{param('out')} {results.root}: holds a sweep of a different grid{what}; rerun that "
            f"grid ({results.grid} is a copy) or choose a new {param('out')}"
        )
    return True


def _initialise(results: ResultsDir, grid: Grid) -> dict[str, object]:
    """Write the worlds, grid.yaml and (last, marking the directory a sweep's) manifest."""
    from sins.fileio import atomic_write_text

    files = {}
    for w in grid.worlds:
        rel = f"worlds/{w.name}.yaml"
        atomic_write_text(results.root / rel, w.text)
        files[w.name] = rel
    atomic_write_text(results.grid, grid.canonical_yaml(files))
    manifest = new_manifest(grid.sha256, grid.identity(), grid.source)
    results.write_manifest(manifest)
    return manifest


def _describe_failure(err: TaskError, grid: Grid) -> RunFailure:
    task, cause = err.task, err.__cause__
    where, message = "a learner", str(err)
    if isinstance(task, tuple) and isinstance(cause, LearnerError) and cause.index < len(task):
        task = task[cause.index]
        inner = cause.__cause__ or cause
        message = f"{type(inner).__name__}: {inner}"
    elif isinstance(task, tuple) and len(task) == 1:
        task = task[0]
    if isinstance(task, LearnerTask):
        cell = grid.cells[task.cell]
        where = f"learner {learner_name(task.cell, task.learner)} ({cell.label()})"
    return RunFailure(f"{where} failed: {message}; fix it and rerun to resume")


DEFAULT_BATCH = 64
"""Most learners one executor task runs in lockstep when ``batch`` is not given: a SINS
learner's step costs 8.6 µs at 16, 5.3 at 32, 4.2 at 64 and no less at 128 on the
development machine (``benchmarks/results.md``, the batched engine)."""


def batch_size(batch: int | None, learners: int, slots: int) -> int:
    """Learners per executor task: ``batch`` if given; else as even as can be with at most
    :data:`DEFAULT_BATCH` each and a number of tasks that is a multiple of ``slots``, so
    that no worker waits idle through a last round run by the others."""
    if batch is not None:
        check_number(batch, param("batch"), 1, MAX_BATCH, integer=True)
        return batch
    slots = max(1, slots)
    tasks = -(-max(1, learners) // DEFAULT_BATCH)
    tasks = -(-tasks // slots) * slots
    return max(1, -(-learners // tasks))


def _assemble(results: ResultsDir, grid: Grid) -> tuple[CellSummary, ...]:
    """Write ``trials.csv`` and ``cells.csv`` from the learner files."""
    columns = sweep_columns(grid.extra_columns)
    keys = list(grid.learner_keys())
    results.assemble_trials(keys, columns, grid.trials)
    rows: list[dict[str, object]] = []
    summaries = []
    for cell in grid.cells:
        observations = []
        for learner in range(grid.learners):
            for row in results.read_learner((cell.index, learner), columns):
                observations.append(
                    (int(row["experience"]), float(row["time"]), row["reached"] == "True")
                )
        stats = cell_stats(cell.index, observations)
        labels = grid.cell_labels(cell)
        rows.extend(s.row(labels) for s in stats)
        ends = early_late([(e, t) for e, t, _ in observations])
        summaries.append(CellSummary(cell.index, labels, stats[0], stats[-1], ends))
    write_csv(results.cells, rows, cells_columns(grid.label_columns))
    return tuple(summaries)


@dataclass
class _Tally:
    """What this run has done so far (kept up to date, so an interruption can record it)."""

    learners_run: int = 0
    workers: dict[str, WorkerStats] = field(default_factory=dict)


def _run_learners(
    executor: Executor,
    grid: Grid,
    results: ResultsDir,
    keys: list[tuple[int, int]],
    save_libraries: bool,
    report: ProgressCallback,
    tally: _Tally,
    batch: int,
    partial: dict[tuple[int, int], tuple[list[str], Checkpoint]],
) -> None:
    """Run the learners ``keys`` in batches of ``batch``, each from its checkpoint in
    ``partial`` if it has one: every trial a worker finishes replaces its learner's
    checkpoint (and is reported), every learner is written to disk as it finishes."""
    columns = sweep_columns(grid.extra_columns)
    resumed = grid.n_learners - len(keys)
    description = executor.description
    lines = {key: list(held[0]) for key, held in partial.items()}
    """Each running learner's finished rows (CSV data lines), its checkpoint's first."""
    trials_done = resumed * grid.trials + sum(len(v) for v in lines.values())

    def progress(event: Literal["trial", "learner"], key: tuple[int, int], time: float) -> None:
        report(
            SweepProgress(
                grid.n_learners,
                resumed + tally.learners_run,
                resumed,
                grid.trials,
                description,
                last=key,
                last_label=grid.cells[key[0]].label(),
                last_time=time,
                event=event,
                trials_done=trials_done,
            )
        )

    def on_trial(done: TrialDone) -> None:
        nonlocal trials_done
        held = lines.setdefault(done.key, [])
        if done.row is None or done.checkpoint is None or len(held) != done.experience - 1:
            return  # not the next trial of this learner (a task run again): already kept
        held.append(rows_to_csv([done.row], columns).split("\n", 1)[1])
        trials_done += 1
        results.write_checkpoint(done.key, held, columns, done.checkpoint)
        progress("trial", done.key, done.time)

    starts = {key: held[1] for key, held in partial.items()}
    batches = learner_batches(learner_tasks(grid, keys, save_libraries, starts), batch)
    for finished in executor.imap_unordered(run_learners, batches, on_event=on_trial):
        for result in finished:
            before = partial.get(result.key, ([], None))[0]
            rows = rows_to_csv(result.rows, columns).split("\n", 1)[1]
            results.write_finished(
                result.key, [*before, rows], columns, result.library
            )
            tally.learners_run += 1
            tally.workers.setdefault(result.worker, WorkerStats()).add(result)
            trials_done += grid.trials - len(lines.pop(result.key, []))
            progress("learner", result.key, float(result.rows[-1]["time"]))


def _resumable(
    results: ResultsDir,
    grid: Grid,
    keys: list[tuple[int, int]],
    save_libraries: bool,
    notes: list[str],
) -> dict[tuple[int, int], tuple[list[str], Checkpoint]]:
    """The checkpoints of the learners ``keys`` still to run, checked against the grid
    (a learner whose checkpoint holds every trial is written out here, finished; one
    that cannot be continued from starts again, with a line in ``notes``)."""
    columns = sweep_columns(grid.extra_columns)
    wanted = set(keys)
    partial = {}
    held, torn = results.checkpoints(columns, grid.trials)
    notes.extend(torn)
    for key, (lines, state) in held.items():
        if key not in wanted:
            results.drop_checkpoint(key)  # finished meanwhile, or not of this grid
            continue
        cell = grid.cells[key[0]]
        try:
            _check_state(results.partial / learner_name(*key), state, cell.config)
        except InputError as err:
            notes.append(f"{err}: learner {learner_name(*key)} starts again")
            results.drop_checkpoint(key)
            continue
        if state.experience == grid.trials:  # it finished, its learner file not yet written
            final = None
            if save_libraries and state.library is not None:
                name = str(results.partial / learner_name(*key))
                final = final_file(checkpoint_learner(state.library, cell.config, name), True)
            results.write_finished(key, lines, columns, final)
            continue
        partial[key] = (lines, state)
    return partial


def _check_state(path: Path, state: Checkpoint, config: SinsConfig) -> None:
    """Refuse a checkpoint whose state this cell's learner cannot continue from."""
    if state.library is not None:
        learner = checkpoint_learner(state.library, config, str(path))
        if learner.experience != state.experience:
            raise InputError(f"{path}: its learner's experience is not its rows'")
    kept = state.kept
    if kept is not None:
        side = config.navigator.avoid_past.side
        cells = kept.cells
        if cells.size and (cells.min() < 0 or cells.max() >= side):
            raise InputError(f"{path}: its dead ends lie outside the memory's grid")


def _open_manifest(results: ResultsDir, grid: Grid) -> dict[str, Any]:
    """The manifest of an existing sweep of ``grid``, or of a newly initialised one."""
    if not _check_out(results, grid):
        return _initialise(results, grid)
    return results.read_manifest()


def run_sweep(
    grid_path: Path,
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    save_libraries: bool = False,
    progress: ProgressCallback | None = None,
    batch: int | None = None,
    executor: Executor | None = None,
) -> SweepSummary:
    """Run (or finish) the sweep of ``grid_path`` into ``out``.

    ``workers``: local processes (default every core); ``scheduler``: a Dask scheduler
    address instead. ``batch``: learners per task, run in lockstep by one worker
    (:mod:`sins.engine`; default :func:`batch_size`); it changes no number, only the speed.
    ``executor``: run on this one instead of making one from ``workers``/``scheduler``
    (not both); it is left open for the caller, who may run several sweeps on it (a
    :class:`~sins.sweep.executors.LocalPool` with ``persistent=True`` keeps its worker
    processes between them).
    ``save_libraries`` also writes each learner's final library. The simulator's kernels
    are compiled here first if numba's cache lacks them
    (:func:`sins.engine.kernels.compile_kernels`), so that the workers load them instead of
    each compiling them at once.
    ``progress`` is called at the start, after each trial a worker finishes and after
    each learner is written (:class:`SweepProgress`).

    Raises :class:`InputError` (nothing run) for a bad grid, a directory holding another
    grid's sweep or something else, an unreachable scheduler; :class:`RunFailure` when a
    learner raised. ``KeyboardInterrupt`` propagates after the workers are stopped;
    finished learners stay on disk either way, and the same call resumes.
    """
    t0 = wallclock.perf_counter()
    if workers is not None:
        check_number(workers, param("workers"), 1, MAX_WORKERS, integer=True)
    if batch is not None:
        check_number(batch, param("batch"), 1, MAX_BATCH, integer=True)
    if workers is not None and scheduler is not None:
        raise InputError(
            f"give {param('workers')} or {param('scheduler')}, not both (a cluster has its "
            "own workers)"
        )
    if scheduler is not None:
        check_address(scheduler)
    if executor is not None and (workers is not None or scheduler is not None):
        raise InputError(
            f"give an executor or {param('workers')}/{param('scheduler')}, not both"
        )
    given = executor
    grid = load_grid(grid_path)
    check_writable_directory(out, param("out"))
    results = ResultsDir(out)
    _check_out(results, grid)
    # Connect before writing anything, so an unusable executor leaves no trace.
    missing = set(grid.learner_keys()) - results.finished()
    if executor is None:
        executor = make_executor(workers, scheduler) if missing else None
    tally = _Tally()
    notes: list[str] = []
    try:
        with results.lock():
            manifest = _open_manifest(results, grid)
            version = manifest.get("sins_version")
            started_by = None if version == sins.__version__ else str(version)
            results.remove_stale_temps()
            keys = [k for k in grid.learner_keys() if k not in results.finished()]
            partial = _resumable(results, grid, keys, save_libraries, notes)
            finished = results.finished()
            keys = [k for k in keys if k not in finished]
            if keys and executor is None:
                executor = make_executor(workers, scheduler)
            description = executor.description if executor is not None else "nothing to run"
            resumed = grid.n_learners - len(keys)
            run = start_run(manifest, description, workers, scheduler, len(keys), resumed)
            kept_trials = sum(len(lines) for lines, _ in partial.values())
            size = batch_size(batch, len(keys), executor.slots if executor is not None else 1)
            run["batch"] = size
            results.write_manifest(manifest)
            report = progress or (lambda _: None)
            report(
                SweepProgress(
                    grid.n_learners,
                    resumed,
                    resumed,
                    grid.trials,
                    description,
                    trials_done=resumed * grid.trials + kept_trials,
                )
            )
            status = "failed"
            try:
                if executor is not None and keys:
                    if not kernels_cached():  # here, once: the workers then load them
                        compile_kernels()
                    _run_learners(
                        executor, grid, results, keys, save_libraries, report, tally, size,
                        partial,
                    )
                cells = _assemble(results, grid)
                status = "complete"
            except TaskError as err:
                raise _describe_failure(err, grid) from err
            except KeyboardInterrupt:
                status = "interrupted"
                raise
            finally:
                end_run(run, status, tally.learners_run)
                results.write_manifest(manifest)
    finally:
        if executor is not None and executor is not given:
            executor.close()
    lacking = 0
    if save_libraries:
        lacking = sum(
            not (results.libraries / f"{learner_name(*k)}.npz").exists()
            for k in grid.learner_keys()
        )
    return SweepSummary(
        out=out,
        grid_sha256=grid.sha256,
        executor=description,
        learners_total=grid.n_learners,
        learners_run=tally.learners_run,
        learners_resumed=resumed,
        trials_per_learner=grid.trials,
        wall_time=wallclock.perf_counter() - t0,
        cells=cells,
        label_columns=grid.label_columns,
        workers=tally.workers,
        files=(results.trials, results.cells, results.grid, results.manifest),
        trials_total=grid.n_trials,
        started_by=started_by,
        libraries_missing=lacking,
        notes=tuple(notes),
    )

