"""Trials in lockstep: the loop of :class:`sins.agent.trial.TrialRun` for many robots of one world.

A :class:`Lanes` holds ``size`` lanes; a lane runs one trial at a time, each with its own
tuner, random streams, goal, time limit and observer. :meth:`Lanes.step` is one step of
every running trial at once: count virtual collisions, let each tuner see its percept,
age the noise directions, run the motor schemas, act (one pymunk step for the whole
fleet), sense (one ray cast for the whole fleet) and book where each robot arrived. It
calls the kernels ``TrialRun`` calls on a batch of one, in the same order, so a trial's
numbers are the same in a lane as alone.

Tuners that perceive only between interval ends (:class:`sins.agent.trial.IntervalTuner`,
high-level inputs) are not called every step: their perceivers become rows of the lanes'
:class:`~sins.agent.perception.PerceptionBatch`, every step of all of them is one kernel
call, and their ``end_interval`` runs when an interval ends.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds, PastMemory
from sins.agent.body import Percept
from sins.agent.navigator import NoiseDirections, SchemaOutput, away_vectors, schemas
from sins.agent.params import SchemaParams
from sins.agent.perception import PerceptionBatch
from sins.agent.trial import (
    IntervalTuner,
    StaticTuner,
    StepObserver,
    TrialResult,
    Tuner,
    arrive_kernel,
    path_capacity,
)
from sins.config import NavigatorConfig, RobotConfig
from sins.sim.fleet import Fleet
from sins.sim.world import World


@numba.njit(cache=True)
def _pre_step(
    ranges: NDArray[np.float64],
    margin: NDArray[np.float64],
    live: NDArray[np.bool_],
    inside: NDArray[np.bool_],
    virtual: NDArray[np.int64],
    batched: NDArray[np.bool_],
    observed: NDArray[np.int64],
    interval: NDArray[np.int64],
    contacts: NDArray[np.int64],
    seen_contacts: NDArray[np.int64],
    bumps: NDArray[np.int64],
    adding: NDArray[np.intp],
    due: NDArray[np.intp],
) -> tuple[int, int]:  # pragma: no cover - compiled
    """The bookkeeping of a step before the tuners act, for every live lane: a virtual
    collision each time the nearest echo enters the safety margin (``VirtualCollisions``);
    for batched lanes, the bumps since their perceiver last saw them, which of them add
    this step (``adding``: all but a trial's first) and whose interval it ends (``due``),
    and their observe count. Returns how many lanes of ``adding`` and ``due`` are set."""
    n_add = n_due = 0
    for i in range(ranges.shape[0]):
        if not live[i]:
            continue
        nearest = ranges[i, 0]
        for j in range(1, ranges.shape[1]):
            nearest = min(nearest, ranges[i, j])
        near = nearest <= margin[i]
        if near and not inside[i]:
            virtual[i] += 1
        inside[i] = near
        if not batched[i]:
            continue
        if observed[i] > 0:
            bumps[i] = contacts[i] - seen_contacts[i]
            seen_contacts[i] = contacts[i]
            adding[n_add] = i
            n_add += 1
            if observed[i] % interval[i] == 0:
                due[n_due] = i
                n_due += 1
        observed[i] += 1
    return n_add, n_due


@numba.njit(cache=True)
def _arriving(
    live: NDArray[np.bool_],
    rows: NDArray[np.int64],
    taken: NDArray[np.int64],
    out: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    """``out``: the live lanes whose robot has moved since their path's last row."""
    for i in range(live.shape[0]):
        out[i] = live[i] and rows[i] == taken[i]


@numba.njit(cache=True)
def _ended(
    live: NDArray[np.bool_],
    done: NDArray[np.bool_],
    steps: NDArray[np.int64],
    out: NDArray[np.intp],
) -> int:  # pragma: no cover - compiled
    """Count a step of every live lane; the live lanes now done into ``out``."""
    n = 0
    for i in range(live.shape[0]):
        if live[i]:
            steps[i] += 1
            if done[i]:
                out[n] = i
                n += 1
    return n


class LaneError(Exception):
    """A lane's tuner or observer raised during :meth:`Lanes.step`: ``lane`` is which,
    ``__cause__`` the error."""

    def __init__(self, lane: int) -> None:
        super().__init__(f"lane {lane}")
        self.lane = lane


class LaneBody:
    """One lane of a fleet as a :class:`sins.agent.body.Body`: what a tuner's ``begin_trial``
    reads (the step, speed limit and a percept). The engine drives it, not the tuner."""

    def __init__(self, lanes: Lanes, lane: int) -> None:
        self._lanes = lanes
        self._lane = lane

    @property
    def dt(self) -> float:
        return self._lanes.robot.dt

    @property
    def radius(self) -> float:
        return self._lanes.robot.radius

    @property
    def v_max(self) -> float:
        return self._lanes.robot.v_max

    def sense(self) -> Percept:
        lanes, i = self._lanes, self._lane
        return lanes.percept(i, lanes.fleet.ranges_of(i))

    def act(self, velocity: NDArray[np.float64]) -> None:
        raise RuntimeError("a lane's robot is driven by the engine")

    def clock(self) -> float:
        return float(self._lanes.fleet.steps[self._lane]) * self._lanes.robot.dt

    def stop(self) -> None:
        self._lanes.fleet.stop(self._lane)


class Lanes:
    """``size`` trials at a time in ``world``, with one robot and navigator configuration.

    Per-lane state is in arrays indexed by lane: :attr:`live` (a trial is running),
    :attr:`done` and :attr:`reached` (set by the step that ends it), :attr:`steps`.
    """

    def __init__(
        self, world: World, robot: RobotConfig, navigator: NavigatorConfig, size: int
    ) -> None:
        self.world, self.robot, self.navigator = world, robot, navigator
        self.size = b = size
        self.fleet = Fleet(world, robot, b)
        self.away = away_vectors(self.fleet.bearings)
        self.v_max = np.full(b, robot.v_max)
        self.goal = np.tile(np.asarray(world.goal, dtype=np.float64), (b, 1))
        self.time_limit = np.zeros(b)
        self.tolerance = np.zeros(b)
        self.margin = np.zeros(b)
        self.path = np.zeros((b, 2, 2))
        self.rows = np.zeros(b, dtype=np.int64)
        self.path_length = np.zeros(b)
        self.reached = np.zeros(b, dtype=np.bool_)
        self.done = np.zeros(b, dtype=np.bool_)
        self.live = np.zeros(b, dtype=np.bool_)
        self.steps = np.zeros(b, dtype=np.int64)
        self.virtual = np.zeros(b, dtype=np.int64)
        self.inside = np.zeros(b, dtype=np.bool_)
        self.gains = np.zeros((b, 3))
        self.persistence = np.zeros(b)
        self.noise = NoiseDirections(b)
        self.past = (
            PastMemory(navigator.avoid_past, b, robot.dt) if navigator.avoid_past.gain > 0 else None
        )
        self.tuners: list[Tuner | None] = [None] * b
        self.static = np.zeros(b, dtype=np.bool_)
        self.perception = PerceptionBatch(b)
        self.batched = np.zeros(b, dtype=np.bool_)
        """Lanes whose tuner perceives through :attr:`perception` (see the module)."""
        self.interval = np.ones(b, dtype=np.int64)
        self.observed = np.zeros(b, dtype=np.int64)
        """Steps each batched lane's tuner has seen this trial (its ``observe`` count)."""
        self.seen_contacts = np.zeros(b, dtype=np.int64)
        self.per_step = np.zeros(b, dtype=np.bool_)
        """Lanes whose tuner sees every step itself (neither fixed nor batched)."""
        self.watching = 0
        """Lanes with a step observer."""
        self._bumps = np.zeros(b, dtype=np.int64)
        self._adding = np.zeros(b, dtype=np.intp)
        self._due = np.zeros(b, dtype=np.intp)
        self._arriving_mask = np.zeros(b, dtype=np.bool_)
        self._time = np.zeros(b)
        self._done_lanes = np.zeros(b, dtype=np.intp)
        self.ranges = np.full((b, robot.sonar.count), robot.sonar.max_range)
        self.out = np.zeros((b, 8))
        self.observers: list[StepObserver | None] = [None] * b
        self.kept: list[DeadEnds | None] = [None] * b
        """What each lane's avoid-past memory keeps from its trial (``None``: nothing)."""

    def percept(self, lane: int, ranges: NDArray[np.float64] | None = None) -> Percept:
        """What lane ``lane``'s robot senses now (``ranges``: its latest sonar)."""
        fleet = self.fleet
        return Percept(
            time=float(fleet.steps[lane]) * self.robot.dt,
            pose=fleet.odometry[lane].copy(),
            ranges=self.ranges[lane] if ranges is None else ranges,
            bearings=fleet.bearings,
            max_range=self.robot.sonar.max_range,
            contacts=int(fleet.contacts[lane]),
        )

    def set_gains(self, lane: int, params: SchemaParams) -> None:
        """The schema parameters lane ``lane`` uses from its next step on."""
        g = self.gains[lane]
        g[0], g[1], g[2] = params.obstacle_gain, params.goal_gain, params.noise_gain
        self.persistence[lane] = params.noise_persistence

    def begin(
        self,
        lane: int,
        tuner: Tuner,
        body_rng: np.random.Generator,
        agent_rng: np.random.Generator,
        *,
        time_limit: float,
        goal_tolerance: float,
        safety_margin: float,
        observer: StepObserver | None = None,
        kept: DeadEnds | None = None,
    ) -> Percept:
        """Start a trial in ``lane`` (a fresh robot at the start): what
        :func:`sins.agent.trials.run_one_trial` does with ``body_rng`` and ``agent_rng``, up to
        ``TrialRun.begin``. Returns the first percept. ``kept``: what the learner's
        avoid-past memory carries between trials (:func:`sins.agent.trials.drive_trial`); the
        trial begins with it, and :meth:`finish` updates it."""
        if self.live[lane]:
            raise RuntimeError(f"lane {lane} is running a trial")
        if self.path.shape[1] < path_capacity(time_limit, self.robot.dt):
            grown = np.zeros((self.size, path_capacity(time_limit, self.robot.dt), 2))
            grown[:, : self.path.shape[1]] = self.path
            self.path = grown
        self.fleet.place(lane, body_rng)
        nav_rng, tuner_rng = agent_rng.spawn(2)
        self.noise.reset(lane, nav_rng)
        self.kept[lane] = kept if self.past is not None else None
        if self.past is not None:
            self.past.reset(lane)
            if kept is not None:
                self.past.recall(lane, kept)
        self.time_limit[lane] = time_limit
        self.tolerance[lane] = goal_tolerance
        self.margin[lane] = safety_margin
        self.tuners[lane] = tuner
        params = tuner.begin_trial(self.goal[lane].copy(), LaneBody(self, lane), tuner_rng)
        self.static[lane] = isinstance(tuner, StaticTuner)
        self.batched[lane] = False
        if self.static[lane]:
            self.set_gains(lane, tuner.observe(self.percept(lane)))
        elif isinstance(tuner, IntervalTuner):
            perceiver = tuner.perceiver
            if perceiver is not None and perceiver.representation == "high":
                self.perception.adopt(lane, perceiver)
                self.batched[lane] = True
                self.interval[lane] = tuner.interval_steps
                self.observed[lane] = 0
                self.seen_contacts[lane] = self.fleet.contacts[lane]
                self.set_gains(lane, params)
        self.per_step[lane] = not (self.static[lane] or self.batched[lane])
        self.watching += (observer is not None) - (self.observers[lane] is not None)
        self.observers[lane] = observer
        self.ranges[lane] = self.fleet.ranges_of(lane)
        self.rows[lane] = 0
        self.steps[lane] = 0
        self.path_length[lane] = 0.0
        self.reached[lane] = self.done[lane] = False
        self.virtual[lane] = 0
        self.inside[lane] = False
        self.live[lane] = True
        self._arrive()
        return self.percept(lane)

    def _arrive(self) -> None:
        fleet = self.fleet
        arriving = self._arriving_mask
        _arriving(self.live, self.rows, fleet.steps, arriving)
        np.multiply(fleet.steps, self.robot.dt, out=self._time)
        arrive_kernel(
            fleet.odometry,
            self._time,
            self.goal,
            self.tolerance,
            self.time_limit,
            arriving,
            self.rows,
            self.path,
            self.path_length,
            self.reached,
            self.done,
        )

    def step(self) -> NDArray[np.intp]:
        """One step of every running trial (``TrialRun.step``); returns the lanes whose
        trial is now done (call :meth:`finish` on each)."""
        live = self.live
        ranges = self.ranges
        fleet = self.fleet
        n_add, n_due = _pre_step(
            ranges,
            self.margin,
            live,
            self.inside,
            self.virtual,
            self.batched,
            self.observed,
            self.interval,
            fleet.contacts,
            self.seen_contacts,
            self._bumps,
            self._adding,
            self._due,
        )
        lane = -1
        try:
            percepts: dict[int, Percept] = {}
            if self.per_step.any():
                for lane in np.flatnonzero(live & self.per_step).tolist():
                    tuner = self.tuners[lane]
                    assert tuner is not None
                    percept = self.percept(lane, ranges[lane])
                    percepts[lane] = percept
                    self.set_gains(lane, tuner.observe(percept))
            if n_add:
                self.perception.add(self._adding[:n_add], fleet.odometry, ranges, self._bumps)
                for lane in self._due[:n_due].tolist():
                    percept = self.percept(lane, ranges[lane])
                    percepts[lane] = percept
                    tuner = self.tuners[lane]
                    self.set_gains(lane, tuner.end_interval(percept))
            lane = -1
            self.noise.advance(self.persistence, live)
            past = None if self.past is None else self.past.advance(fleet.odometry, self.goal, live)
            out = schemas(
                ranges,
                self.away,
                fleet.odometry,
                self.goal,
                self.gains,
                self.noise.direction,
                self.v_max,
                self.navigator,
                live,
                self.out,
                past,
            )
            if self.watching:
                for lane in np.flatnonzero(live).tolist():
                    observer = self.observers[lane]
                    if observer is not None:
                        self._observe(observer, lane, percepts.get(lane), out[lane])
        except Exception as err:
            if lane < 0:
                raise
            raise LaneError(lane) from err
        fleet.act(out)
        self.ranges = fleet.ranges()
        self._arrive()
        n = _ended(live, self.done, self.steps, self._done_lanes)
        return self._done_lanes[:n].copy()

    def _observe(
        self,
        observer: StepObserver,
        lane: int,
        percept: Percept | None,
        out: NDArray[np.float64],
    ) -> None:
        g = self.gains[lane]
        params = SchemaParams(float(g[0]), float(g[1]), float(g[2]), float(self.persistence[lane]))
        observer(
            percept or self.percept(lane),
            params,
            SchemaOutput.from_row(out, None if self.past is None else self.past.vector[lane]),
        )

    def finish(self, lane: int) -> TrialResult:
        """``TrialRun.finish``: stop the robot, end the tuner's trial, return the outcome.
        The lane is free for :meth:`begin` (its robot stays until then, or :meth:`clear`)."""
        fleet = self.fleet
        tuner = self.tuners[lane]
        assert tuner is not None
        fleet.stop(lane)
        reached = bool(self.reached[lane])
        tuner.end_trial(reached)
        limit = float(self.time_limit[lane])
        now = float(fleet.steps[lane]) * self.robot.dt
        rows = int(self.rows[lane])
        self.live[lane] = False
        kept = self.kept[lane]  # None without the memory (begin)
        if kept is not None:
            assert self.past is not None
            self.past.keep(lane, self.path[lane, :rows], kept)
        return TrialResult(
            time=min(now, limit) if reached else limit,
            reached=reached,
            collisions=int(fleet.contacts[lane]),
            virtual_collisions=int(self.virtual[lane]),
            path_length=float(self.path_length[lane]),
            steps=int(self.steps[lane]),
            path=self.path[lane, :rows].copy(),
        )

    def clear(self, lane: int) -> None:
        """Take lane ``lane``'s robot out of the world (the lane stays free)."""
        self.live[lane] = False
        self.fleet.clear(lane)
