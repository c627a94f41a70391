"""How the SINS learner judges a control interval: the outcome ρ (paper 4.3), as a small
rule object chosen by the settings.

ρ = min(1, α·collisions + β·(v_max − v)/v_max) in [0, 1] (``learning.outcome``), with
``v`` the interval's mean speed towards the goal (:class:`TowardsGoal`); with
``stuck_window`` a robot stuck in a trap is judged by its speed away from where it got
stuck instead (:class:`Stuck`). A rule judges the intervals of ``size`` trials, one row
each, as rows of a :class:`~sins.agent.perception.PerceptionBatch`, at the end of each
interval, and is told when a trial begins (a rule may keep state across the intervals of
one trial). A learner's rule is a batch of one; the vector Gym env judges the intervals
of all its envs that end at one body step in one compiled call. (The paper's literal raw
speed and a best-progress measure lost their benchmark rows and were removed in
configuration version 4: docs/config.md.)
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import Perceiver, PerceptionBatch, goal_progress
from sins.cbr import learning
from sins.cbr.settings import SinsSettings


class Outcome:
    """An interval outcome rule for ``size`` trials, one row each.

    Subclasses say how an interval is judged (:meth:`judge`) and what a trial's start
    resets (:meth:`begin_trial`)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._one = np.zeros(1, dtype=np.intp)
        self._rho = np.zeros(1)

    @property
    def stuck(self) -> NDArray[np.bool_]:
        """``(size,)``: whether the rule judges each trial stuck (in a trap) at its last
        interval."""
        return np.zeros(self.size, dtype=np.bool_)

    def begin_trial(
        self, start: NDArray[np.float64], goal: NDArray[np.float64], row: int = 0
    ) -> None:
        """Trial ``row`` starts at ``start`` (m) towards ``goal`` (m)."""

    def judge(
        self,
        perception: PerceptionBatch,
        src: NDArray[np.intp],
        dst: NDArray[np.intp],
        v_max: float,
        dt: float,
        out: NDArray[np.float64],
    ) -> None:
        """ρ in [0, 1] of the interval in row ``src[k]`` of ``perception`` (at least one
        step of ``dt`` s) as trial ``dst[k]``'s next interval, into ``out[k]``."""
        raise NotImplementedError

    def rho(self, perceiver: Perceiver, v_max: float) -> float:
        """:meth:`judge` of the interval ``perceiver`` holds, for trial 0."""
        self.judge(perceiver.batch, perceiver.rows, self._one, v_max, perceiver.dt, self._rho)
        return float(self._rho[0])


class TowardsGoal(Outcome):
    """``v`` is the interval's mean speed towards the goal — the reduction of the distance
    to it over the interval's duration; moving away from the goal gives ρ = 1."""

    def __init__(self, alpha: float, beta: float, size: int = 1) -> None:
        super().__init__(size)
        self.alpha = alpha
        self.beta = beta

    def judge(
        self,
        perception: PerceptionBatch,
        src: NDArray[np.intp],
        dst: NDArray[np.intp],
        v_max: float,
        dt: float,
        out: NDArray[np.float64],
    ) -> None:
        p = perception
        _towards_goal(src, p.goal, p.start, p.last, p.steps, p.contacts, v_max, dt,
                      self.alpha, self.beta, out)


STUCK_PROGRESS = 0.1
"""``stuck_window``: the robot is stuck when, over the last window, its best distance to
the goal has shrunk by less than this fraction of what full speed towards the goal
would have gained (``v_max`` × the window's duration)."""


class Stuck(Outcome):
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

    Each trial's best distances over the last ``N + 1`` interval ends are a ring:
    :attr:`best` ``(size, N + 1)`` from column :attr:`first`, :attr:`filled` of them.
    """

    def __init__(self, inner: Outcome, window: int, alpha: float, beta: float) -> None:
        super().__init__(inner.size)
        self.inner = inner
        self.window = window
        self.alpha = alpha
        self.beta = beta
        n = inner.size
        self.best = np.zeros((n, window + 1))
        self.first = np.zeros(n, dtype=np.int64)
        self.filled = np.zeros(n, dtype=np.int64)
        self.anchor = np.zeros((n, 2))
        """Where each trial's robot got stuck (meaningful where :attr:`stuck`)."""
        self._stuck = np.zeros(n, dtype=np.bool_)

    @property
    def stuck(self) -> NDArray[np.bool_]:
        return self._stuck.copy()

    def begin_trial(
        self, start: NDArray[np.float64], goal: NDArray[np.float64], row: int = 0
    ) -> None:
        self.inner.begin_trial(start, goal, row)
        self.best[row, 0] = float(np.hypot(*(goal - start)))
        self.first[row] = 0
        self.filled[row] = 1
        self._stuck[row] = False

    def judge(
        self,
        perception: PerceptionBatch,
        src: NDArray[np.intp],
        dst: NDArray[np.intp],
        v_max: float,
        dt: float,
        out: NDArray[np.float64],
    ) -> None:
        p, inner = perception, self.inner
        if type(inner) is TowardsGoal:  # both rules in one compiled call
            began = _stuck_towards_goal(
                src, dst, p.goal, p.start, p.last, p.steps, p.contacts, v_max, dt,
                inner.alpha, inner.beta, self.alpha, self.beta, self.window, self.best,
                self.first, self.filled, self.anchor, self._stuck, out,
            )
            if not began:
                raise RuntimeError("judged before its trial began (begin_trial)")
            return
        if not self.filled[dst].all():
            raise RuntimeError("judged before its trial began (begin_trial)")
        inner.judge(perception, src, dst, v_max, dt, out)  # keeps its state current
        _stuck(src, dst, p.goal, p.start, p.last, p.steps, p.contacts, v_max, dt,
               self.alpha, self.beta, self.window, self.best, self.first, self.filled,
               self.anchor, self._stuck, out)


def outcome_rule(settings: SinsSettings, size: int = 1) -> Outcome:
    """The outcome rule ``settings`` choose, for ``size`` trials."""
    rule: Outcome = TowardsGoal(settings.alpha, settings.beta, size)
    if settings.stuck_window > 0:
        rule = Stuck(rule, settings.stuck_window, settings.alpha, settings.beta)
    return rule


# The rules' arithmetic, compiled without fastmath: the operations, in order, of the
# Python float expressions they replaced, so ρ is the same bits alone and in a batch.


@numba.njit(cache=True)
def _towards_goal(
    src: NDArray[np.intp],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    steps: NDArray[np.int64],
    contacts: NDArray[np.int64],
    v_max: float,
    dt: float,
    alpha: float,
    beta: float,
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """:meth:`TowardsGoal.judge`: ρ of interval ``src[k]`` into ``out[k]``."""
    for k in range(src.shape[0]):
        s = src[k]
        velocity = goal_progress(goal, start, last, s) / (steps[s] * dt)
        out[k] = learning.outcome(contacts[s], velocity, v_max, alpha, beta)


@numba.njit(cache=True)
def _stuck(
    src: NDArray[np.intp],
    dst: NDArray[np.intp],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    steps: NDArray[np.int64],
    contacts: NDArray[np.int64],
    v_max: float,
    dt: float,
    alpha: float,
    beta: float,
    window: int,
    best: NDArray[np.float64],
    first: NDArray[np.int64],
    filled: NDArray[np.int64],
    anchor: NDArray[np.float64],
    stuck: NDArray[np.bool_],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """:meth:`Stuck.judge` of interval ``src[k]`` as trial ``dst[k]``'s, ``out[k]`` holding
    the inner rule's ρ on entry."""
    size = window + 1
    for k in range(src.shape[0]):
        s, d = src[k], dst[k]
        now = np.hypot(goal[s, 0] - last[s, 0], goal[s, 1] - last[s, 1])
        best_before = best[d, (first[d] + filled[d] - 1) % size]
        newest = now if now < best_before else best_before  # min(best_before, now)
        if filled[d] < size:
            best[d, (first[d] + filled[d]) % size] = newest
            filled[d] += 1
        else:  # the oldest falls off
            best[d, first[d]] = newest
            first[d] = (first[d] + 1) % size
        span = steps[s] * dt
        if filled[d] == size:
            if not best[d, first[d]] - newest < STUCK_PROGRESS * v_max * span * window:
                stuck[d] = False
            elif not stuck[d]:
                stuck[d] = True
                anchor[d, 0], anchor[d, 1] = last[s, 0], last[s, 1]
                continue  # judged by the inner rule: the robot is where it got stuck
        if not stuck[d]:
            continue
        away = np.hypot(last[s, 0] - anchor[d, 0], last[s, 1] - anchor[d, 1]) - np.hypot(
            start[s, 0] - anchor[d, 0], start[s, 1] - anchor[d, 1]
        )
        gained = best_before - newest
        moved = gained if gained > away else away  # max(away, gained)
        out[k] = learning.outcome(contacts[s], moved / span, v_max, alpha, beta)


@numba.njit(cache=True)
def _stuck_towards_goal(
    src: NDArray[np.intp],
    dst: NDArray[np.intp],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    steps: NDArray[np.int64],
    contacts: NDArray[np.int64],
    v_max: float,
    dt: float,
    inner_alpha: float,
    inner_beta: float,
    alpha: float,
    beta: float,
    window: int,
    best: NDArray[np.float64],
    first: NDArray[np.int64],
    filled: NDArray[np.int64],
    anchor: NDArray[np.float64],
    stuck: NDArray[np.bool_],
    out: NDArray[np.float64],
) -> bool:  # pragma: no cover - compiled
    """:meth:`Stuck.judge` over :class:`TowardsGoal`: :func:`_towards_goal`, then
    :func:`_stuck`; ``False`` (nothing judged) when a trial of ``dst`` has not begun."""
    for k in range(dst.shape[0]):
        if filled[dst[k]] == 0:
            return False
    _towards_goal(src, goal, start, last, steps, contacts, v_max, dt, inner_alpha, inner_beta,
                  out)
    _stuck(src, dst, goal, start, last, steps, contacts, v_max, dt, alpha, beta, window, best,
           first, filled, anchor, stuck, out)
    return True
