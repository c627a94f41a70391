"""``MomentumTuner`` over a scripted body: each interval's situation moves the gains by
exactly its (degenerate) row; every trial starts again from ``params``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from sins.agent.body import Percept
from sins.config import SinsConfig
from sins.momentum.situation import Situation
from sins.momentum.tuner import MomentumTuner

DT, V_MAX = 0.1, 0.5
GOAL = np.array([100.0, 0.0])
STEP = V_MAX * DT  # full speed


def row(obstacle: float, goal: float, noise: float, persistence: float) -> dict[str, list[float]]:
    return {
        "obstacle_gain": [obstacle, obstacle],
        "goal_gain": [goal, goal],
        "noise_gain": [noise, noise],
        "noise_persistence": [persistence, persistence],
    }


CONFIG = SinsConfig.model_validate(
    {
        "tuner": "momentum",
        "momentum": {
            "deltas": {
                "no_movement": row(0.0, -0.1, 0.2, 0.1),
                "progress": row(-0.1, 0.2, -0.1, 0.0),
                "blocked": row(0.2, -0.1, 0.0, 0.0),
                "open": row(0.0, 0.1, 0.1, 0.0),
            }
        },
    }
)


def percept(t: int, x: float, near: bool = False) -> Percept:
    ranges = np.full(8, 8.0)
    if near:
        ranges[2] = 0.5  # one echo of eight within the 1.5 m obstacle radius
    bearings = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    return Percept(t * DT, np.array([x, 0.0, 0.0]), ranges, bearings, 8.0, 0)


class Script:
    """A body that replays percepts (``sense`` only: the tuner never acts)."""

    def __init__(self, percepts: Sequence[Percept]) -> None:
        self.percepts = list(percepts)
        self.dt, self.v_max, self.radius = DT, V_MAX, 0.34

    def sense(self) -> Percept:
        return self.percepts[0]


def drive(tuner: MomentumTuner, moves: Sequence[tuple[float, bool]]) -> list[np.ndarray]:
    """Begin a trial at x = 0, then one interval (ten steps) per ``(dx per step, near)``;
    returns the physical gains after each interval."""
    steps = [percept(0, 0.0)]
    for dx, near in moves:
        for _ in range(10):
            steps.append(percept(len(steps), steps[-1].pose[0] + dx, near))
    tuner.begin_trial(GOAL, Script(steps), np.random.default_rng(0))  # type: ignore[arg-type]
    out = []
    for k, p in enumerate(steps):
        params = tuner.observe(p)
        if k and k % 10 == 0:
            out.append(params.as_array())
    return out


def test_each_situation_moves_the_gains_by_its_row() -> None:
    tuner = MomentumTuner(CONFIG)
    seen: list[Situation] = []
    tuner.on_adjust = lambda _t, s, _p: seen.append(s)
    after = drive(tuner, [(0.0, False), (STEP, False), (-STEP, True), (-STEP, False)])
    assert seen == [Situation.NO_MOVEMENT, Situation.PROGRESS, Situation.BLOCKED, Situation.OPEN]
    # Ranges: obstacle [0, 1], goal [0.5, 2], noise [0, 1], persistence [1, 20];
    # start at the midpoints 0.5, 1.25, 0.5, 10.5.
    expected = [
        [0.5, 1.25 - 0.15, 0.7, 10.5 + 1.9],  # no movement
        [0.4, 1.10 + 0.30, 0.6, 12.4],  # progress
        [0.6, 1.40 - 0.15, 0.6, 12.4],  # blocked (ballooning row given)
        [0.6, 1.25 + 0.15, 0.7, 12.4],  # open
    ]
    assert np.array(after) == pytest.approx(np.array(expected))
    assert tuner.counts[Situation.PROGRESS] == 1


def test_momentum_builds_up_and_stops_at_the_limit() -> None:
    tuner = MomentumTuner(CONFIG)
    after = drive(tuner, [(0.0, False)] * 6)  # stuck: noise +0.2 of its range each interval
    noise = [a[2] for a in after]
    assert noise == pytest.approx([0.7, 0.9, 1.0, 1.0, 1.0, 1.0])
    assert [a[1] for a in after][-1] == pytest.approx(0.5)  # goal gain down to its floor


def test_every_trial_starts_from_params() -> None:
    tuner = MomentumTuner(CONFIG)
    drive(tuner, [(0.0, False)] * 3)
    tuner.end_trial(False)
    first = tuner.begin_trial(GOAL, Script([percept(0, 0.0)]), np.random.default_rng(1))  # type: ignore[arg-type]
    assert first.as_array() == pytest.approx([0.5, 1.25, 0.5, 10.5])


def test_no_change_within_an_interval() -> None:
    tuner = MomentumTuner(CONFIG)
    steps = [percept(k, 0.0) for k in range(10)]
    tuner.begin_trial(GOAL, Script(steps), np.random.default_rng(0))  # type: ignore[arg-type]
    gains = {tuple(tuner.observe(p).as_array()) for p in steps}
    assert gains == {(0.5, 1.25, 0.5, 10.5)}
