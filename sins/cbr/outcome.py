"""How the tuner judges a control interval: the outcome ρ (paper 4.3), as a small rule
object chosen by ``cbr.motion``.

ρ = min(1, α·collisions + β·(v_max − v)/v_max) in [0, 1] (``learning.outcome``); the
rules differ in what the interval's "velocity" ``v`` is. A rule sees the interval's
:class:`~sins.agent.perception.Perceiver` at the end of the interval, and is told when a
trial begins (a rule may keep state across the intervals of one trial).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import Perceiver
from sins.cbr import learning
from sins.config import CBRConfig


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
    """``motion: towards-goal`` (the default): ``v`` is the interval's mean speed towards
    the goal — the reduction of the distance to it over the interval's duration; moving
    away from the goal gives ρ = 1."""

    def moved(self, perceiver: Perceiver) -> float:
        return perceiver.goal_progress()


class Speed(_Motion):
    """``motion: speed`` (the paper's literal reading): ``v`` is the raw mean speed."""

    def moved(self, perceiver: Perceiver) -> float:
        return perceiver.travelled


class BestProgress(_Motion):
    """``motion: best``: ``v`` is the interval's reduction of the *smallest* distance to
    the goal reached so far in the trial. Moving away from the goal and coming back
    both earn nothing until the robot is nearer than it has ever been: a detour is not
    paid for twice, and going back into a trap it left is not rewarded."""

    def __init__(self, alpha: float, beta: float) -> None:
        super().__init__(alpha, beta)
        self.best = float("inf")

    def begin_trial(self, start: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        self.best = float(np.hypot(*(goal - start)))

    def moved(self, perceiver: Perceiver) -> float:
        now = float(np.hypot(*(perceiver.goal - perceiver.last)))
        gained = max(0.0, self.best - now)
        self.best = min(self.best, now)
        return gained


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
        now = float(np.hypot(*(perceiver.goal - perceiver.last)))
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


def outcome_rule(cbr: CBRConfig) -> Outcome:
    """The outcome rule ``cbr`` chooses."""
    kinds: dict[str, type[_Motion]] = {
        "towards-goal": TowardsGoal,
        "speed": Speed,
        "best": BestProgress,
    }
    rule: Outcome = kinds[cbr.motion](cbr.alpha, cbr.beta)
    if cbr.stuck_window > 0:
        rule = Stuck(rule, cbr.stuck_window, cbr.alpha, cbr.beta)
    return rule
