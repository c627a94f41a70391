"""Outcome rules (``sins.cbr.outcome``) on hand-driven intervals: the goal is 10 m along
+x, ``v_max = 0.5`` m/s, ``dt = 0.1`` s, ten steps (1 s) an interval, α = 0.5, β = 1."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from sins.agent.body import Percept
from sins.agent.perception import Perceiver
from sins.cbr.outcome import Stuck, TowardsGoal, outcome_rule
from sins.cbr.settings import SinsSettings

V_MAX, DT = 0.5, 0.1
GOAL = np.array([10.0, 0.0])
PerceptFactory = Callable[..., Percept]


class Drive:
    """Moves a perceiver through intervals of ten equal steps."""

    def __init__(self, percept: PerceptFactory) -> None:
        self.make = percept
        self.p = Perceiver("high", V_MAX, DT, 2.0)
        self.at = np.zeros(2)
        self.p.reset(self.at, GOAL)

    def interval(self, dx: float, dy: float = 0.0, contacts: int = 0) -> Perceiver:
        """One interval moving ``(dx, dy)`` m in total; returns the perceiver to judge."""
        self.p.reset(self.at, GOAL)
        for i in range(10):
            self.at = self.at + np.array([dx, dy]) / 10
            self.p.add(self.make(*self.at), contacts if i == 0 else 0)
        return self.p


def test_towards_goal_reads_the_paper_formula(percept: PerceptFactory) -> None:
    d = Drive(percept)
    p = d.interval(0.25)  # half speed towards the goal
    assert TowardsGoal(0.5, 1.0).rho(p, V_MAX) == pytest.approx(0.5)
    p = d.interval(0.0, 0.5)  # full speed sideways: ~no progress, full raw speed
    assert TowardsGoal(0.5, 1.0).rho(p, V_MAX) == pytest.approx(1.0, abs=0.03)
    p = d.interval(0.5, contacts=1)
    assert TowardsGoal(0.5, 1.0).rho(p, V_MAX) == pytest.approx(0.5, abs=0.01)  # 0.5·1 + ~0


def test_stuck_judges_by_speed_away_from_where_it_got_stuck(
    percept: PerceptFactory,
) -> None:
    d = Drive(percept)
    rule = Stuck(TowardsGoal(0.5, 1.0), 3, 0.5, 1.0)
    rule.begin_trial(np.zeros(2), GOAL)
    assert rule.rho(d.interval(0.5), V_MAX) == pytest.approx(0.0)
    assert not rule.stuck[0]
    for _ in range(3):  # three intervals at a wall: less than 10 % of 1.5 m gained
        rule.rho(d.interval(0.01), V_MAX)
    assert rule.stuck[0]  # anchored at x = 0.53
    # Backing off 0.5 m is full speed away from the anchor: ρ = 0, not 1.
    assert rule.rho(d.interval(-0.5), V_MAX) == pytest.approx(0.0)
    # Coming back towards it earns nothing (and gains no new ground).
    assert rule.rho(d.interval(0.25), V_MAX) == pytest.approx(1.0)
    assert rule.stuck[0]
    for _ in range(3):  # nearer than ever, fast: free again, the inner rule judges
        last = rule.rho(d.interval(0.5), V_MAX)
    assert not rule.stuck[0]
    assert last == pytest.approx(0.0)


def test_outcome_rule_follows_the_config() -> None:
    assert isinstance(outcome_rule(SinsSettings(stuck_window=0)), TowardsGoal)
    for rule in (outcome_rule(SinsSettings()), outcome_rule(SinsSettings(stuck_window=10))):
        # the default: judged towards the goal, by the speed away while stuck for 10 intervals
        assert isinstance(rule, Stuck) and isinstance(rule.inner, TowardsGoal)
        assert not rule.stuck[0]
