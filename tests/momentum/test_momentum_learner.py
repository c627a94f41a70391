"""``MomentumLearner`` over scripted percepts: each interval's situation moves the gains
by exactly its (degenerate) row; every trial starts again from ``params``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from sins.agent.body import Percept
from sins.agent.intervals import IntervalBook
from sins.agent.params import SchemaParams
from sins.config import SinsConfig
from sins.momentum.learner import MomentumLearner
from sins.momentum.situation import Situation

DT, V_MAX = 0.1, 0.5
GOAL = np.array([100.0, 0.0])
STEP = V_MAX * DT  # full speed


def row(obstacle: float, goal: float, noise: float, persistence: float) -> np.ndarray:
    """A degenerate row: each gain moves by exactly its delta (``[d, d]``)."""
    return np.array([[obstacle] * 2, [goal] * 2, [noise] * 2, [persistence] * 2])


CONFIG = SinsConfig.model_validate({"learner": {"kind": "momentum"}})
TABLE = {
    Situation.NO_MOVEMENT: row(0.0, -0.1, 0.2, 0.1),
    Situation.PROGRESS: row(-0.1, 0.2, -0.1, 0.0),
    Situation.BLOCKED: row(0.2, -0.1, 0.0, 0.0),
    Situation.OPEN: row(0.0, 0.1, 0.1, 0.0),
}


def learner() -> MomentumLearner:
    """Learning Momentum with the degenerate table :data:`TABLE` (its ``table`` is its
    own copy of the strategy's, which may be changed)."""
    lm = MomentumLearner(CONFIG)
    lm.table = dict(TABLE)
    return lm


def percept(t: int, x: float, near: bool = False) -> Percept:
    ranges = np.full(8, 8.0)
    if near:
        ranges[2] = 0.5  # one echo of eight within the 1.5 m obstacle radius
    bearings = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    return Percept(t * DT, np.array([x, 0.0, 0.0]), ranges, bearings, 8.0, 0)


def run(lm: MomentumLearner, steps: Sequence[Percept], seed: int = 0) -> list[SchemaParams]:
    """A trial of ``steps`` as the trial loop drives a learner (``TrialRun``): begin with
    the first percept, count it, then add every later one to the interval and hand the
    interval to the learner when it closes. Returns the gains in use after each step."""
    start = steps[0]
    params = lm.begin_trial(GOAL, start, V_MAX, np.random.default_rng(seed))
    assert lm.intervals is not None
    book = IntervalBook(1)
    interval = book.begin(0, lm.intervals, V_MAX, DT, start, GOAL)
    assert not book.step_one(start)  # the first percept begins the interval
    out = [params]
    for p in steps[1:]:
        if book.step_one(p):
            params = lm.end_interval(interval, p)
            book.close(0, p)
        out.append(params)
    return out


def drive(lm: MomentumLearner, moves: Sequence[tuple[float, bool]]) -> list[np.ndarray]:
    """Begin a trial at x = 0, then one interval (ten steps) per ``(dx per step, near)``;
    returns the physical gains after each interval."""
    steps = [percept(0, 0.0)]
    for dx, near in moves:
        for _ in range(10):
            steps.append(percept(len(steps), steps[-1].pose[0] + dx, near))
    gains = run(lm, steps)
    return [params.as_array() for k, params in enumerate(gains) if k and k % 10 == 0]


def test_each_situation_moves_the_gains_by_its_row() -> None:
    lm = learner()
    seen: list[Situation] = []
    lm.on_adjust = lambda _t, s, _p: seen.append(s)
    after = drive(lm, [(0.0, False), (STEP, False), (-STEP, True), (-STEP, False)])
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
    assert lm.counts[Situation.PROGRESS] == 1


def test_momentum_builds_up_and_stops_at_the_limit() -> None:
    lm = learner()
    after = drive(lm, [(0.0, False)] * 6)  # stuck: noise +0.2 of its range each interval
    noise = [a[2] for a in after]
    assert noise == pytest.approx([0.7, 0.9, 1.0, 1.0, 1.0, 1.0])
    assert [a[1] for a in after][-1] == pytest.approx(0.5)  # goal gain down to its floor


def test_every_trial_starts_from_params() -> None:
    lm = learner()
    drive(lm, [(0.0, False)] * 3)
    lm.end_trial(False)
    first = lm.begin_trial(GOAL, percept(0, 0.0), V_MAX, np.random.default_rng(1))
    assert first.as_array() == pytest.approx([0.5, 1.25, 0.5, 10.5])


def test_no_change_within_an_interval() -> None:
    lm = learner()
    steps = [percept(k, 0.0) for k in range(10)]
    gains = {tuple(params.as_array()) for params in run(lm, steps)}
    assert gains == {(0.5, 1.25, 0.5, 10.5)}
    assert sum(lm.counts.values()) == 0  # no interval closed
