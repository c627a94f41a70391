"""Trials of one learner: the unit of every experiment (paper 5.2).

A *learner* is one tuner (a case library, or fixed gains) carried through trials
1, 2, … in one world. Each trial gets its own random stream, spawned from the run's
seed and the trial's experience level, so a learner's trials are reproducible and
independent of how many learners run beside it.
"""

from __future__ import annotations

import csv
import io
import time as wallclock
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sins.agent import StaticTuner, StepObserver, TrialResult, Tuner, run_trial
from sins.config import SinsConfig
from sins.fileio import atomic_write_text
from sins.navigator import Navigator
from sins.sim.body import SimBody
from sins.sim.world import World

TRIAL_COLUMNS: tuple[str, ...] = (
    "trial",
    "experience",
    "seed",
    "time",
    "reached",
    "collisions",
    "virtual_collisions",
    "path_length",
    "steps",
    "n_cases",
    "mean_case_length",
    "mode",
    "max_cases",
    "max_case_size",
    "representation",
    "adaptation",
    "reward",
    "world",
    "clutter",
    "wall_time",
)
"""Columns of ``trials.csv``, in order. ``wall_time`` is the only non-deterministic one."""


def trial_rng(seed: int, experience: int) -> np.random.Generator:
    """The random stream of the trial at ``experience`` (1-based) of a run seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(experience,)))


@dataclass
class TrialRecord:
    """A finished trial with what shaped it, ready to become a ``trials.csv`` row."""

    trial: int
    experience: int
    seed: int
    result: TrialResult
    n_cases: int
    mean_case_length: float
    wall_time: float

    def row(self, config: SinsConfig, world: World, mode: str) -> dict[str, Any]:
        r = self.result
        return {
            "trial": self.trial,
            "experience": self.experience,
            "seed": self.seed,
            "time": round(r.time, 6),
            "reached": r.reached,
            "collisions": r.collisions,
            "virtual_collisions": r.virtual_collisions,
            "path_length": round(r.path_length, 6),
            "steps": r.steps,
            "n_cases": self.n_cases,
            "mean_case_length": round(self.mean_case_length, 6),
            "mode": mode,
            "max_cases": config.cbr.max_cases,
            "max_case_size": config.cbr.max_case_size,
            "representation": config.cbr.representation,
            "adaptation": config.cbr.adaptation,
            "reward": config.cbr.reward,
            "world": world.name,
            "clutter": "" if world.clutter is None else world.clutter,
            "wall_time": round(self.wall_time, 4),
        }


def library_profile(tuner: Tuner) -> tuple[int, float]:
    """Number of cases and mean case length of a tuner's library (0, 0 for fixed gains)."""
    library = getattr(tuner, "library", None)
    if library is None:
        return 0, 0.0
    return int(library.n_cases), float(library.mean_length)


def run_one_trial(
    world: World,
    config: SinsConfig,
    tuner: Tuner,
    rng: np.random.Generator,
    observer: StepObserver | None = None,
) -> TrialResult:
    """One trial in simulation: a fresh body at the start, the tuner carried over."""
    body_rng, agent_rng = rng.spawn(2)
    body = SimBody(world, config.robot, body_rng)
    navigator = Navigator(config.navigator, body.v_max, agent_rng)
    return run_trial(
        body,
        np.asarray(world.goal),
        navigator,
        tuner,
        agent_rng,
        time_limit=config.trial.time_limit,
        goal_tolerance=config.trial.goal_tolerance,
        safety_margin=config.navigator.safety_margin,
        observer=observer,
    )


def iter_trials(
    world: World,
    config: SinsConfig,
    tuner: Tuner,
    *,
    trials: int,
    seed: int,
    experience_start: int = 0,
    observers: dict[int, StepObserver] | None = None,
) -> Iterator[TrialRecord]:
    """Run ``trials`` trials in order, yielding each as it finishes.

    ``experience_start`` is how many trials of experience the tuner already holds (a
    library loaded from disk); the first trial here has experience
    ``experience_start + 1``. ``observers`` maps a trial number (1-based, this run) to a
    step observer (e.g. a trace recorder for an animation).
    """
    for k in range(1, trials + 1):
        experience = experience_start + k
        t0 = wallclock.perf_counter()
        observer = (observers or {}).get(k)
        result = run_one_trial(world, config, tuner, trial_rng(seed, experience), observer)
        n_cases, mean_len = library_profile(tuner)
        yield TrialRecord(
            trial=k,
            experience=experience,
            seed=seed,
            result=result,
            n_cases=n_cases,
            mean_case_length=mean_len,
            wall_time=wallclock.perf_counter() - t0,
        )


def static_tuner(config: SinsConfig) -> StaticTuner:
    """The non-learning navigator with the configured fixed gains."""
    return StaticTuner(config.params.to_params())


def rows_to_csv(rows: Sequence[dict[str, Any]], columns: Sequence[str] = TRIAL_COLUMNS) -> str:
    """Rows as CSV text with a header (booleans as ``True``/``False``)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    return buf.getvalue()


def write_trials_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write ``trials.csv`` atomically."""
    atomic_write_text(path, rows_to_csv(rows))


ProgressCallback = Callable[[TrialRecord], None]
