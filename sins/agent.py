"""The agent loop (paper Algorithm 1) over any ``Body``.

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
    ``time_limit`` seconds of body time have passed.

    A *virtual collision* is counted each time the nearest echo enters the safety
    margin (the paper's measure on the real robot, 5.8); *collisions* are bump events.
    ``rng`` is split into the navigator's and the tuner's streams.
    """
    nav_rng, tuner_rng = rng.spawn(2)
    navigator.reset(nav_rng)
    params = tuner.begin_trial(goal, body, tuner_rng)
    steps = 0
    virtual = 0
    inside_margin = False
    path: list[tuple[float, float]] = []
    percept = body.sense()
    contacts0 = percept.contacts
    path_length = 0.0
    reached = False
    gx, gy = float(goal[0]), float(goal[1])
    while True:
        x, y = float(percept.pose[0]), float(percept.pose[1])
        if path:
            path_length += math.hypot(x - path[-1][0], y - path[-1][1])
        path.append((x, y))
        if math.hypot(gx - x, gy - y) <= goal_tolerance:
            reached = True
            break
        if percept.time >= time_limit - 1e-9 or (should_stop is not None and should_stop()):
            break
        near = bool(percept.ranges.min() <= safety_margin)
        if near and not inside_margin:
            virtual += 1
        inside_margin = near
        params = tuner.observe(percept)
        out = navigator.step(percept, goal, params)
        if observer is not None:
            observer(percept, params, out)
        body.act(out.velocity)
        steps += 1
        percept = body.sense()
    body.stop()
    tuner.end_trial(reached)
    return TrialResult(
        time=min(percept.time, time_limit) if reached else time_limit,
        reached=reached,
        collisions=percept.contacts - contacts0,
        virtual_collisions=virtual,
        path_length=path_length,
        steps=steps,
        path=np.asarray(path, dtype=np.float64).reshape(-1, 2),
    )
