"""How the SINS learner judges a control interval: the outcome ρ (paper 4.3), as a small
rule object chosen by the settings.

ρ = min(1, α·collisions + β·(v_max − v)/v_max) in [0, 1] (``learning.outcome``), with
``v`` the interval's mean speed towards the goal (:class:`TowardsGoal`); with
``stuck_window`` a robot stuck in a trap is judged by its speed away from where it got
stuck instead (:class:`Stuck`). A rule sees the interval's
:class:`~sins.agent.perception.Perceiver` at the end of the interval, and is told when a
trial begins (a rule may keep state across the intervals of one trial). (The paper's
literal raw speed and a best-progress measure lost their benchmark rows and were removed
in configuration version 4: docs/config.md.)
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import Perceiver
from sins.cbr import learning
from sins.cbr.settings import SinsSettings


class Outcome(Protocol):
    """An interval outcome rule."""

    @property
    def stuck(self) -> bool:
        """Whether the rule judges the robot stuck (in a trap) at the last interval."""
        ...

    def begin_trial(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        """A trial starts at ``start`` (m) towards ``goal`` (m)."""
        ...

    def rho(self, perceiver: Perceiver, v_max: float) -> float:
        """ρ in [0, 1] of the interval ``perceiver`` holds (at least one step)."""
        ...


class _Motion:
    """ρ from collisions and the shortfall of one measure of motion from ``v_max``."""

    def __init__(self, alpha: float, beta: float) -> None:
        self.alpha = alpha
        self.beta = beta

    @property
    def stuck(self) -> bool:
        return False

    def begin_trial(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        return None

    def moved(self, perceiver: Perceiver) -> float:
        """Metres credited to the interval."""
        raise NotImplementedError

    def rho(self, perceiver: Perceiver, v_max: float) -> float:
        velocity = self.moved(perceiver) / (perceiver.steps * perceiver.dt)
        return learning.outcome(perceiver.contacts, velocity, v_max, self.alpha, self.beta)


class TowardsGoal(_Motion):
    """``v`` is the interval's mean speed towards the goal — the reduction of the distance
    to it over the interval's duration; moving away from the goal gives ρ = 1."""

    def moved(self, perceiver: Perceiver) -> float:
        return perceiver.goal_progress()


STUCK_PROGRESS = 0.1
"""``stuck_window``: the robot is stuck when, over the last window, its best distance to
the goal has shrunk by less than this fraction of what full speed towards the goal
would have gained (``v_max`` × the window's duration)."""


class Stuck:
    """``stuck_window: N`` (N > 0): an outcome rule ``inner`` while the robot gets
    nearer the goal; once its best distance to the goal has improved by less than
    :data:`STUCK_PROGRESS` of full speed over the last ``N`` intervals, the robot is
    *stuck* where it stands (the anchor), and until the best distance improves again an
    interval is judged by the larger of its speed *away from the anchor* and its
    reduction of the best distance to the goal.

    Why: in a trap every interval is as bad as the next by progress towards the goal, so
    nothing the learner tries is kept and the gains are redrawn every interval. Judged
    by how far they carry the robot from where it got stuck, gains that leave the trap
    (low goal gain, strong persistent noise) earn their keep and stay in use for the many
    intervals an escape takes; the best distance does not improve during the escape
    (the robot moves away first), so the judging holds until it is out and nearer the
    goal than it has been.
    """

    def __init__(self, inner: Outcome, window: int, alpha: float, beta: float) -> None:
        self.inner = inner
        self.window = window
        self.alpha = alpha
        self.beta = beta
        self._best: list[float] = []
        self.anchor: NDArray[np.float64] | None = None
        """Where the robot got stuck (``None``: not stuck)."""

    @property
    def stuck(self) -> bool:
        return self.anchor is not None

    def begin_trial(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        self.inner.begin_trial(start, goal)
        self._best = [float(np.hypot(*(goal - start)))]
        self.anchor = None

    def rho(self, perceiver: Perceiver, v_max: float) -> float:
        now = perceiver.goal_distance()
        best_before = self._best[-1]
        self._best.append(min(best_before, now))
        if len(self._best) > self.window + 1:
            del self._best[0]
        span = perceiver.steps * perceiver.dt
        inner = self.inner.rho(perceiver, v_max)  # keeps the inner rule's state current
        if len(self._best) == self.window + 1:
            stuck = self._best[0] - self._best[-1] < STUCK_PROGRESS * v_max * span * self.window
            if not stuck:
                self.anchor = None
            elif self.anchor is None:
                self.anchor = perceiver.last.copy()
                return inner
        if self.anchor is None:
            return inner
        away = float(
            np.hypot(*(perceiver.last - self.anchor)) - np.hypot(*(perceiver.start - self.anchor))
        )
        moved = max(away, best_before - self._best[-1])
        return learning.outcome(perceiver.contacts, moved / span, v_max, self.alpha, self.beta)


def outcome_rule(settings: SinsSettings) -> Outcome:
    """The outcome rule ``settings`` choose."""
    rule: Outcome = TowardsGoal(settings.alpha, settings.beta)
    if settings.stuck_window > 0:
        rule = Stuck(rule, settings.stuck_window, settings.alpha, settings.beta)
    return rule
