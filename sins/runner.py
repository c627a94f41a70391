"""``sins run``: trials of one agent in one world, learning across them and across
invocations when given a case library.

The resolved configuration is written to ``OUT/config.yaml`` before the first trial, so
``sins run WORLD --config OUT/config.yaml`` with the same seed and trials replays the
run exactly (each row's ``config_digest`` says which configuration it ran under). The
library and ``trials.csv`` are written atomically after every completed trial, the
library first (:func:`sins.resume.commit_trial`); its ``experience`` is the source of
truth, and whatever a crash left is repaired when the same run is started again
(:func:`sins.resume.continue_results`). The run holds a lock on its library, on
``OUT/trials.csv`` and on a ``trace`` or ``animate`` file outside ``OUT``, from
:func:`prepare_run` until it ends, so two runs never write one of them at once. A library
that fails to load is never overwritten. ``OUT/run.json`` records what the run was asked
(:class:`sins.resume.RunPlan`), so the same command after an interruption finishes it. See
docs/reliability.md.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sins.agent.contract import Learner
from sins.agent.trial import StepObserver
from sins.agent.trials import (
    TRIAL_COLUMNS,
    EarlyLate,
    TrialRow,
    early_late,
    iter_trials,
    write_trials_csv,
)
from sins.config import (
    SinsConfig,
    TrialConfig,
    check_field,
    config_digest,
    config_yaml,
    load_config,
    parse_model,
)
from sins.errors import InputError, param
from sins.fileio import (
    atomic_write_text,
    check_writable_directory,
    file_lock,
    lock_file_for,
    missing_directories,
    remove_empty_directories,
    write_target,
)
from sins.learners import entry, make_learner, parse_settings, with_learner
from sins.resume import (
    RunPlan,
    commit_trial,
    continue_results,
    discard_pending,
    read_plan,
    read_trials,
    remove_temps,
    write_plan,
)
from sins.sim.world import World, check_goal_tolerance, load_world

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunRequest:
    """Everything ``sins run`` was asked to do (already parsed, not yet validated)."""

    world_file: Path
    trials: int = 1
    seed: int = 0
    out: Path = Path("out/run")
    learner: str | None = None
    """Who sets the gains (a registered learner: ``sins``, ``momentum``, ``fixed``, …),
    over the configuration's ``learner``; ``None``: the configuration's."""
    library: Path | None = None
    policy: Path | None = None
    """The file of a learner found offline (``learner.policy`` of ``tuned`` and ``policy``)."""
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
    """What a run produced: its rows (``trials.csv`` mappings, this run's only) and the
    files it wrote (``None``: not asked for)."""

    trials_csv: Path
    config_file: Path
    """The resolved configuration written beside ``trials.csv``."""
    rows: list[dict[str, Any]] = field(default_factory=list)
    columns: int = len(TRIAL_COLUMNS)
    """Columns of ``trials.csv``."""
    done_before: int = 0
    """Trials of this run done before an interruption (continued by this invocation)."""
    rows_in_file: int = 0
    """Rows of ``trials.csv`` now (earlier runs' in ``--out`` included)."""
    library: Path | None = None
    """The learner's file (SINS' case library, a tuner's history) saved after each trial."""
    library_experience: int = 0
    library_cases: int | None = None
    """Cases in the library (``None``: the learner keeps no cases, a tuner)."""
    trace: Path | None = None
    trace_cycles: int = 0
    """Control intervals in the trace."""
    plot: Path | None = None
    animation: Path | None = None
    animated_experience: int = 0
    """The experience of the trial the animation shows."""
    finished_before: bool = False
    """The same command had finished already: nothing was run or written, and ``rows``
    are its rows as ``OUT/trials.csv`` holds them."""
    early_late: EarlyLate | None = None
    """The median time of the command's first trials against its last
    (:func:`~sins.agent.trials.early_late`), over every trial it asked for."""


def resolve_config(request: RunRequest) -> SinsConfig:
    """The run's configuration: the config file, its learner replaced by the request's
    (that learner's default settings, unless the file names it) and given the request's
    ``policy`` file, then the request's ``params`` and ``time_limit``, the whole validated
    again (a gain outside its range is refused)."""
    config = load_config(request.config_file)
    if request.time_limit is not None:
        check_field(TrialConfig, "time_limit", request.time_limit, param("time_limit"), unit="s")
    if request.learner is not None:
        try:
            entry(request.learner)
        except InputError as err:
            raise InputError(f"{param('learner')}: {err}") from None
        config = with_learner(config, request.learner)
    if request.policy is not None:
        config = _with_policy(config, request.policy)
    if not request.params and request.time_limit is None:
        return config
    data = config.model_dump()
    source = param("config") if request.config_file is not None else "configuration"
    if request.params:
        data["params"] = {**data["params"], **request.params}
        source = param("params")
    if request.time_limit is not None:
        data["trial"]["time_limit"] = request.time_limit
    return parse_model(SinsConfig, data, source)


def _with_policy(config: SinsConfig, policy: Path) -> SinsConfig:
    """``config`` with its learner's ``policy`` file set to ``policy``; a learner that
    reads none (every learner but ``tuned`` and ``policy``) is refused."""
    settings = config.learner
    if "policy" not in type(settings).model_fields:
        raise InputError(
            f"{param('policy')} is the file of the policy and tuned learners, not of "
            f"{settings.kind} (choose one with {param('learner')})"
        )
    data = {**settings.model_dump(), "policy": str(policy)}
    return config.model_copy(update={"learner": parse_settings(data)})


def _check_out_dir(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"{param('out')} {out}: exists and is not a directory")
    check_writable_directory(out, param("out"))
    if (out / "manifest.json").exists():
        raise InputError(f"{param('out')} {out}: holds a sweep's results; choose another directory")


def _check_previous_results(
    request: RunRequest,
    experience: int,
    same: RunPlan | None,
    learns: bool,
    persists: bool = True,
) -> tuple[list[dict[str, Any]], list[str]]:
    """Rows of ``OUT/trials.csv`` this run continues (``[]`` for a new results file), and
    a message for each repair of what a crash left. Call under the run's locks.
    ``same``: the plan recorded in ``--out`` by this same command, if any.

    Results already in ``--out`` are never silently replaced: a library with experience
    continues its ``trials.csv`` (rows are appended) once it is made to agree with the
    library (:func:`sins.resume.continue_results`); an interrupted run of a learner that
    learns nothing (``learns``: false for fixed gains) continues (its trials depend on
    the seed and the trial's number only); an interrupted learner
    that lived in memory is gone, and a new learner refuses an existing file, unless
    ``fresh``.
    """
    csv_path = request.out / "trials.csv"
    if experience > 0 and not request.fresh:
        return continue_results(csv_path, experience)
    discard_pending(csv_path)
    if not csv_path.exists() or request.fresh:
        return [], []
    unfinished = same if same is not None and not same.finished else None
    if unfinished is not None and not learns:
        rows = read_trials(csv_path)
        if [int(r["experience"]) for r in rows] == list(range(1, len(rows) + 1)):
            return rows, []
    if unfinished is not None and learns and request.library is None:
        n = len(read_trials(csv_path))
        keep = (
            f", and {param('library')} FILE.npz keeps a learner that can continue"
            if persists
            else ""
        )
        raise InputError(
            f"{param('out')} {request.out}: holds {n} trial(s) of an interrupted run whose "
            f"learner lived in memory only (no {param('library')}), so what it learnt is lost "
            f"and it cannot continue; {param('fresh')} starts it again{keep}"
        )
    if same is not None and same.finished:
        raise InputError(
            f"{param('out')} {request.out}: already holds the finished results of this "
            f"command; choose another directory, or {param('fresh')} to replace them"
        )
    raise InputError(
        f"{param('out')} {request.out}: already holds a trials.csv of another run; choose "
        f"another directory, or {param('fresh')} to replace it"
    )


def run_command(request: RunRequest, config: SinsConfig) -> dict[str, Any]:
    """What, besides ``trials``, makes a rerun "the same command" (:class:`RunPlan`)."""
    return {
        "world": str(request.world_file),
        "seed": request.seed,
        "mode": config.learner.kind,
        "library": None if request.library is None else str(request.library),
        "config_digest": config_digest(config),
    }


def _same_command_plan(request: RunRequest, config: SinsConfig) -> RunPlan | None:
    """The plan recorded in ``--out`` by this same command (``--trials`` included), if
    any, finished or not."""
    if request.fresh:
        return None
    plan = read_plan(request.out)
    if plan is None or plan.trials != request.trials:
        return None
    return plan if plan.command == run_command(request, config) else None


def _trials_left(request: RunRequest, now: int, unfinished: RunPlan | None) -> tuple[int, int]:
    """``(start, done)``: the experience the run's ``trials`` count from and how many of
    them are done already (``now``: the experience, or the rows of a learner that learns
    nothing, so far). A plan whose trials are all done (stopped before it could say so)
    or that the library is behind of (it was replaced) is not continued: a new one starts
    from ``now``."""
    if unfinished is None:
        return now, 0
    done = now - unfinished.start_experience
    if not 0 <= done < request.trials:
        return now, 0
    return unfinished.start_experience, done


def _finished_rows(
    request: RunRequest, same: RunPlan | None, experience: int, learns: bool
) -> list[dict[str, Any]] | None:
    """The rows of ``OUT/trials.csv`` when ``same`` (the plan this same command recorded)
    is done — marked finished, or every trial written before it could say so — else
    ``None``. A finished command run again runs nothing, as a finished sweep does; a
    ``trials.csv`` that no longer holds its trials (moved away, edited) is not finished."""
    if same is None or request.fresh:
        return None
    try:
        rows = read_trials(request.out / "trials.csv")
    except InputError:
        return None
    if len(rows) < same.trials:
        return None
    # what the plan's trials count from: the library's experience (a library deleted or
    # replaced since is not the one the command finished with), or trials.csv's rows
    now = experience if learns and request.library is not None else len(rows)
    if now - same.start_experience < same.trials:
        return None
    return rows


def make_run_learner(request: RunRequest, config: SinsConfig) -> tuple[Learner, int]:
    """The run's learner (:func:`sins.learners.make_learner`), from ``request.library``
    when it exists and the learner persists (SINS' case library), and the experience it
    already holds. A library for a learner that keeps none is refused."""
    found = entry(config.learner.kind)
    path = request.library
    if path is not None and not found.persists:
        raise InputError(
            f"{found.label} neither loads nor saves a case library: drop {param('library')}"
        )
    if path is None:  # learn across this run's trials, keep nothing
        return make_learner(config), 0
    if path.exists() and path.is_dir():
        raise InputError(f"{param('library')} {path}: is a directory, expected a .npz file")
    if path.exists() and not request.fresh:
        learner = make_learner(config, found.load_state(path, config))
        return learner, learner.experience
    if path.suffix != ".npz":
        raise InputError(f"{param('library')} {path}: a case library file must end in .npz")
    return make_learner(config), 0


@dataclass
class PreparedRun:
    """A validated run, ready to execute, holding its locks (see :func:`prepare_run`).

    Release them with :meth:`close` (or use it as a context manager); :func:`execute_run`
    also releases them when it ends.
    """

    request: RunRequest
    world: World
    config: SinsConfig
    learner: Learner
    experience: int
    previous_rows: list[dict[str, Any]] = field(default_factory=list)
    """Rows of an existing ``trials.csv`` this run continues."""
    repairs: list[str] = field(default_factory=list)
    """What was repaired on the way, one description each (stale temp files removed,
    ``trials.csv`` made to agree with the library)."""
    locks: contextlib.ExitStack = field(default_factory=contextlib.ExitStack)
    trials: int = 1
    """Trials to run now: ``request.trials`` less those an interrupted run of the same
    command already did (:attr:`done_before`)."""
    done_before: int = 0
    """Trials of this run done before an interruption (rows already in ``trials.csv``)."""
    start_experience: int = 0
    """The experience ``request.trials`` counts from (the plan's, :class:`RunPlan`)."""
    command: dict[str, Any] = field(default_factory=dict)
    """What makes a rerun the same command (:func:`run_command`)."""
    finished_before: bool = False
    """The same command finished already (``OUT/run.json``): nothing is left to run, and
    :attr:`previous_rows` ends with its rows (:attr:`trials` 0)."""

    @property
    def mode(self) -> str:
        """The learner's kind (``trials.csv``'s ``mode``)."""
        return self.config.learner.kind

    @property
    def learns(self) -> bool:
        """Whether the learner carries anything from trial to trial."""
        return entry(self.config.learner.kind).learns

    @property
    def persists(self) -> bool:
        """Whether the learner can be saved and continued (``--library``)."""
        return entry(self.config.learner.kind).persists

    def trials_done(self) -> int:
        """Trials of this run in ``OUT/trials.csv`` now (after an interruption: what the
        same command continues from; ``0`` if the file cannot be read)."""
        try:
            rows = len(read_trials(self.request.out / "trials.csv"))
        except InputError:
            return 0
        return max(0, rows - (len(self.previous_rows) - self.done_before))

    def close(self) -> None:
        """Release the locks (the run is over, or will not run)."""
        self.locks.close()

    def __enter__(self) -> PreparedRun:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _other_world_dead_ends(
    learner: Learner, config: SinsConfig, world: World, library_path: Path | None
) -> list[str]:
    """A note when the library holds the dead ends of another world (or another memory
    grid): this run keeps this world's instead, and its first save replaces them."""
    from sins.agent.trials import dead_end_place, keeps_dead_ends

    library = getattr(learner, "library", None)
    if library is None or library_path is None or not library.dead_ends_place:
        return []
    held, n = library.dead_ends_place, library.dead_ends.cells.shape[0]
    if held == dead_end_place(world, config.navigator.avoid_past):
        return []
    if not keeps_dead_ends(config) or getattr(config.learner, "memory", "learn") == "reset":
        return []  # this run keeps none: the library's stay as they are
    return [
        f"{library_path}: holds the dead ends of another world or memory grid ({n} cells); "
        "this run keeps this world's instead, and its first save replaces them"
    ]


def _inside(path: Path, folder: Path) -> bool:
    """Whether ``path`` is written inside ``folder`` (links resolved)."""
    return write_target(path).is_relative_to(write_target(folder))


def prepare_run(
    request: RunRequest, on_wait: Callable[[str], None] | None = None
) -> PreparedRun:
    """Validate every input (world, config, overrides, output paths, library) up front, so
    bad input fails before anything is written; then lock the library and
    ``OUT/trials.csv`` and repair what an earlier run's crash left there.

    Locks: the library's first (then it is loaded), then ``trials.csv``'s, then those of
    ``trace`` and ``animate`` when they are outside ``out``; each is held until the
    returned run is closed. If another run holds one, raise
    :class:`~sins.errors.LockBusy`, or with ``request.wait`` call ``on_wait`` with the
    reason and wait for it. Repairs under the locks: temp files of interrupted writes are
    removed and ``trials.csv`` is made to agree with the library; each is a line in
    :attr:`PreparedRun.repairs`.
    """
    world: World = load_world(request.world_file)
    config = resolve_config(request)
    check_goal_tolerance(world, config.trial.goal_tolerance)
    _check_out_dir(request.out)
    animate, library, trace = param("animate"), param("library"), param("trace")
    if request.animate is not None:
        if request.animate.suffix.lower() != ".gif":
            raise InputError(
                f"{animate} {request.animate}: the animation is written as a .gif file"
            )
        if request.animate.is_dir():
            raise InputError(f"{animate} {request.animate}: is a directory")
    if request.library is not None and request.library.exists() and request.library.is_dir():
        raise InputError(f"{library} {request.library}: is a directory, expected a .npz file")
    found = entry(config.learner.kind)
    if request.library is not None and not found.persists:
        raise InputError(
            f"{found.label} neither loads nor saves a case library: drop {library}"
        )
    if request.trace is not None and config.learner.kind != "sins":
        raise InputError(
            f"{trace} records SINS' learning cycles; the {found.kind} learner has none"
        )
    if request.trace is not None:
        if request.trace.suffix.lower() != ".csv":
            raise InputError(f"{trace} {request.trace}: the trace is written as a .csv file")
        if request.trace.is_dir():
            raise InputError(f"{trace} {request.trace}: is a directory")
    for label, path in (
        (animate, request.animate),
        (library, request.library),
        (trace, request.trace),
    ):
        if path is not None:
            check_writable_directory(path.parent, label)
    # The body checks that the robot fits at the start; build one now to fail early.
    from sins.sim.generate import check_passable
    from sins.sim.simbody import SimBody

    SimBody(world, config.robot, np.random.default_rng(0))
    check_passable(world, config.robot.radius, config.trial.goal_tolerance)
    locks = contextlib.ExitStack()
    try:
        repairs: list[str] = []
        library_path = request.library
        # Locking creates the directories; a run that ends with them empty removes them.
        created = missing_directories(request.out)
        for extra in (library_path, request.trace, request.animate):
            if extra is not None:
                created += missing_directories(extra.parent)
        locks.callback(remove_empty_directories, created)
        if library_path is not None:  # lock, clean, then load
            busy = f"{library_path}: another run is using this case library"
            locks.enter_context(
                file_lock(lock_file_for(library_path), busy, wait=request.wait, on_wait=on_wait)
            )
            repairs += remove_temps([library_path])
        learner, experience = make_run_learner(request, config)
        repairs += _other_world_dead_ends(learner, config, world, library_path)
        busy = f"{request.out}: another run is writing its results there"
        locks.enter_context(
            file_lock(
                lock_file_for(request.out / "trials.csv"),
                busy,
                wait=request.wait,
                on_wait=on_wait,
            )
        )
        for path, what in ((request.trace, "trace"), (request.animate, "animation")):
            if path is not None and not _inside(path, request.out):  # else: the --out lock
                busy = f"{path}: another run is writing this {what}"
                lock = file_lock(lock_file_for(path), busy, wait=request.wait, on_wait=on_wait)
                locks.enter_context(lock)
        repairs += remove_temps([request.out, request.trace, request.animate])
        same = _same_command_plan(request, config)
        finished = _finished_rows(request, same, experience, found.learns)
        if finished is not None:  # asked and done: nothing to run, nothing to replace
            return PreparedRun(
                request, world, config, learner, experience, finished, repairs, locks,
                trials=0, done_before=request.trials, command=run_command(request, config),
                finished_before=True,
            )
        unfinished = same if same is not None and not same.finished else None
        learns = found.learns
        previous, fixed = _check_previous_results(
            request, experience, same, learns, found.persists
        )
        repairs += fixed
        now = experience if learns else len(previous)
        start, done = _trials_left(request, now, unfinished)
    except BaseException:
        locks.close()
        raise
    return PreparedRun(
        request,
        world,
        config,
        learner,
        experience,
        previous,
        repairs,
        locks,
        trials=request.trials - done,
        done_before=done,
        start_experience=start,
        command=run_command(request, config),
    )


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
    learner, experience, mode = prepared.learner, prepared.experience, prepared.mode
    csv_path = request.out / "trials.csv"
    summary = RunSummary(trials_csv=csv_path, config_file=request.out / CONFIG_FILE)
    if prepared.finished_before:
        summary.rows = [TrialRow.from_csv(r) for r in prepared.previous_rows[-request.trials :]]
        summary.rows_in_file = len(prepared.previous_rows)
        summary.finished_before = True
        summary.early_late = _early_late(summary.rows)
        return summary
    atomic_write_text(request.out / CONFIG_FILE, config_yaml(config))
    stale_plot = request.out / "paths.png"
    if not request.plot and stale_plot.exists():
        stale_plot.unlink()  # a plot of earlier trials must not sit beside new results
    paths: list[np.ndarray] = []
    recorder = None
    observers: dict[int, StepObserver] = {}
    if request.animate is not None:
        from sins.viz.animation import TraceRecorder

        recorder = TraceRecorder()
        observers[prepared.trials] = recorder
    cycles = None
    if request.trace is not None:
        from sins.cbr.trace import TraceRecorder as CycleRecorder
        from sins.cbr.trace import trace_csv

        cycles = CycleRecorder()
        learner.on_cycle = cycles  # type: ignore[attr-defined]
    plan = RunPlan(prepared.start_experience, request.trials, prepared.command)
    write_plan(request.out, plan)  # before the first trial: the promise a rerun finishes
    first = experience if prepared.learns else prepared.done_before
    for record in iter_trials(
        world,
        config,
        learner,
        trials=prepared.trials,
        seed=request.seed,
        experience_start=first,
        observers=observers,
    ):
        row = record.row(config, world, mode)
        # numbered as rows of OUT/trials.csv, across interruptions and continuations
        row["trial"] = len(prepared.previous_rows) + len(summary.rows) + 1
        summary.rows.append(row)
        paths.append(record.result.path)
        if cycles is not None and request.trace is not None:
            atomic_write_text(request.trace, trace_csv(cycles.rows))
        rows = [*prepared.previous_rows, *summary.rows]
        if request.library is not None:
            # the library first: its experience is what the next run trusts
            save = functools.partial(learner.save, request.library)  # type: ignore[attr-defined]
            commit_trial(csv_path, rows, save)
        else:
            write_trials_csv(csv_path, rows)
        if on_trial is not None:
            on_trial(row)
    write_plan(request.out, dataclasses.replace(plan, finished=True))
    summary.done_before = prepared.done_before
    summary.rows_in_file = len(prepared.previous_rows) + len(summary.rows)
    before = prepared.previous_rows[len(prepared.previous_rows) - prepared.done_before :]
    summary.early_late = _early_late([*before, *summary.rows])
    if request.library is not None:
        summary.library = request.library
        summary.library_experience = learner.experience
        library = getattr(learner, "library", None)
        summary.library_cases = None if library is None else library.n_cases
    if cycles is not None:
        summary.trace = request.trace
        summary.trace_cycles = len(cycles.rows)
    if request.plot:
        from sins.viz.plots import plot_paths

        png = request.out / "paths.png"
        labels = [f"trial {r['experience']} ({r['time']:.0f} s)" for r in summary.rows]
        plot_paths(
            world,
            paths,
            labels,
            png,
            times=[r["time"] for r in summary.rows],
            title=f"{world.name}: {mode}, {len(paths)} trial{'s' if len(paths) != 1 else ''}",
        )
        summary.plot = png
    if request.animate is not None and recorder is not None:
        from sins.viz.animation import render_gif

        render_gif(world, recorder, request.animate, config.robot.radius, progress=on_frame)
        summary.animation = request.animate
        summary.animated_experience = int(summary.rows[-1]["experience"])
    return summary


def _early_late(rows: list[dict[str, Any]]) -> EarlyLate | None:
    """:func:`~sins.agent.trials.early_late` of a command's rows, by their ``trial``
    number (the table's first column)."""
    return early_late([(int(r["trial"]), float(r["time"])) for r in rows])
