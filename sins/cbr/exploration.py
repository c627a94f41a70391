"""Exploration after a bad interval (paper 4.4), as small rule objects chosen by the
settings. A bad interval moves the outputs by a step of ρ (the paper's rule); two
independent choices, one protocol each, say what becomes of them:

* **placement** (``exploration``) — where explored outputs go: :class:`InCase`
  (written into the case at once, the paper's rule) or :class:`OnTrial` (installed for
  the next interval and kept only if it goes well);
* **commit** (``commit``) — what a trial must earn to be written into the case:
  :class:`CommitGood` or :class:`CommitBetter`.

:class:`Exploration` bundles the two; :func:`exploration_rules` builds it from a
learner's :class:`~sins.cbr.settings.SinsSettings`. The rules hold no per-trial state;
the learner keeps the trial in flight. (Variants that lost their benchmark rows — a
confidence-scaled step, probes after good intervals — were removed in configuration
version 4: docs/config.md.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from sins.cbr.settings import SinsSettings


class Match(NamedTuple):
    """The case in use: index ``n``, matched position ``p``, installed position ``q``
    (a named tuple: one is made every cycle)."""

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


# ---------------------------------------------------------------- commit


class Commit(Protocol):
    """What outputs on trial must earn to replace the case's."""

    @property
    def uses_case_value(self) -> bool:
        """Whether :meth:`bar` reads ``case_value`` (the learner skips computing it if not)."""
        ...

    def bar(self, case_value: float) -> float | None:
        """The bar for a trial proposed now (``None``: a good outcome is enough);
        ``case_value`` is the expected reward of the case's own outputs."""
        ...


class CommitGood:
    """``commit: good``: a good outcome is enough."""

    uses_case_value = False

    def bar(self, case_value: float) -> float | None:
        return None


class CommitBetter:
    """``commit: better``: the trial must also beat the expected reward of the case's
    own outputs."""

    uses_case_value = True

    def bar(self, case_value: float) -> float | None:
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


class InCase:
    """``exploration: case`` (paper 4.4): explored outputs are written into the case,
    to be used the next time it recommends that position."""

    def place(
        self, case_outputs: NDArray[np.float64], explored: NDArray[np.float64], trial: Trial
    ) -> Trial | None:
        case_outputs[:] = explored
        return None


class OnTrial:
    """``exploration: trial``: explored outputs are tried in the next interval."""

    def place(
        self, case_outputs: NDArray[np.float64], explored: NDArray[np.float64], trial: Trial
    ) -> Trial | None:
        return trial


# ---------------------------------------------------------------- the bundle


@dataclass(frozen=True)
class Exploration:
    """The exploration rules of one learner."""

    placement: Placement
    commit: Commit


def exploration_rules(settings: SinsSettings) -> Exploration:
    """The rules ``settings`` choose."""
    placement: Placement = OnTrial() if settings.exploration == "trial" else InCase()
    commit: Commit = CommitBetter() if settings.commit == "better" else CommitGood()
    return Exploration(placement, commit)
