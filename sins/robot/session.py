"""Study 3 on a Create 2: trials one after another with one learning case library.

``run_robot_trials`` opens the robot (``CreateDriver``), and for each trial:

1. waits for the operator (``wait_for_operator(k)``; the CLI waits for Enter) — the robot
   is in Passive mode, so it may be lifted and carried back to the start;
2. arms it (Safe mode, stream on) and zeroes odometry: the start frame is the trial's;
3. runs one trial of the SINS agent (``sins.agent.run_trial``) towards the goal;
4. stops it and returns to Passive, saves the library (atomically), appends the trial's
   row to ``OUT/trials.csv`` (the simulation's columns, so ``sins analyze`` works on it)
   and draws ``OUT/paths/trial_NNN.png`` and ``OUT/paths.png`` from odometry.

If a trial fails — serial link lost, a drop out of Safe mode, Ctrl-C, SIGTERM — the
robot is stopped, the library is saved as of the last completed control interval (the
tuner only changes it at interval boundaries; the trial is not counted as experience),
and the error propagates. An existing ``trials.csv`` is appended to when the library is
continued; a new learner refuses to mix its rows into one unless ``fresh``.

Before a byte goes to the robot: the request and the output paths are checked, the
library and ``OUT/trials.csv`` are locked for the whole run and what an earlier run's
crash left there is repaired, exactly as for ``sins run`` (:mod:`sins.resume`: the library
is saved before ``trials.csv``, and its experience is the source of truth). The port
itself is opened exclusively (:func:`sins.robot.driver.open_serial`).
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import time as wallclock
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.agent import TrialResult, run_trial
from sins.cbr.library import CaseLibrary, LibraryShape, load_library, save_library
from sins.cbr.tuner import SinsTuner
from sins.config import SinsConfig
from sins.errors import InputError
from sins.experiment import trial_rng, write_trials_csv
from sins.fileio import (
    check_writable_directory,
    file_lock,
    lock_file_for,
    missing_directories,
    remove_empty_directories,
)
from sins.navigator import Navigator
from sins.resume import commit_trial, continue_results, discard_pending, remove_temps
from sins.robot.body import CreateBody
from sins.robot.calibration import Calibration
from sins.robot.clock import Clock, WallClock
from sins.robot.driver import CreateDriver
from sins.robot.plots import plot_study, plot_trial_path

logger = logging.getLogger(__name__)

WORLD_NAME = "create2"
"""The ``world`` column of robot trials."""


@dataclass(frozen=True)
class RobotTrialsRequest:
    """What to run.

    Attributes:
        port: serial device or pyserial URL of the robot (or the emulator's pty).
        goal: ``(x, y)`` metres in the robot's start frame (+x ahead, +y left).
        trials: how many trials.
        library: case library file: continued if it exists (unless ``fresh``), saved after
            every trial; ``None`` learns in memory only.
        fresh: start the library from empty and replace ``OUT/trials.csv``.
        out: output directory.
        seed: root random seed (trial streams are spawned from it and the experience).
        full: arm in Full mode instead of Safe.
        speedup: robot seconds per wall second (1 for a real robot; the emulator's factor).
    """

    port: str
    goal: tuple[float, float]
    trials: int = 20
    library: Path | None = None
    fresh: bool = False
    out: Path = Path("out/robot")
    seed: int = 0
    full: bool = False
    speedup: float = 1.0


@dataclass
class RobotRunSummary:
    """What a run produced."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    trials_csv: Path | None = None
    library: Path | None = None
    plots: list[Path] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)


OperatorPrompt = Callable[[int], None]
"""Called before trial ``k`` (1-based) starts; returns when the robot is on the start."""

DriverFactory = Callable[[str, bool], CreateDriver]


def _default_driver(port: str, full: bool) -> CreateDriver:
    return CreateDriver(port, full=full)


def _no_wait(k: int) -> None:
    return None


def _open_library(
    request: RobotTrialsRequest, config: SinsConfig
) -> tuple[CaseLibrary | None, bool]:
    """The library to continue (and True), or None for a new one (and False)."""
    path = request.library
    if path is None or request.fresh or not path.exists():
        return None, False
    shape = LibraryShape.from_config(config.cbr, config.ranges)
    return load_library(path, shape, config.cbr.reward_prior), True


def _row(
    k: int,
    experience: int,
    request: RobotTrialsRequest,
    config: SinsConfig,
    result: TrialResult,
    library: CaseLibrary,
    wall_time: float,
) -> dict[str, Any]:
    return {
        "trial": k,
        "experience": experience,
        "seed": request.seed,
        "time": round(result.time, 6),
        "reached": result.reached,
        "collisions": result.collisions,
        "virtual_collisions": result.virtual_collisions,
        "path_length": round(result.path_length, 6),
        "steps": result.steps,
        "n_cases": int(library.n_cases),
        "mean_case_length": round(float(library.mean_length), 6),
        "mode": "learning",
        "max_cases": config.cbr.max_cases,
        "max_case_size": config.cbr.max_case_size,
        "representation": config.cbr.representation,
        "adaptation": config.cbr.adaptation,
        "reward": config.cbr.reward,
        "world": WORLD_NAME,
        "clutter": "",
        "wall_time": round(wall_time, 4),
    }


def _check_request(request: RobotTrialsRequest) -> None:
    """Every number finite and in range, every output path usable: before the port opens."""
    gx, gy = request.goal
    if not (math.isfinite(gx) and math.isfinite(gy)) or math.hypot(gx, gy) == 0.0:
        raise InputError(f"goal must be finite and not the start (0,0), got {request.goal}")
    if request.trials < 1:
        raise InputError(f"trials must be at least 1, got {request.trials}")
    if request.seed < 0:
        raise InputError(f"seed must be >= 0, got {request.seed}")
    if not (math.isfinite(request.speedup) and request.speedup > 0):
        raise InputError(f"speedup must be positive and finite, got {request.speedup}")
    out = request.out
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    check_writable_directory(out, "--out")
    if request.library is not None:
        if request.library.is_dir():
            raise InputError(f"--library {request.library}: is a directory, expected a .npz file")
        check_writable_directory(request.library.parent, "--library")


@contextlib.contextmanager
def _locked(request: RobotTrialsRequest, notices: list[str]) -> Iterator[None]:
    """Hold the library's lock, then ``OUT/trials.csv``'s, for the run (refusing with
    :class:`~sins.errors.LockBusy` if another run holds one); clean stale temp files."""
    with contextlib.ExitStack() as locks:
        # Locking creates the directories; a run that ends with them empty removes them.
        created = missing_directories(request.out)
        if request.library is not None:
            created += missing_directories(request.library.parent)
        locks.callback(remove_empty_directories, created)
        if request.library is not None:
            busy = f"{request.library}: another run is using this case library"
            locks.enter_context(file_lock(lock_file_for(request.library), busy))
        busy = f"{request.out}: another run is writing its results there"
        locks.enter_context(file_lock(lock_file_for(request.out / "trials.csv"), busy))
        notices += remove_temps([request.library, request.out, request.out / "paths"])
        yield


def _save_quietly(library: CaseLibrary, path: Path | None) -> None:
    if path is None:
        return
    try:
        save_library(library, path)
        logger.info("library saved to %s after a failed trial", path)
    except Exception:
        logger.exception("could not save the library to %s", path)


def run_robot_trials(
    request: RobotTrialsRequest,
    config: SinsConfig,
    calibration: Calibration,
    *,
    wait_for_operator: OperatorPrompt = _no_wait,
    on_trial: Callable[[dict[str, Any]], None] | None = None,
    clock: Clock | None = None,
    driver_factory: DriverFactory = _default_driver,
    on_notice: Callable[[str], None] | None = None,
) -> RobotRunSummary:
    """Run ``request.trials`` learning trials on the robot; see the module docstring.

    Args:
        request: port, goal, trials, library, output, seed, mode.
        config: the SINS configuration (see :func:`sins.robot.config.robot_config`).
        calibration: the robot's calibration.
        wait_for_operator: called before each trial.
        on_trial: called with each trial's ``trials.csv`` row.
        clock: robot time (default wall time × ``request.speedup``).
        driver_factory: opens the driver from ``(port, full)`` (tests may wrap it).
        on_notice: called with a line for each repair of what a crash left, before the
            robot is opened (default: logged as a warning).

    Raises:
        InputError: a bad request or output path, an incompatible library, a foreign
            ``trials.csv``, a library or output another run holds (``LockBusy``), a
            port in use — all before anything is sent to the robot.
        RunFailure: the robot failed mid-run (see the module docstring).
    """
    _check_request(request)
    notices: list[str] = []
    with _locked(request, notices):
        loaded, _ = _open_library(request, config)
        rows, repairs = _previous_rows(request, loaded)
        for line in [*notices, *repairs]:
            (on_notice or logger.warning)(line)
        return _run_trials(
            request,
            config,
            calibration,
            loaded,
            rows,
            wait_for_operator=wait_for_operator,
            on_trial=on_trial,
            clock=clock,
            driver_factory=driver_factory,
        )


def _previous_rows(
    request: RobotTrialsRequest, loaded: CaseLibrary | None
) -> tuple[list[dict[str, Any]], list[str]]:
    """The rows a continued library's ``trials.csv`` holds (repaired), or ``[]``."""
    csv_path = request.out / "trials.csv"
    if loaded is not None:
        return continue_results(csv_path, loaded.experience)
    discard_pending(csv_path)
    if csv_path.exists() and not request.fresh:
        raise InputError(
            f"{csv_path} already holds trials of another learner; "
            "pass --fresh to replace it, continue its --library, or choose another --out"
        )
    return [], []


def _run_trials(
    request: RobotTrialsRequest,
    config: SinsConfig,
    calibration: Calibration,
    loaded: CaseLibrary | None,
    rows: list[dict[str, Any]],
    *,
    wait_for_operator: OperatorPrompt,
    on_trial: Callable[[dict[str, Any]], None] | None,
    clock: Clock | None,
    driver_factory: DriverFactory,
) -> RobotRunSummary:
    out = request.out
    csv_path = out / "trials.csv"
    tuner = SinsTuner(config, loaded)
    library = tuner.library
    experience_start = library.experience
    goal = np.array(request.goal, dtype=np.float64)
    tolerance = config.trial.goal_tolerance
    summary = RobotRunSummary(trials_csv=csv_path, library=request.library)
    paths: dict[int, NDArray[np.float64]] = {}
    body_clock = clock if clock is not None else WallClock(request.speedup)

    with driver_factory(request.port, request.full) as driver:
        body = CreateBody(
            driver,
            calibration,
            dt=config.robot.dt,
            max_speed=config.robot.v_max,
            max_accel=config.robot.max_accel,
            clock=body_clock,
        )
        for k in range(1, request.trials + 1):
            experience = experience_start + k
            wait_for_operator(k)
            body.begin_trial()
            _, agent_rng = trial_rng(request.seed, experience).spawn(2)
            navigator = Navigator(config.navigator, body.v_max, agent_rng)
            t0 = wallclock.perf_counter()
            try:
                result = run_trial(
                    body,
                    goal,
                    navigator,
                    tuner,
                    agent_rng,
                    time_limit=config.trial.time_limit,
                    goal_tolerance=tolerance,
                    safety_margin=config.navigator.safety_margin,
                )
            except BaseException:
                _save_quietly(library, request.library)
                raise
            body.end_trial()
            row = _row(
                k, experience, request, config, result, library, wallclock.perf_counter() - t0
            )
            rows.append(row)
            if request.library is not None:  # the library first: the next run trusts it
                save = functools.partial(save_library, library, request.library)
                commit_trial(csv_path, rows, save)
            else:
                write_trials_csv(csv_path, rows)
            paths[experience] = result.path
            trial_png = out / "paths" / f"trial_{experience:03d}.png"
            status = "reached" if result.reached else "not reached"
            plot_trial_path(
                result.path,
                goal,
                tolerance,
                trial_png,
                f"trial {experience}: {result.time:.1f} s, {status}, "
                f"{result.virtual_collisions} virtual collisions",
            )
            plot_study(
                paths,
                [int(r["experience"]) for r in rows],
                [float(r["time"]) for r in rows],
                [int(r["virtual_collisions"]) for r in rows],
                goal,
                tolerance,
                out / "paths.png",
            )
            summary.plots.append(trial_png)
            summary.rows.append(row)
            if on_trial is not None:
                on_trial(row)
    summary.plots.append(out / "paths.png")
    stats = driver.stats
    summary.messages.append(
        f"{len(summary.rows)} trial(s) written to {csv_path}; paths in {out / 'paths'}"
    )
    if request.library is not None:
        summary.messages.append(
            f"library {request.library}: {library.n_cases} cases, experience {library.experience}"
        )
    summary.messages.append(
        f"serial link: {stats.frames} frames, {stats.bad_frames} bad, "
        f"{stats.watchdog_stops} watchdog stop(s)"
    )
    return summary
