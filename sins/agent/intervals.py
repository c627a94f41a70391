"""Control intervals: the trial loop's bookkeeping for the learners it drives, once.

A learner decides at the end of each control interval (paper Algorithm 1: SINS' CBR
cycle; Learning Momentum's adjustment), from what the robot sensed over it
(:class:`~sins.agent.contract.IntervalSpec`). :class:`IntervalBook` holds the intervals of
``size`` learners, one row each, as arrays with a leading batch axis: every body step it
counts the step, adds it to each row's :class:`~sins.agent.perception.Perceiver` (the
high-level ones of all rows in one compiled call) and says whose interval it closed.

A trial's first percept begins its first interval and is not part of it; every later
percept is added, and the ``n``-th after the first (``n`` = the interval's steps) closes
it. The learner then gets the interval (:meth:`~sins.agent.contract.Learner.end_interval`)
and the loop begins the next one where the robot stands (:meth:`IntervalBook.close`).

One trial alone (:class:`sins.agent.trial.TrialRun`), the batched engine's lanes, the Gym
policy and the vector env all use this class: a single robot is a batch of one.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.body import Percept
from sins.agent.contract import IntervalSpec
from sins.agent.perception import Perceiver, PerceptionBatch


@numba.njit(cache=True)
def _count(
    live: NDArray[np.bool_],
    active: NDArray[np.bool_],
    observed: NDArray[np.int64],
    interval: NDArray[np.int64],
    high: NDArray[np.bool_],
    contacts: NDArray[np.int64],
    seen: NDArray[np.int64],
    bumps: NDArray[np.int64],
    add_high: NDArray[np.intp],
    add_low: NDArray[np.intp],
    due: NDArray[np.intp],
) -> tuple[int, int, int]:  # pragma: no cover - compiled
    """One body step of every live, active row: the bumps since its perceiver last saw
    it, whether the step is added (all but a trial's first: into ``add_high`` or
    ``add_low`` by its perceiver's kind) and closes its interval (``due``). Returns how
    many of each are set."""
    n_high = n_low = n_due = 0
    for i in range(live.shape[0]):
        if not (live[i] and active[i]):
            continue
        if observed[i] > 0:
            bumps[i] = contacts[i] - seen[i]
            seen[i] = contacts[i]
            if high[i]:
                add_high[n_high] = i
                n_high += 1
            else:
                add_low[n_low] = i
                n_low += 1
            if observed[i] % interval[i] == 0:
                due[n_due] = i
                n_due += 1
        observed[i] += 1
    return n_high, n_low, n_due


class IntervalBook:
    """The control intervals of ``size`` learners, one row each (see the module).

    :attr:`active` marks the rows whose learner perceives (a trial of a learner with
    :attr:`~sins.agent.contract.Learner.intervals`); :attr:`perceivers` holds each row's
    interval, its state the row of :attr:`perception`."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.perception = PerceptionBatch(size)
        self.perceivers: list[Perceiver | None] = [None] * size
        self.active = np.zeros(size, dtype=np.bool_)
        self.interval = np.ones(size, dtype=np.int64)
        """Body steps per interval, per row."""
        self.observed = np.zeros(size, dtype=np.int64)
        """Body steps each row has seen this trial."""
        self.seen_contacts = np.zeros(size, dtype=np.int64)
        self.bumps = np.zeros(size, dtype=np.int64)
        self._add_high = np.zeros(size, dtype=np.intp)
        self._add_low = np.zeros(size, dtype=np.intp)
        self._due = np.zeros(size, dtype=np.intp)
        self._one = np.ones(1, dtype=np.bool_)
        self._contacts = np.zeros(1, dtype=np.int64)
        self._any = False
        """Whether any row is active (a book of learners that do not perceive counts nothing)."""

    def begin(
        self,
        row: int,
        spec: IntervalSpec,
        v_max: float,
        dt: float,
        start: Percept,
        goal: NDArray[np.float64],
        *,
        counted: bool = False,
    ) -> Perceiver:
        """A trial begins in ``row`` with the first percept ``start``, towards ``goal``,
        for a learner that perceives as ``spec`` asks; returns its perceiver. The loop's
        first :meth:`step` counts ``start`` (not added: it begins the interval), as a
        trial's first step sees it; ``counted``: it is counted now instead (an
        environment whose steps see each percept after the body moved)."""
        perceiver = Perceiver(spec.representation, v_max, dt, spec.obstacle_radius)
        perceiver.reset(start.pose[:2], goal)
        self.perception.adopt(row, perceiver)
        self.perceivers[row] = perceiver
        self.interval[row] = spec.steps(dt)
        self.observed[row] = 1 if counted else 0
        self.seen_contacts[row] = start.contacts
        self.active[row] = True
        self._any = True
        return perceiver

    def end(self, row: int) -> None:
        """``row``'s trial is over (or its learner does not perceive)."""
        self.active[row] = False
        self.perceivers[row] = None
        self._any = bool(self.active.any())

    def step(
        self,
        live: NDArray[np.bool_],
        pose: NDArray[np.float64],
        ranges: NDArray[np.float64],
        contacts: NDArray[np.int64],
        percept_of: Callable[[int], Percept],
    ) -> NDArray[np.intp]:
        """One body step of every live row, with ``pose`` ``(size, ≥2)``, ``ranges``
        ``(size, S)`` and the cumulative bumps ``contacts`` ``(size,)`` each row senses
        now (``percept_of(row)``: the same, as a percept, for a low-level perceiver).
        Returns the rows whose interval this step closed (a view: use it before the next
        call)."""
        if not self._any:
            return self._due[:0]
        n_high, n_low, n_due = _count(
            live, self.active, self.observed, self.interval, self.perception.high, contacts,
            self.seen_contacts, self.bumps, self._add_high, self._add_low, self._due,
        )
        if n_high:
            self.perception.add(self._add_high[:n_high], pose, ranges, self.bumps)
        if n_low:
            for row in self._add_low[:n_low].tolist():
                perceiver = self.perceivers[row]
                assert perceiver is not None
                perceiver.add(percept_of(row), int(self.bumps[row]))
        return self._due[:n_due]

    def step_one(self, percept: Percept) -> bool:
        """:meth:`step` of a book of one row, sensing ``percept``; whether it closed the
        interval."""
        self._contacts[0] = percept.contacts
        due = self.step(
            self._one,
            np.ascontiguousarray(percept.pose, dtype=np.float64).reshape(1, -1),
            np.ascontiguousarray(percept.ranges, dtype=np.float64).reshape(1, -1),
            self._contacts,
            lambda row: percept,
        )
        return bool(due.size)

    def close(self, row: int, percept: Percept) -> None:
        """``row``'s interval was handed to its learner: the next begins where
        ``percept`` finds the robot."""
        perceiver = self.perceivers[row]
        assert perceiver is not None
        perceiver.reset(percept.pose[:2], perceiver.goal)

    def close_rows(self, rows: NDArray[np.intp], pose: NDArray[np.float64]) -> None:
        """:meth:`close` of each of ``rows`` at once, the robot at ``pose[k]``
        (``(len(rows), ≥2)``, m)."""
        self.perception.restart(rows, pose)
