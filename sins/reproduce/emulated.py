"""Study 3 (paper 5.8) on the emulated Create 2: the same learner, the same serial loop.

Each emulated learner is a :class:`sins.robot.emulator.Emulator` on a pseudo-terminal,
driven by :func:`sins.robot.session.run_robot_trials` — exactly what ``sins robot
emulate`` and ``sins robot --port …`` do, in one process per learner. The emulator keeps
robot time at ``SPEEDUP`` × wall time, so these runs are real-time systems: they are
repeatable in distribution, not bit for bit.

**Why the robot starts badly.** With its default gains the learner already reaches the
goal of the lab room in its first trial (about 35 s for a 6.4 m straight line at
0.2 m/s), so there is nothing to learn and the paper's question — does SINS improve a
poorly performing robot with experience? — cannot be asked. The paper's robot started
from its non-learning gains (Fig. 2: strong obstacle avoidance, weak goal attraction)
and failed its first two trials. We start the same way, at the worst corner of the gain
space for this task: obstacle gain 1.0 (the top of its range), goal gain 0 — no goal
attraction at all; the goal range is widened from [0.5, 2.0] to [0, 2.0] so that this is
a legal starting point the learner can move away from — and noise gain 1.0 with
persistence 20. Adaptation is select-best, as in the paper's robot study.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import shutil
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import pandas as pd

from sins.fileio import atomic_write_text
from sins.reproduce.plan import TIME_LIMIT, Plan, Stage
from sins.sweep.executors import stop_pool

SPEEDUP = 10.0
"""Robot seconds per wall second (the emulator keeps up with this on a busy core; at 20×
its 15 ms sensor frames start to miss the driver's watchdog when the machine is loaded)."""
MAX_SPEED = 0.2
"""m/s, the ``sins robot`` default."""
START_PARAMS = {"obstacle_gain": 1.0, "goal_gain": 0.0, "noise_gain": 1.0,
                "noise_persistence": 20.0}
GOAL_RANGE = (0.0, 2.0)
DONE = "done"


def emulated_config(base: dict[str, Any], fixed: bool = False) -> Any:
    """The plan's configuration fitted to the emulated Create 2, starting badly; with
    ``fixed``, the same start without the adaptation and learning module."""
    from sins.cbr.settings import SinsSettings
    from sins.config import SinsConfig, parse_model, resolve_preset
    from sins.learners.fixed import FixedSettings
    from sins.robot.calibration import default_calibration
    from sins.robot.configure import robot_config

    cfg = parse_model(SinsConfig, resolve_preset(dict(base), "plan"), "plan")
    learner = (
        FixedSettings()
        if fixed
        else (cfg.learner if isinstance(cfg.learner, SinsSettings) else SinsSettings()).model_copy(
            update={"adaptation": "select-best"}
        )
    )
    cfg = cfg.model_copy(update={
        "params": cfg.params.model_copy(update=START_PARAMS),
        "ranges": cfg.ranges.model_copy(update={"goal_gain": GOAL_RANGE}),
        "learner": learner,
    })
    return robot_config(default_calibration(), max_speed=MAX_SPEED, time_limit=TIME_LIMIT,
                        base=cfg)


def _learner(base: dict[str, Any], directory: str, seed: int, trials: int,
             fixed: bool = False) -> str:
    """One emulated learner, or the fixed navigator (runs in a child process)."""
    import numpy as np

    from sins.robot.calibration import default_calibration
    from sins.robot.emulator import Emulator
    from sins.robot.session import RobotTrialsRequest, run_robot_trials

    out = Path(directory)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    # This is a child process of our own: its robot log goes to the learner's directory,
    # not into the parent's progress display.
    handler = logging.FileHandler(out / "robot.log", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(logging.INFO)
    config = emulated_config(base, fixed)
    emu = Emulator(speedup=SPEEDUP, rng=np.random.default_rng(seed))
    port = emu.start()
    try:
        request = RobotTrialsRequest(port=port, goal=emu.world.goal_in_start_frame(),
                                     trials=trials, out=out, fresh=True, seed=seed,
                                     speedup=SPEEDUP)
        run_robot_trials(request, config, default_calibration())
    finally:
        emu.close()
    atomic_write_text(out / DONE, f"{trials}\n")
    return directory


def _finished(directory: Path, trials: int) -> bool:
    csv = directory / "trials.csv"
    if not (directory / DONE).exists() or not csv.exists():
        return False
    try:
        return len(pd.read_csv(csv)) == trials
    except (OSError, ValueError):
        return False


def run_emulated(plan: Plan, stage: Stage, out: Path,
                 tell: Callable[[int], None]) -> Any:
    """Run (or finish) the emulated learners of ``stage`` into ``out/learner-K``."""
    from sins.reproduce.plan import StageResult

    size = plan.size
    jobs = [(out / f"learner-{k}", 1000 + k, size.emulated_trials, False)
            for k in range(1, size.emulated_learners + 1)]
    if size.emulated_fixed:
        jobs.append((out / "fixed", 2000, size.emulated_fixed, True))
    todo = [job for job in jobs if not _finished(job[0], job[2])]
    done = sum(job[2] for job in jobs if job not in todo)
    tell(done)
    if todo:
        workers = max(1, min(len(todo), (os.cpu_count() or 1)))
        context = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
        finished = False
        try:
            futures = {pool.submit(_learner, plan.base, str(d), seed, n, fixed): n
                       for d, seed, n, fixed in todo}
            for future in as_completed(futures):
                future.result()
                done += futures[future]
                tell(done)
            finished = True
        finally:
            # Interrupted (Ctrl-C, SIGTERM) or failed: stop the emulated learners too, not
            # leave them running; the same command resumes the unfinished ones.
            stop_pool(pool, graceful=finished)
    frames = []
    for k, (d, _, _, fixed) in enumerate(jobs, start=1):
        frame = pd.read_csv(d / "trials.csv")
        frame.insert(0, "learner", 0 if fixed else k)
        frame.insert(1, "navigator", "fixed" if fixed else "sins")
        frames.append(frame)
    trials = pd.concat(frames, ignore_index=True)
    atomic_write_text(out / "trials.csv", trials.to_csv(index=False))
    return StageResult(stage, out, trials, extra={"speedup": SPEEDUP, "start": START_PARAMS,
                                                  "goal_range": GOAL_RANGE,
                                                  "ran": bool(todo)})
