"""The hand rule of ``benchmarks/trap_handrule.py``, worked by hand on scripted percepts."""

from __future__ import annotations

import numpy as np

from benchmarks.trap_handrule import ESCAPE, NORMAL, HandRule
from sins.agent.body import Percept
from sins.agent.intervals import IntervalBook

GOAL = np.array([100.0, 0.0])
DT = 0.1
V_MAX = 0.5


def at(x: float, step: int) -> Percept:
    return Percept(step * DT, np.array([x, 0.0, 0.0]), np.full(24, 8.0), np.zeros(24), 8.0, 0)


def gains(rule: HandRule, xs: list[float]) -> list[str]:
    """The gains at steps 0, 1, … with the robot at ``xs[step]``, the rule driven as the
    trial loop drives a learner (the first percept begins the trial and its first
    interval): N(ormal) or E(scape)."""
    start = at(xs[0], 0)
    params = rule.begin_trial(GOAL, start, V_MAX, np.random.default_rng(0))
    assert rule.intervals is not None
    book = IntervalBook(1)
    interval = book.begin(0, rule.intervals, V_MAX, DT, start, GOAL)
    out = []
    for step, x in enumerate(xs):
        percept = start if step == 0 else at(x, step)
        if book.step_one(percept):
            params = rule.end_interval(interval, percept)
            book.close(0, percept)
        assert params in (NORMAL, ESCAPE)
        out.append("E" if params == ESCAPE else "N")
    return out


def test_three_intervals_without_progress_start_a_hold_of_hold_intervals() -> None:
    """Still at the origin: intervals end at steps 10, 20, 30; the third without progress
    starts the hold (steps 30–49 for a hold of 2), then the count starts afresh (next
    hold at step 80)."""
    rule = HandRule(hold=2, control_interval=1.0)
    seen = gains(rule, [0.0] * 90)
    assert seen[:30] == ["N"] * 30
    assert seen[30:50] == ["E"] * 20
    assert seen[50:80] == ["N"] * 30
    assert seen[80:] == ["E"] * 10
    assert rule.holds == [3.0, 8.0]


def test_progress_resets_the_count() -> None:
    """Two still intervals, then one that gains ground, then two still: no hold."""
    xs = [0.0] * 20 + [0.05 * k for k in range(1, 11)] + [0.5] * 21
    rule = HandRule(hold=30, control_interval=1.0)
    assert gains(rule, xs) == ["N"] * len(xs)
    assert rule.holds == []
