"""One trial: the agent loop of the paper's Algorithm 1, over any ``Body``.

Every step: sense, count the step into the learner's control interval
(:class:`~sins.agent.intervals.IntervalBook`) and, when it closes one, let the learner
decide the gains (SINS runs perceive → outcome → learn → retrieve/create → adapt), run
the motor schemas, act. The loop neither knows nor cares whether the body is simulated or
a real robot, nor which learner sets the gains (:class:`~sins.agent.contract.Learner`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.body import Body, Percept
from sins.agent.contract import Learner, end_trial
from sins.agent.intervals import IntervalBook
from sins.agent.navigator import Navigator, SchemaOutput
from sins.agent.params import SchemaParams
from sins.agent.perception import Perceiver

StepObserver = Callable[[Percept, SchemaParams, SchemaOutput], None]
"""Called every step with what the robot sensed, the parameters and the schema vectors."""


@dataclass(frozen=True)
class TrialResult:
    """The outcome of one trial (paper 5.2). ``time`` is the limit when not reached."""

    time: float
    reached: bool
    collisions: int
    virtual_collisions: int
    path_length: float
    steps: int
    path: NDArray[np.float64] = field(repr=False, compare=False)
    """``(steps + 1, 2)`` odometry positions, start first."""


class VirtualCollisions:
    """Counts virtual collisions: each time the nearest echo enters the safety margin
    (the paper's measure on the real robot, 5.8). Feed it every percept of a trial, in
    order, with :meth:`see`."""

    def __init__(self, safety_margin: float) -> None:
        self.safety_margin = safety_margin
        self.count = 0
        self._inside = False

    def see(self, percept: Percept) -> int:
        """Count ``percept``; return the total so far."""
        near = bool(percept.ranges.min() <= self.safety_margin)
        if near and not self._inside:
            self.count += 1
        self._inside = near
        return self.count


# Compiled without fastmath: the same numbers for a trial alone (``TrialRun``) and among
# many (``sins.engine``), on any CPU.
@numba.njit(cache=True)
def arrive_kernel(
    pose: NDArray[np.float64],
    time: NDArray[np.float64],
    goal: NDArray[np.float64],
    goal_tolerance: NDArray[np.float64],
    time_limit: NDArray[np.float64],
    live: NDArray[np.bool_],
    steps: NDArray[np.int64],
    path: NDArray[np.float64],
    path_length: NDArray[np.float64],
    reached: NDArray[np.bool_],
    done: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    """Where each live trial's robot is now (``pose`` ``(B, ≥2)`` odometry, ``time``
    ``(B,)`` body clock): append it to ``path`` ``(B, cap, 2)`` at row ``steps`` (and count
    the row), add the distance from the previous row to ``path_length``, and mark the
    trial ``reached`` and ``done`` within ``goal_tolerance`` of ``goal`` (``done`` also at
    ``time_limit``)."""
    for i in range(pose.shape[0]):
        if not live[i]:
            continue
        x, y = pose[i, 0], pose[i, 1]
        k = steps[i]
        if k > 0:
            dx, dy = x - path[i, k - 1, 0], y - path[i, k - 1, 1]
            path_length[i] += np.sqrt(dx * dx + dy * dy)
        path[i, k, 0], path[i, k, 1] = x, y
        steps[i] = k + 1
        gx, gy = goal[i, 0] - x, goal[i, 1] - y
        if np.sqrt(gx * gx + gy * gy) <= goal_tolerance[i]:
            done[i] = reached[i] = True
        elif time[i] >= time_limit[i] - 1e-9:
            done[i] = True


def path_capacity(time_limit: float, dt: float) -> int:
    """Rows a trial's path can need: its start and one per step up to the limit."""
    return int(np.ceil(time_limit / dt + 1e-9)) + 2


class TrialRun:
    """One trial in progress: the agent loop of Algorithm 1, one body step at a time.

    :meth:`begin` starts it, each :meth:`step` senses → tunes → runs the schemas → acts
    once, and :meth:`finish` stops the body and tells the learner the trial is over.
    :func:`run_trial` drives it to the end; an environment that hands control to an
    outside policy between steps (``sins.gym``) drives it step by step. The trial is
    :attr:`done` when the body is within ``goal_tolerance`` of ``goal`` (:attr:`reached`)
    or ``time_limit`` seconds of body time have passed.

    A *virtual collision* is counted each time the nearest echo enters the safety margin
    (:class:`VirtualCollisions`); *collisions* are bump events.
    """

    def __init__(
        self,
        body: Body,
        goal: NDArray[np.float64],
        navigator: Navigator,
        learner: Learner,
        *,
        time_limit: float,
        goal_tolerance: float,
        safety_margin: float,
        observer: StepObserver | None = None,
    ) -> None:
        self.body = body
        self.goal = goal
        self.navigator = navigator
        self.learner = learner
        self.time_limit = time_limit
        self.goal_tolerance = goal_tolerance
        self.safety_margin = safety_margin
        self.observer = observer
        self.done = False
        self.reached = False
        self.steps = 0
        self.percept: Percept | None = None
        """The latest percept (``None`` before :meth:`begin`)."""
        self.params = SchemaParams()
        """The gains in use: the learner's, from :meth:`begin` on; an outside policy may
        set them between steps (``sins.gym``) for a learner that never decides."""
        self.interval: Perceiver | None = None
        """The control interval being perceived (``None``: the learner does not perceive)."""
        self._book = IntervalBook(1)
        self._virtual = VirtualCollisions(safety_margin)
        self._contacts0 = 0
        # A batch of one for the engine's bookkeeping kernel (sins.engine); a copy, as a
        # world's read-only goal would compile the kernel a second time
        self._goal = np.array(goal, dtype=np.float64).reshape(1, 2)
        self._tolerance = np.array([goal_tolerance])
        self._limit = np.array([time_limit])
        self._live = np.ones(1, dtype=np.bool_)
        self._rows = np.zeros(1, dtype=np.int64)
        self._path = np.zeros((1, path_capacity(time_limit, body.dt), 2))
        self._path_length = np.zeros(1)
        self._reached = np.zeros(1, dtype=np.bool_)
        self._done = np.zeros(1, dtype=np.bool_)

    def begin(self, rng: np.random.Generator) -> Percept:
        """Start the trial; ``rng`` is split into the navigator's and the learner's
        streams. Returns the first percept."""
        nav_rng, learner_rng = rng.spawn(2)
        self.navigator.reset(nav_rng)
        percept = self.body.sense()
        self.params = self.learner.begin_trial(self.goal, percept, self.body.v_max, learner_rng)
        spec = self.learner.intervals
        if spec is not None:
            self.interval = self._book.begin(
                0, spec, self.body.v_max, self.body.dt, percept, self._goal[0]
            )
        self._contacts0 = percept.contacts
        self._arrive(percept)
        return percept

    def step(self) -> Percept:
        """One step of the loop; returns the percept after it. The trial must not be done."""
        percept = self.percept
        if percept is None or self.done:
            raise RuntimeError("step() needs a begun trial that is not done")
        self._virtual.see(percept)
        interval = self.interval
        if interval is not None and self._book.step_one(percept):
            self.params = self.learner.end_interval(interval, percept)
            self._book.close(0, percept)
        params = self.params
        out = self.navigator.step(percept, self.goal, params)
        if self.observer is not None:
            self.observer(percept, params, out)
        self.body.act(out.velocity)
        self.steps += 1
        percept = self.body.sense()
        self._arrive(percept)
        return percept

    def _arrive(self, percept: Percept) -> None:
        """Record where ``percept`` finds the robot; end the trial at the goal or the limit."""
        self.percept = percept
        if self._rows[0] >= self._path.shape[1]:  # a body whose clock outruns its steps
            self._path = np.concatenate([self._path, np.zeros_like(self._path)], axis=1)
        arrive_kernel(
            np.ascontiguousarray(percept.pose, dtype=np.float64).reshape(1, -1),
            np.array([percept.time], dtype=np.float64),
            self._goal,
            self._tolerance,
            self._limit,
            self._live,
            self._rows,
            self._path,
            self._path_length,
            self._reached,
            self._done,
        )
        self.done, self.reached = bool(self._done[0]), bool(self._reached[0])

    def finish(self) -> TrialResult:
        """Stop the body, end the learner's trial and return the outcome (also when stopped
        early, before :attr:`done`)."""
        percept = self.percept
        if percept is None:
            raise RuntimeError("finish() needs a begun trial")
        self.body.stop()
        time = min(percept.time, self.time_limit) if self.reached else self.time_limit
        end_trial(self.learner, self.reached, time)
        self._book.end(0)
        self.interval = None
        path = self._path[0, : int(self._rows[0])].copy()
        self.navigator.end_trial(path)
        return TrialResult(
            time=time,
            reached=self.reached,
            collisions=percept.contacts - self._contacts0,
            virtual_collisions=self._virtual.count,
            path_length=float(self._path_length[0]),
            steps=self.steps,
            path=path,
        )


def run_trial(
    body: Body,
    goal: NDArray[np.float64],
    navigator: Navigator,
    learner: Learner,
    rng: np.random.Generator,
    *,
    time_limit: float,
    goal_tolerance: float,
    safety_margin: float,
    observer: StepObserver | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TrialResult:
    """Drive ``body`` towards ``goal`` until it is within ``goal_tolerance`` or
    ``time_limit`` seconds of body time have passed (a :class:`TrialRun` to its end), or
    ``should_stop()`` says so before a step.

    ``rng`` is split into the navigator's and the learner's streams.
    """
    trial = TrialRun(
        body,
        goal,
        navigator,
        learner,
        time_limit=time_limit,
        goal_tolerance=goal_tolerance,
        safety_margin=safety_margin,
        observer=observer,
    )
    trial.begin(rng)
    while not trial.done and not (should_stop is not None and should_stop()):
        trial.step()
    return trial.finish()
