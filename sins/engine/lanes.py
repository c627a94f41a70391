"""Trials in lockstep: the loop of :class:`sins.agent.trial.TrialRun` for many robots of one world.

A :class:`Lanes` holds ``size`` lanes; a lane runs one trial at a time, each with its own
learner, random streams, goal, time limit and observer. :meth:`Lanes.step` is one step
of every running trial at once: count virtual collisions, count the step into each
learner's control interval (one :class:`~sins.agent.intervals.IntervalBook` for all
lanes: the high-level perception of every lane is one kernel call) and let the learners
whose interval it closed decide, age the noise directions, run the motor schemas, act
(one pymunk step for the whole fleet), sense (one ray cast for the whole fleet) and book
where each robot arrived. It calls the kernels ``TrialRun`` calls on a batch of one, in
the same order, so a trial's numbers are the same in a lane as alone.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds, PastMemory
from sins.agent.body import Percept
from sins.agent.contract import Learner, end_trial
from sins.agent.intervals import IntervalBook
from sins.agent.navigator import NoiseDirections, SchemaOutput, away_vectors, schemas
from sins.agent.params import SchemaParams
from sins.agent.trial import StepObserver, TrialResult, arrive_kernel, path_capacity
from sins.cbr import cycle
from sins.config import NavigatorConfig, RobotConfig
from sins.engine.cycles import LaneCycles
from sins.sim.fleet import Fleet
from sins.sim.world import World


@numba.njit(cache=True)
def _virtual_kernel(
    ranges: NDArray[np.float64],
    margin: NDArray[np.float64],
    live: NDArray[np.bool_],
    inside: NDArray[np.bool_],
    virtual: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    """A virtual collision for every live lane whose nearest echo enters the safety margin
    (``sins.agent.trial.VirtualCollisions``)."""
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


@numba.njit(cache=True)
def _arriving(
    live: NDArray[np.bool_],
    rows: NDArray[np.int64],
    taken: NDArray[np.int64],
    dt: float,
    out: NDArray[np.bool_],
    time: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``out``: the live lanes whose robot has moved since their path's last row;
    ``time``: each lane's body clock after its ``taken`` steps of ``dt`` s."""
    for i in range(live.shape[0]):
        out[i] = live[i] and rows[i] == taken[i]
        time[i] = taken[i] * dt


@numba.njit(cache=True)
def _arrive_kernel(
    live: NDArray[np.bool_],
    body_steps: NDArray[np.int64],
    dt: float,
    arriving: NDArray[np.bool_],
    time: NDArray[np.float64],
    pose: NDArray[np.float64],
    goal: NDArray[np.float64],
    tolerance: NDArray[np.float64],
    time_limit: NDArray[np.float64],
    rows: NDArray[np.int64],
    path: NDArray[np.float64],
    path_length: NDArray[np.float64],
    reached: NDArray[np.bool_],
    done: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    """Book where each live lane's robot arrived, if it moved (:func:`_arriving`, then
    :func:`sins.agent.trial.arrive_kernel` on those lanes): ``Lanes._arrive`` in one call."""
    _arriving(live, rows, body_steps, dt, arriving, time)
    arrive_kernel(pose, time, goal, tolerance, time_limit, arriving, rows, path, path_length,
                  reached, done)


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
    """A lane's learner or observer raised during :meth:`Lanes.step`: ``lane`` is which,
    ``__cause__`` the error."""

    def __init__(self, lane: int) -> None:
        super().__init__(f"lane {lane}")
        self.lane = lane


class Lanes:
    """``size`` trials at a time in ``world``, with one robot and navigator configuration.

    Per-lane state is in arrays indexed by lane: :attr:`live` (a trial is running),
    :attr:`done` and :attr:`reached` (set by the step that ends it), :attr:`steps`.
    """

    def __init__(
        self,
        world: World,
        robot: RobotConfig,
        navigator: NavigatorConfig,
        size: int,
        *,
        pack: bool = False,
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
        self.learners: list[Learner | None] = [None] * b
        self.book = IntervalBook(b)
        """Every lane's control interval (lanes whose learner perceives are active)."""
        self.cycles = LaneCycles(b) if pack else None
        """With ``pack``: the SINS learners' cycles of all lanes in one call
        (:mod:`sins.engine.cycles`; a packed learner's attributes are stale while its
        trial runs)."""
        self.watching = 0
        """Lanes with a step observer."""
        self._arriving_mask = np.zeros(b, dtype=np.bool_)
        self._time = np.zeros(b)
        self._done_lanes = np.zeros(b, dtype=np.intp)
        self.ranges = np.full((b, robot.sonar.count), robot.sonar.max_range)
        """Every lane's latest sonar ``(size, S)``."""
        self._spare = self.ranges.copy()
        """What :meth:`step` senses into next (then :attr:`ranges`: two buffers, in turn)."""
        self.out = np.zeros((b, 8))
        self.observers: list[StepObserver | None] = [None] * b
        self.kept: list[DeadEnds | None] = [None] * b
        """What each lane's avoid-past memory keeps from its trial (``None``: nothing)."""

    def percept(self, lane: int, ranges: NDArray[np.float64] | None = None) -> Percept:
        """What lane ``lane``'s robot senses now (``ranges``: its latest sonar), copied
        (the sonar buffers are written again two steps on)."""
        fleet = self.fleet
        return Percept(
            time=float(fleet.steps[lane]) * self.robot.dt,
            pose=fleet.odometry[lane].copy(),
            ranges=(self.ranges[lane] if ranges is None else ranges).copy(),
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
        learner: Learner,
        body_rng: np.random.Generator,
        agent_rng: np.random.Generator,
        *,
        time_limit: float,
        goal_tolerance: float,
        safety_margin: float,
        observer: StepObserver | None = None,
        kept: DeadEnds | None = None,
        drift: np.random.Generator | None = None,
    ) -> Percept:
        """Start a trial in ``lane`` (a fresh robot at the start): what
        :func:`sins.agent.trials.run_one_trial` does with ``body_rng`` and ``agent_rng``, up to
        ``TrialRun.begin``. Returns the first percept. ``kept``: what the learner's
        avoid-past memory carries between trials (:func:`sins.agent.trials.drive_trial`); the
        trial begins with it, and :meth:`finish` updates it. ``drift``: the stream of the
        robot's odometry errors (:func:`sins.agent.trials.robot_rng`; ``body_rng`` when
        ``None``)."""
        if self.live[lane]:
            raise RuntimeError(f"lane {lane} is running a trial")
        if self.path.shape[1] < path_capacity(time_limit, self.robot.dt):
            grown = np.zeros((self.size, path_capacity(time_limit, self.robot.dt), 2))
            grown[:, : self.path.shape[1]] = self.path
            self.path = grown
        self.fleet.place(lane, body_rng, drift)
        nav_rng, learner_rng = agent_rng.spawn(2)
        self.noise.reset(lane, nav_rng)
        self.kept[lane] = kept if self.past is not None else None
        if self.past is not None:
            self.past.reset(lane)
            if kept is not None:
                self.past.recall(lane, kept)
        self.time_limit[lane] = time_limit
        self.tolerance[lane] = goal_tolerance
        self.margin[lane] = safety_margin
        self.learners[lane] = learner
        self.ranges[lane] = self.fleet.ranges_of(lane)
        start = self.percept(lane)
        goal = self.goal[lane]
        self.set_gains(lane, learner.begin_trial(goal.copy(), start, self.robot.v_max, learner_rng))
        spec = learner.intervals
        if spec is None:
            self.book.end(lane)
        else:
            self.book.begin(lane, spec, self.robot.v_max, self.robot.dt, start, goal)
            if self.cycles is not None:
                self.cycles.adopt(lane, learner, self.book.perceivers[lane])
        self.watching += (observer is not None) - (self.observers[lane] is not None)
        self.observers[lane] = observer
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
        _arrive_kernel(
            self.live,
            fleet.steps,
            self.robot.dt,
            self._arriving_mask,
            self._time,
            fleet.odometry,
            self.goal,
            self.tolerance,
            self.time_limit,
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
        _virtual_kernel(ranges, self.margin, live, self.inside, self.virtual)
        lane = -1
        try:
            percepts: dict[int, Percept] = {}

            def percept_of(row: int) -> Percept:
                found = percepts.get(row)
                if found is None:
                    found = percepts[row] = self.percept(row, ranges[row])
                return found

            book = self.book
            due = book.step(live, fleet.odometry, ranges, fleet.contacts, percept_of)
            if due.size:
                cycles = self.cycles
                codes = None
                if cycles is not None and cycles.any:
                    codes = cycles.run(due, book.perception, self.gains, self.persistence)
                    if codes is not None:
                        for lane, code in zip(due.tolist(), codes.tolist(), strict=True):
                            if code == cycle.SKIPPED:
                                self._decide(lane, percept_of(lane))
                            elif code != cycle.DONE:
                                cycles.release(lane, code)  # raises the cycle's error
                else:
                    for lane in due.tolist():
                        self._decide(lane, percept_of(lane))
                lane = -1
                # each interval was handed to its learner: the next ones begin here, at once
                book.close_rows(due, fleet.odometry[due])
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
        self.ranges, self._spare = fleet.ranges(self._spare), self.ranges
        self._arrive()
        n = _ended(live, self.done, self.steps, self._done_lanes)
        return self._done_lanes[:n].copy()

    def _decide(self, lane: int, percept: Percept) -> None:
        """Lane ``lane``'s learner ends its interval itself (settled first if its cycles
        are packed, and packed again after)."""
        learner = self.learners[lane]
        assert learner is not None
        interval = self.book.perceivers[lane]
        assert interval is not None
        cycles = self.cycles
        if cycles is not None and cycles.packed[lane]:
            cycles.release(lane)  # a cycle the kernel leaves to the learner
            self.set_gains(lane, learner.end_interval(interval, percept))
            cycles.adopt(lane, learner, interval)
        else:
            self.set_gains(lane, learner.end_interval(interval, percept))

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
        """``TrialRun.finish``: stop the robot, end the learner's trial, return the outcome.
        The lane is free for :meth:`begin` (its robot stays until then, or :meth:`clear`)."""
        fleet = self.fleet
        learner = self.learners[lane]
        assert learner is not None
        fleet.stop(lane)
        if self.cycles is not None:
            self.cycles.release(lane)
        reached = bool(self.reached[lane])
        limit = float(self.time_limit[lane])
        now = float(fleet.steps[lane]) * self.robot.dt
        time = min(now, limit) if reached else limit
        end_trial(learner, reached, time)
        self.book.end(lane)
        rows = int(self.rows[lane])
        self.live[lane] = False
        kept = self.kept[lane]  # None without the memory (begin)
        if kept is not None:
            assert self.past is not None
            self.past.keep(lane, self.path[lane, :rows], kept)
        return TrialResult(
            time=time,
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
