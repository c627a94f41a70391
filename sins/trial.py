"""One trial: the agent loop of the paper's Algorithm 1, over any ``Body``.

Every step: sense, let the tuner see the percept (every control interval the SINS tuner
runs perceive → outcome → learn → retrieve/create → adapt and hands back new schema
parameters), run the motor schemas, act. The loop neither knows nor cares whether the
body is simulated or a real robot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sins.body import Body, Percept
from sins.navigator import Navigator, SchemaOutput
from sins.params import SchemaParams


class Tuner(Protocol):
    """What sets the schema parameters: fixed gains, or the SINS CBR module."""

    def begin_trial(
        self, goal: NDArray[np.float64], body: Body, rng: np.random.Generator
    ) -> SchemaParams:
        """Prepare for a trial towards ``goal``; return the parameters for the first step."""
        ...

    def observe(self, percept: Percept) -> SchemaParams:
        """See one step's percept; return the parameters for this step."""
        ...

    def end_trial(self, reached: bool) -> None:
        """The trial is over."""
        ...


class StaticTuner:
    """The non-learning navigator: the same parameters every step."""

    def __init__(self, params: SchemaParams) -> None:
        self.params = params

    def begin_trial(
        self, goal: NDArray[np.float64], body: Body, rng: np.random.Generator
    ) -> SchemaParams:
        return self.params

    def observe(self, percept: Percept) -> SchemaParams:
        return self.params

    def end_trial(self, reached: bool) -> None:
        return None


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


class TrialRun:
    """One trial in progress: the agent loop of Algorithm 1, one body step at a time.

    :meth:`begin` starts it, each :meth:`step` senses → tunes → runs the schemas → acts
    once, and :meth:`finish` stops the body and tells the tuner the trial is over.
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
        tuner: Tuner,
        *,
        time_limit: float,
        goal_tolerance: float,
        safety_margin: float,
        observer: StepObserver | None = None,
    ) -> None:
        self.body = body
        self.goal = goal
        self.navigator = navigator
        self.tuner = tuner
        self.time_limit = time_limit
        self.goal_tolerance = goal_tolerance
        self.safety_margin = safety_margin
        self.observer = observer
        self.done = False
        self.reached = False
        self.steps = 0
        self.percept: Percept | None = None
        """The latest percept (``None`` before :meth:`begin`)."""
        self._virtual = VirtualCollisions(safety_margin)
        self._contacts0 = 0
        self._path: list[tuple[float, float]] = []
        self._path_length = 0.0

    def begin(self, rng: np.random.Generator) -> Percept:
        """Start the trial; ``rng`` is split into the navigator's and the tuner's streams.
        Returns the first percept."""
        nav_rng, tuner_rng = rng.spawn(2)
        self.navigator.reset(nav_rng)
        self.tuner.begin_trial(self.goal, self.body, tuner_rng)
        percept = self.body.sense()
        self._contacts0 = percept.contacts
        self._arrive(percept)
        return percept

    def step(self) -> Percept:
        """One step of the loop; returns the percept after it. The trial must not be done."""
        percept = self.percept
        if percept is None or self.done:
            raise RuntimeError("step() needs a begun trial that is not done")
        self._virtual.see(percept)
        params = self.tuner.observe(percept)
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
        x, y = float(percept.pose[0]), float(percept.pose[1])
        if self._path:
            self._path_length += math.hypot(x - self._path[-1][0], y - self._path[-1][1])
        self._path.append((x, y))
        if math.hypot(float(self.goal[0]) - x, float(self.goal[1]) - y) <= self.goal_tolerance:
            self.done = self.reached = True
        elif percept.time >= self.time_limit - 1e-9:
            self.done = True

    def finish(self) -> TrialResult:
        """Stop the body, end the tuner's trial and return the outcome (also when stopped
        early, before :attr:`done`)."""
        percept = self.percept
        if percept is None:
            raise RuntimeError("finish() needs a begun trial")
        self.body.stop()
        self.tuner.end_trial(self.reached)
        return TrialResult(
            time=min(percept.time, self.time_limit) if self.reached else self.time_limit,
            reached=self.reached,
            collisions=percept.contacts - self._contacts0,
            virtual_collisions=self._virtual.count,
            path_length=self._path_length,
            steps=self.steps,
            path=np.asarray(self._path, dtype=np.float64).reshape(-1, 2),
        )


def run_trial(
    body: Body,
    goal: NDArray[np.float64],
    navigator: Navigator,
    tuner: Tuner,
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

    ``rng`` is split into the navigator's and the tuner's streams.
    """
    trial = TrialRun(
        body,
        goal,
        navigator,
        tuner,
        time_limit=time_limit,
        goal_tolerance=goal_tolerance,
        safety_margin=safety_margin,
        observer=observer,
    )
    trial.begin(rng)
    while not trial.done and not (should_stop is not None and should_stop()):
        trial.step()
    return trial.finish()
