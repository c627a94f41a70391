"""``sins run``: trials of one agent in one world, learning across them and across
invocations when given a case library.

The resolved configuration is written to ``OUT/config.yaml`` before the first trial, so
``sins run WORLD --config OUT/config.yaml`` with the same seed and trials replays the
run exactly (each row's ``config_digest`` says which configuration it ran under). The
library and ``trials.csv`` are written atomically after every completed trial, the
library first (:func:`sins.resume.commit_trial`); its ``experience`` is the source of
truth, and whatever a crash left is repaired when the same run is started again
(:func:`sins.resume.continue_results`). The run holds a lock on its library and on
``OUT/trials.csv`` from :func:`prepare_run` until it ends, so two runs never write one of
them at once. A library that fails to load is never overwritten. See
docs/reliability.md.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from sins.agent import StepObserver, Tuner
from sins.config import ParamsConfig, SinsConfig, format_validation_error, load_config
from sins.errors import InputError
from sins.experiment import (
    TRIAL_COLUMNS,
    config_yaml,
    iter_trials,
    static_tuner,
    write_trials_csv,
)
from sins.fileio import (
    atomic_write_text,
    check_writable_directory,
    file_lock,
    lock_file_for,
    missing_directories,
    remove_empty_directories,
)
from sins.resume import commit_trial, continue_results, discard_pending, remove_temps
from sins.sim.world import World, load_world

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunRequest:
    """Everything ``sins run`` was asked to do (already parsed, not yet validated)."""

    world_file: Path
    trials: int = 1
    seed: int = 0
    out: Path = Path("out/run")
    static: bool = True
    library: Path | None = None
    fresh: bool = False
    config_file: Path | None = None
    params: dict[str, float] | None = None
    time_limit: float | None = None
    plot: bool = False
    animate: Path | None = None
    trace: Path | None = None
    """Where to write the learner's per-control-interval trace (``trace.csv``)."""
    wait: bool = False
    """When another run holds the library or ``OUT/trials.csv``, wait for it instead of
    refusing (:class:`~sins.errors.LockBusy`)."""


CONFIG_FILE = "config.yaml"
"""The resolved configuration of a run, beside its ``trials.csv``."""

FrameProgress = Callable[[int, int], None]
"""Called with ``(frames done, frames in all)`` after each frame of an animation."""


@dataclass
class RunSummary:
    """What a run produced: its rows (``trials.csv`` mappings, this run's only) and a line
    per file written."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    config_file: Path | None = None
    """The resolved configuration written beside ``trials.csv``."""


def resolve_config(request: RunRequest) -> SinsConfig:
    """The run's configuration: the config file, then command-line overrides."""
    config = load_config(request.config_file)
    if request.params:
        merged = {**config.params.model_dump(), **request.params}
        try:
            params = ParamsConfig.model_validate(merged)
        except ValidationError as err:
            raise InputError(format_validation_error(err, "--params", ParamsConfig)) from None
        config = config.model_copy(update={"params": params})
    if request.time_limit is not None:
        if not (math.isfinite(request.time_limit) and request.time_limit > 0):
            raise InputError(f"--time-limit must be positive and finite, got {request.time_limit}")
        config = config.model_copy(
            update={"trial": config.trial.model_copy(update={"time_limit": request.time_limit})}
        )
    return config


def _check_out_dir(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    check_writable_directory(out, "--out")
    if (out / "manifest.json").exists():
        raise InputError(f"--out {out}: holds a sweep's results; choose another directory")


def _check_previous_results(
    request: RunRequest, experience: int
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows of ``OUT/trials.csv`` this run continues (``[]`` for a new results file), and
    a message for each repair of what a crash left. Call under the run's locks.

    Results already in ``--out`` are never silently replaced: a library with experience
    continues its ``trials.csv`` (rows are appended) once it is made to agree with the
    library (:func:`sins.resume.continue_results`); a new learner refuses an existing one
    unless ``fresh``.
    """
    csv_path = request.out / "trials.csv"
    if experience > 0 and not request.fresh:
        return continue_results(csv_path, experience)
    discard_pending(csv_path)
    if csv_path.exists() and not request.fresh:
        raise InputError(
            f"--out {request.out}: already holds a trials.csv of another run; choose another "
            "directory, or --fresh to replace it"
        )
    return [], []


def make_tuner(request: RunRequest, config: SinsConfig) -> tuple[Tuner, int]:
    """The tuner for the run and the experience it already holds."""
    if request.static:
        return static_tuner(config), 0
    from sins.cbr.library import LibraryShape, load_library
    from sins.cbr.tuner import SinsTuner

    if request.library is None:  # learn across this run's trials, keep nothing
        return SinsTuner(config), 0
    path = request.library
    if path.exists() and path.is_dir():
        raise InputError(f"--library {path}: is a directory, expected a .npz file")
    if path.exists() and not request.fresh:
        shape = LibraryShape.from_config(config.cbr, config.ranges)
        library = load_library(path, shape, config.cbr.reward_prior)
        return SinsTuner(config, library), library.experience
    if path.suffix != ".npz":
        raise InputError(f"--library {path}: a case library file must end in .npz")
    return SinsTuner(config), 0


@dataclass
class PreparedRun:
    """A validated run, ready to execute, holding its locks (see :func:`prepare_run`).

    Release them with :meth:`close` (or use it as a context manager); :func:`execute_run`
    also releases them when it ends.
    """

    request: RunRequest
    world: World
    config: SinsConfig
    tuner: Tuner
    experience: int
    previous_rows: list[dict[str, Any]] = field(default_factory=list)
    """Rows of an existing ``trials.csv`` this run continues."""
    messages: list[str] = field(default_factory=list)
    """What was repaired on the way: one line each (stale temp files, ``trials.csv``)."""
    locks: contextlib.ExitStack = field(default_factory=contextlib.ExitStack)

    @property
    def mode(self) -> str:
        return "static" if self.request.static else "learning"

    def close(self) -> None:
        """Release the locks (the run is over, or will not run)."""
        self.locks.close()

    def __enter__(self) -> PreparedRun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def prepare_run(
    request: RunRequest, on_wait: Callable[[str], None] | None = None
) -> PreparedRun:
    """Validate every input (world, config, overrides, output paths, library) up front, so
    bad input fails before anything is written; then lock the library and
    ``OUT/trials.csv`` and repair what an earlier run's crash left there.

    Locks: the library's first (then it is loaded), then ``trials.csv``'s; each is held
    until the returned run is closed. If another run holds one, raise
    :class:`~sins.errors.LockBusy`, or with ``request.wait`` call ``on_wait`` with the
    reason and wait for it. Repairs under the locks: temp files of interrupted writes are
    removed and ``trials.csv`` is made to agree with the library; each is a line in
    :attr:`PreparedRun.messages`.
    """
    world: World = load_world(request.world_file)
    config = resolve_config(request)
    _check_out_dir(request.out)
    if request.animate is not None:
        if request.animate.suffix.lower() != ".gif":
            raise InputError(
                f"--animate {request.animate}: the animation is written as a .gif file"
            )
        if request.animate.is_dir():
            raise InputError(f"--animate {request.animate}: is a directory")
    if request.library is not None and request.library.exists() and request.library.is_dir():
        raise InputError(f"--library {request.library}: is a directory, expected a .npz file")
    if request.static and request.library is not None:
        raise InputError("--static runs fixed gains: it neither loads nor saves a --library")
    if request.static and request.trace is not None:
        raise InputError("--static runs fixed gains: there are no learning cycles to --trace")
    if request.trace is not None:
        if request.trace.suffix.lower() != ".csv":
            raise InputError(f"--trace {request.trace}: the trace is written as a .csv file")
        if request.trace.is_dir():
            raise InputError(f"--trace {request.trace}: is a directory")
    for label, path in (
        ("--animate", request.animate),
        ("--library", request.library),
        ("--trace", request.trace),
    ):
        if path is not None:
            check_writable_directory(path.parent, label)
    # The body checks that the robot fits at the start; build one now to fail early.
    from sins.sim.body import SimBody

    SimBody(world, config.robot, np.random.default_rng(0))
    locks = contextlib.ExitStack()
    try:
        messages: list[str] = []
        library = request.library if not request.static else None
        # Locking creates the directories; a run that ends with them empty removes them.
        created = missing_directories(request.out)
        if library is not None:
            created += missing_directories(library.parent)
        locks.callback(remove_empty_directories, created)
        if library is not None:  # lock, clean, then load
            busy = f"{library}: another run is using this case library"
            locks.enter_context(
                file_lock(lock_file_for(library), busy, wait=request.wait, on_wait=on_wait)
            )
            messages += remove_temps([library])
        tuner, experience = make_tuner(request, config)
        busy = f"{request.out}: another run is writing its results there"
        locks.enter_context(
            file_lock(
                lock_file_for(request.out / "trials.csv"),
                busy,
                wait=request.wait,
                on_wait=on_wait,
            )
        )
        messages += remove_temps([request.out, request.trace, request.animate])
        previous, repairs = _check_previous_results(request, experience)
        messages += repairs
    except BaseException:
        locks.close()
        raise
    return PreparedRun(request, world, config, tuner, experience, previous, messages, locks)


def execute_run(
    prepared: PreparedRun,
    on_trial: Callable[[dict[str, Any]], None] | None = None,
    on_frame: FrameProgress | None = None,
) -> RunSummary:
    """Run the trials of a prepared run, then release its locks. Returns the rows and what
    was written. ``on_trial`` gets each trial's row as it finishes; ``on_frame`` follows
    the rendering of the animation (``request.animate``), frame by frame."""
    try:
        return _execute(prepared, on_trial, on_frame)
    finally:
        prepared.close()


def _execute(
    prepared: PreparedRun,
    on_trial: Callable[[dict[str, Any]], None] | None,
    on_frame: FrameProgress | None,
) -> RunSummary:
    request, world, config = prepared.request, prepared.world, prepared.config
    tuner, experience, mode = prepared.tuner, prepared.experience, prepared.mode
    summary = RunSummary(config_file=request.out / CONFIG_FILE)
    csv_path = request.out / "trials.csv"
    atomic_write_text(request.out / CONFIG_FILE, config_yaml(config))
    stale_plot = request.out / "paths.png"
    if not request.plot and stale_plot.exists():
        stale_plot.unlink()  # a plot of earlier trials must not sit beside new results
    paths: list[np.ndarray] = []
    recorder = None
    observers: dict[int, StepObserver] = {}
    if request.animate is not None:
        from sins.animation import TraceRecorder

        recorder = TraceRecorder()
        observers[request.trials] = recorder
    cycles = None
    if request.trace is not None:
        from sins.cbr.trace import TraceRecorder as CycleRecorder
        from sins.cbr.trace import trace_csv

        cycles = CycleRecorder()
        tuner.on_cycle = cycles  # type: ignore[attr-defined]
    for record in iter_trials(
        world,
        config,
        tuner,
        trials=request.trials,
        seed=request.seed,
        experience_start=experience,
        observers=observers,
    ):
        row = record.row(config, world, mode)
        summary.rows.append(row)
        paths.append(record.result.path)
        if cycles is not None and request.trace is not None:
            atomic_write_text(request.trace, trace_csv(cycles.rows))
        rows = [*prepared.previous_rows, *summary.rows]
        if request.library is not None and not request.static:
            from sins.cbr.library import save_library

            # the library first: its experience is what the next run trusts
            save = functools.partial(save_library, tuner.library, request.library)  # type: ignore[attr-defined]
            commit_trial(csv_path, rows, save)
        else:
            write_trials_csv(csv_path, rows)
        if on_trial is not None:
            on_trial(row)
    summary.messages.append(
        f"wrote {csv_path} ({len(summary.rows)} trial{'' if len(summary.rows) == 1 else 's'}, "
        f"columns: {len(TRIAL_COLUMNS)}) and its configuration {request.out / CONFIG_FILE}"
    )
    if request.library is not None and not request.static:
        summary.messages.append(
            f"saved {request.library} (experience {tuner.library.experience}, "  # type: ignore[attr-defined]
            f"{tuner.library.n_cases} cases)"  # type: ignore[attr-defined]
        )
    if cycles is not None:
        summary.messages.append(f"wrote {request.trace} ({len(cycles.rows)} control intervals)")
    if request.plot:
        from sins.plots import plot_paths

        png = request.out / "paths.png"
        labels = [f"trial {r['experience']} ({r['time']:.0f} s)" for r in summary.rows]
        plot_paths(
            world,
            paths,
            labels,
            png,
            times=[r["time"] for r in summary.rows],
            title=f"{world.name}: {mode}, {len(paths)} trials",
        )
        summary.messages.append(f"wrote {png}")
    if request.animate is not None and recorder is not None:
        from sins.animation import render_gif

        render_gif(world, recorder, request.animate, config.robot.radius, progress=on_frame)
        summary.messages.append(f"wrote {request.animate} (trial {summary.rows[-1]['experience']})")
    return summary
