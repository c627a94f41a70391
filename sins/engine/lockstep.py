"""Learners in lockstep: the trial loop of :class:`sins.trial.TrialRun` for many robots.

Per step, for every robot of a world at once: count virtual collisions, let each tuner
see its percept (a SINS tuner runs its CBR cycle at the end of a control interval and
hands back new gains), age the noise directions, run the motor schemas, act (one pymunk
step for the whole fleet), sense (one ray cast for the whole fleet) and book where each
robot arrived. Each learner's trials run in order, each with the random streams
:func:`sins.trials.iter_trials` gives it, so its rows are the same as when it runs alone.
"""

from __future__ import annotations

import hashlib
import time as wallclock
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sins.body import Percept
from sins.config import NavigatorConfig, RobotConfig, SinsConfig
from sins.navigator import SchemaOutput, advance_noise, away_vectors, schemas
from sins.params import SchemaParams
from sins.sim.fleet import Fleet
from sins.sim.world import World
from sins.trial import (
    StaticTuner,
    StepObserver,
    TrialResult,
    Tuner,
    arrive_kernel,
    path_capacity,
)
from sins.trials import TrialRecord, library_profile, trial_rng

MAX_BATCH = 4096
"""Most learners one lockstep run takes (each holds a robot, a path buffer and a tuner)."""


@dataclass(frozen=True)
class Learner:
    """One learner: ``tuner`` carried through ``trials`` trials in ``world`` under
    ``config``, seeded ``seed``, after ``experience_start`` trials of experience (a
    library loaded from disk) — the arguments of :func:`sins.trials.iter_trials`.
    ``observers`` maps a trial number (1-based) to a step observer."""

    world: World
    config: SinsConfig
    tuner: Tuner
    trials: int
    seed: int
    experience_start: int = 0
    observers: Mapping[int, StepObserver] | None = None


class _LaneBody:
    """One lane of a fleet as a :class:`sins.body.Body`: what a tuner's ``begin_trial``
    reads (its clock, speed limit, step and a percept)."""

    def __init__(self, group: _Group, lane: int) -> None:
        self._group = group
        self._lane = lane

    @property
    def dt(self) -> float:
        return self._group.robot.dt

    @property
    def radius(self) -> float:
        return self._group.robot.radius

    @property
    def v_max(self) -> float:
        return self._group.robot.v_max

    def sense(self) -> Percept:
        g, i = self._group, self._lane
        return g.percept(i, g.fleet.ranges_of(i))

    def act(self, velocity: NDArray[np.float64]) -> None:
        raise RuntimeError("a lane is driven by the engine, not by its tuner")

    def clock(self) -> float:
        return float(self._group.fleet.steps[self._lane]) * self._group.robot.dt

    def stop(self) -> None:
        self._group.fleet.stop(self._lane)


class _Group:
    """The learners of one world, robot and navigator: one fleet, lanes of arrays."""

    def __init__(
        self,
        world: World,
        robot: RobotConfig,
        navigator: NavigatorConfig,
        learners: list[tuple[int, Learner]],
    ) -> None:
        self.world, self.robot, self.navigator = world, robot, navigator
        self.index = [i for i, _ in learners]
        self.learners = [learner for _, learner in learners]
        b = len(learners)
        self.fleet = Fleet(world, robot, b)
        self.away = away_vectors(self.fleet.bearings)
        self.v_max = np.full(b, robot.v_max)
        self.goal = np.tile(np.asarray(world.goal, dtype=np.float64), (b, 1))
        limits = [lr.config.trial.time_limit for lr in self.learners]
        self.time_limit = np.array(limits, dtype=np.float64)
        self.tolerance = np.array([lr.config.trial.goal_tolerance for lr in self.learners])
        self.margin = np.array([lr.config.navigator.safety_margin for lr in self.learners])
        self.path = np.zeros((b, path_capacity(max(limits), robot.dt), 2))
        self.rows = np.zeros(b, dtype=np.int64)
        self.path_length = np.zeros(b)
        self.reached = np.zeros(b, dtype=np.bool_)
        self.done = np.zeros(b, dtype=np.bool_)
        self.live = np.zeros(b, dtype=np.bool_)
        self.virtual = np.zeros(b, dtype=np.int64)
        self.inside = np.zeros(b, dtype=np.bool_)
        self.gains = np.zeros((b, 3))
        self.persistence = np.zeros(b)
        self.noise_age = np.zeros(b, dtype=np.int64)
        self.noise_dir = np.zeros((b, 2))
        self.nav_rngs: list[np.random.Generator] = [np.random.default_rng(0)] * b
        self.trial = np.zeros(b, dtype=np.int64)
        """Trials begun per lane (the current one's number, 1-based)."""
        self.steps = np.zeros(b, dtype=np.int64)
        self.started = np.zeros(b)
        self.static = [isinstance(lr.tuner, StaticTuner) for lr in self.learners]
        self.ranges = np.zeros((b, robot.sonar.count))
        self.out = np.zeros((b, 8))
        self.observer: list[StepObserver | None] = [None] * b
        for lane in range(b):
            if self.learners[lane].trials > 0:
                self._begin(lane)
            else:
                self.done[lane] = True

    @property
    def active(self) -> bool:
        return bool(self.live.any())

    def percept(self, lane: int, ranges: NDArray[np.float64]) -> Percept:
        fleet = self.fleet
        return Percept(
            time=float(fleet.steps[lane]) * self.robot.dt,
            pose=fleet.odometry[lane].copy(),
            ranges=ranges,
            bearings=fleet.bearings,
            max_range=self.robot.sonar.max_range,
            contacts=int(fleet.contacts[lane]),
        )

    def _set_params(self, lane: int, params: SchemaParams) -> None:
        g = self.gains[lane]
        g[0], g[1], g[2] = params.obstacle_gain, params.goal_gain, params.noise_gain
        self.persistence[lane] = params.noise_persistence

    def _begin(self, lane: int) -> None:
        """The lane's next trial: the streams and order of ``iter_trials`` and
        ``TrialRun.begin``."""
        learner = self.learners[lane]
        self.trial[lane] += 1
        k = int(self.trial[lane])
        experience = learner.experience_start + k
        body_rng, agent_rng = trial_rng(learner.seed, experience).spawn(2)
        self.fleet.place(lane, body_rng)
        nav_rng, tuner_rng = agent_rng.spawn(2)
        self.nav_rngs[lane] = nav_rng
        self.noise_age[lane] = 0
        self.started[lane] = wallclock.perf_counter()
        learner.tuner.begin_trial(self.goal[lane].copy(), _LaneBody(self, lane), tuner_rng)
        if self.static[lane]:
            params = learner.tuner.observe(self.percept(lane, self.ranges[lane]))
            self._set_params(lane, params)
        self.observer[lane] = (learner.observers or {}).get(k)
        self.ranges[lane] = self.fleet.ranges_of(lane)
        self.rows[lane] = 0
        self.steps[lane] = 0
        self.path_length[lane] = 0.0
        self.reached[lane] = self.done[lane] = False
        self.virtual[lane] = 0
        self.inside[lane] = False
        self.live[lane] = True
        self._arrive()

    def _arrive(self) -> None:
        fleet = self.fleet
        time = fleet.steps * self.robot.dt
        arrive_kernel(
            fleet.odometry,
            time,
            self.goal,
            self.tolerance,
            self.time_limit,
            self.live & (self.rows == fleet.steps),
            self.rows,
            self.path,
            self.path_length,
            self.reached,
            self.done,
        )
        self.rows[self.live & (self.rows == fleet.steps)] += 1

    def step(self) -> Iterator[tuple[int, TrialRecord]]:
        """One step of every live lane; yields the trials that ended with it."""
        live = self.live
        ranges = self.ranges
        near = ranges.min(axis=1) <= self.margin
        self.virtual += live & near & ~self.inside
        self.inside = np.where(live, near, self.inside)
        observing = [lane for lane in np.flatnonzero(live).tolist() if not self.static[lane]]
        percepts: dict[int, Percept] = {}
        for lane in observing:
            percept = self.percept(lane, ranges[lane])
            percepts[lane] = percept
            self._set_params(lane, self.learners[lane].tuner.observe(percept))
        fleet = self.fleet
        position = np.ascontiguousarray(fleet.odometry[:, :2])
        advance_noise(self.noise_age, self.noise_dir, self.persistence, self.nav_rngs, live)
        out = schemas(
            ranges,
            self.away,
            position,
            self.goal,
            self.gains,
            self.noise_dir,
            self.v_max,
            self.navigator,
            live,
            self.out,
        )
        for lane in np.flatnonzero(live).tolist():
            observer = self.observer[lane]
            if observer is not None:
                percept = percepts.get(lane) or self.percept(lane, ranges[lane])
                o = out[lane]
                g = self.gains[lane]
                params = SchemaParams(
                    float(g[0]), float(g[1]), float(g[2]), float(self.persistence[lane])
                )
                observer(
                    percept,
                    params,
                    SchemaOutput(o[0:2].copy(), o[2:4].copy(), o[4:6].copy(), o[6:8].copy()),
                )
        fleet.act(out[:, :2])
        self.steps[live] += 1
        self.ranges = fleet.ranges()
        self._arrive()
        for lane in np.flatnonzero(live & self.done).tolist():
            yield self.index[lane], self._finish(lane)

    def _finish(self, lane: int) -> TrialRecord:
        """``TrialRun.finish`` and ``iter_trials``' record for the lane's trial, then the
        lane's next trial (or the lane goes idle)."""
        learner = self.learners[lane]
        fleet = self.fleet
        fleet.stop(lane)
        reached = bool(self.reached[lane])
        learner.tuner.end_trial(reached)
        limit = float(self.time_limit[lane])
        now = float(fleet.steps[lane]) * self.robot.dt
        rows = int(self.rows[lane])
        result = TrialResult(
            time=min(now, limit) if reached else limit,
            reached=reached,
            collisions=int(fleet.contacts[lane]),
            virtual_collisions=int(self.virtual[lane]),
            path_length=float(self.path_length[lane]),
            steps=int(self.steps[lane]),
            path=self.path[lane, :rows].copy(),
        )
        n_cases, mean_len = library_profile(learner.tuner)
        k = int(self.trial[lane])
        record = TrialRecord(
            trial=k,
            experience=learner.experience_start + k,
            seed=learner.seed,
            result=result,
            n_cases=n_cases,
            mean_case_length=mean_len,
            wall_time=wallclock.perf_counter() - float(self.started[lane]),
        )
        self.live[lane] = False
        if k < learner.trials:
            self._begin(lane)
        else:
            fleet.clear(lane)
        return record


def _group_key(learner: Learner) -> tuple[str, str, str]:
    """Learners with equal keys share a fleet: the same world (by content: copies made
    by pickling a batch of tasks still share), robot and navigator."""
    w, cfg = learner.world, learner.config
    digest = hashlib.sha256()
    for part in (w.circles, w.segments(), w.start, w.goal, np.array([w.width, w.height])):
        digest.update(np.ascontiguousarray(part, dtype=np.float64).tobytes())
    return digest.hexdigest(), cfg.robot.model_dump_json(), cfg.navigator.model_dump_json()


def iter_lockstep(learners: Sequence[Learner]) -> Iterator[tuple[int, TrialRecord]]:
    """Run every learner's trials at once, yielding ``(index, record)`` as each trial
    ends: ``index`` into ``learners``, ``record`` exactly what
    :func:`sins.trials.iter_trials` yields for that learner alone (``wall_time`` aside:
    the real time the trial took among the others). A learner's records come in trial
    order; learners of one world, robot and navigator share a fleet."""
    if not 0 <= len(learners) <= MAX_BATCH:
        raise ValueError(f"a lockstep run takes 0..{MAX_BATCH} learners, not {len(learners)}")
    for learner in learners:
        if learner.trials < 0:
            raise ValueError(f"trials must be >= 0, not {learner.trials}")
    by_key: dict[tuple[int, str, str], list[tuple[int, Learner]]] = {}
    for i, learner in enumerate(learners):
        by_key.setdefault(_group_key(learner), []).append((i, learner))
    groups = [
        _Group(members[0][1].world, members[0][1].config.robot, members[0][1].config.navigator,
               members)
        for members in by_key.values()
    ]
    while True:
        running = [g for g in groups if g.active]
        if not running:
            return
        for group in running:
            yield from group.step()


def run_lockstep(learners: Sequence[Learner]) -> list[list[TrialRecord]]:
    """:func:`iter_lockstep` to the end: each learner's records, in trial order."""
    records: list[list[TrialRecord]] = [[] for _ in learners]
    for i, record in iter_lockstep(learners):
        records[i].append(record)
    return records
