"""Exploration after an interval (paper 4.4), as small rule objects chosen by the config.

Three independent choices, one protocol each:

* **step** (``cbr.explore_step``) — how far a bad interval moves the outputs:
  :class:`RhoStep` (by ρ, the paper's rule) or :class:`ConfidenceStep`;
* **placement** (``cbr.exploration``) — where explored outputs go: :class:`InCase`
  (written into the case at once, the paper's rule) or :class:`OnTrial` (installed for
  the next interval and kept only if it goes well; with ``probe_rate`` a good interval
  is sometimes followed by a trial of nearby outputs too);
* **commit** (``cbr.commit``) — what a trial must earn to be written into the case:
  :class:`CommitGood` or :class:`CommitBetter`.

:class:`Exploration` bundles the three; :func:`exploration_rules` builds it from a
``CBRConfig``. The rules hold no per-trial state; the tuner keeps the trial in flight.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from sins.cbr import learning
from sins.config import CBRConfig


@dataclass
class Match:
    """The case in use: index ``n``, matched position ``p``, installed position ``q``."""

    n: int
    p: int
    q: int
    sm: float


@dataclass(frozen=True)
class Trial:
    """Outputs on trial for one interval: proposed by case position ``(match.n,
    match.q)``, and the reward they must beat to replace its outputs (``None``: a good
    outcome is enough)."""

    match: Match
    outputs: NDArray[np.float64]
    bar: float | None


# ---------------------------------------------------------------- step


class Step(Protocol):
    """How far exploration moves the outputs after a bad interval."""

    def size(self, rho: float, good_count: int, bad_run: int) -> float:
        """The step in [0, 1] for outcome ``rho`` of a case with ``good_count`` good
        outcomes so far, after ``bad_run`` consecutive bad intervals."""
        ...


class RhoStep:
    """``explore_step: rho`` (paper 4.4): the step is ρ."""

    def size(self, rho: float, good_count: int, bad_run: int) -> float:
        return rho


@dataclass(frozen=True)
class ConfidenceStep:
    """``explore_step: confidence``: ρ scaled down for a confident case on its first bad
    intervals (``learning.confident_step``)."""

    count: float

    def size(self, rho: float, good_count: int, bad_run: int) -> float:
        return learning.confident_step(rho, good_count, self.count, bad_run)


# ---------------------------------------------------------------- commit


class Commit(Protocol):
    """What outputs on trial must earn to replace the case's."""

    @property
    def uses_case_value(self) -> bool:
        """Whether :meth:`bar` reads ``case_value`` (the tuner skips computing it if not)."""
        ...

    def bar(self, case_value: float, reward: float | None) -> float | None:
        """The bar for a trial proposed now: ``case_value`` is the expected reward of the
        case's own outputs, ``reward`` that of the interval just judged when it was good
        (a probe), ``None`` after a bad one."""
        ...


class CommitGood:
    """``commit: good``: a good outcome is enough after a bad interval; a probe must
    beat the good interval before it."""

    uses_case_value = False

    def bar(self, case_value: float, reward: float | None) -> float | None:
        return reward


class CommitBetter:
    """``commit: better``: the trial must also beat the expected reward of the case's
    own outputs."""

    uses_case_value = True

    def bar(self, case_value: float, reward: float | None) -> float | None:
        return case_value


def accepts(trial: Trial, good: bool, reward: float) -> bool:
    """Whether ``trial``'s interval, judged ``good`` with ``reward``, keeps its outputs."""
    return good and (trial.bar is None or reward > trial.bar)


# ---------------------------------------------------------------- placement


class Placement(Protocol):
    """Where explored outputs go."""

    def place(
        self, case_outputs: NDArray[np.float64], explored: NDArray[np.float64], trial: Trial
    ) -> Trial | None:
        """Put ``explored`` outputs of a bad interval: into ``case_outputs`` (a ``(K,)``
        view of the case, written in place) and return ``None``, or return ``trial``
        for the next interval."""
        ...

    def probes(self, rng: np.random.Generator) -> bool:
        """Whether the good interval just judged is followed by a probe."""
        ...


class InCase:
    """``exploration: case`` (paper 4.4): explored outputs are written into the case,
    to be used the next time it recommends that position. No probes."""

    def place(
        self, case_outputs: NDArray[np.float64], explored: NDArray[np.float64], trial: Trial
    ) -> Trial | None:
        case_outputs[:] = explored
        return None

    def probes(self, rng: np.random.Generator) -> bool:
        return False


@dataclass(frozen=True)
class OnTrial:
    """``exploration: trial``: explored outputs are tried in the next interval; a good
    interval is followed by a probe with probability ``probe_rate``."""

    probe_rate: float

    def place(
        self, case_outputs: NDArray[np.float64], explored: NDArray[np.float64], trial: Trial
    ) -> Trial | None:
        return trial

    def probes(self, rng: np.random.Generator) -> bool:
        # Draw only when probing is on: a probe-free learner's random stream is the
        # same as it was before probes existed.
        return self.probe_rate > 0.0 and bool(rng.random() < self.probe_rate)


# ---------------------------------------------------------------- the bundle


@dataclass(frozen=True)
class Exploration:
    """The exploration rules of one learner."""

    step: Step
    placement: Placement
    commit: Commit


def exploration_rules(cbr: CBRConfig) -> Exploration:
    """The rules ``cbr`` chooses."""
    step: Step = (
        ConfidenceStep(cbr.confidence_count) if cbr.explore_step == "confidence" else RhoStep()
    )
    placement: Placement = OnTrial(cbr.probe_rate) if cbr.exploration == "trial" else InCase()
    commit: Commit = CommitBetter() if cbr.commit == "better" else CommitGood()
    return Exploration(step, placement, commit)
