"""The learner contract: what sets the navigator's four gains, trial by trial — the
interface the trial loop drives (the learners themselves: :mod:`sins.learners`).

A *learner* is one module holding two things (scikit-learn's estimators are the model:
a small contract, a constructor that only stores its settings):

* its **settings**, a :class:`~sins.config.base.LearnerSettings` model whose ``kind``
  names it (the run configuration's ``learner:`` section; ``sins run --learner KIND``;
  a sweep factor ``learner.kind``);
* the **learner**, a class built from the run configuration (``Cls(config)``; a learner
  that persists, ``Cls(config, state)``) that satisfies :class:`Learner`.

The trial loop (:class:`sins.agent.trial.TrialRun`, the batched engine's lanes, the Gym
policy, the robot) does the bookkeeping of control intervals itself
(:class:`sins.agent.intervals.IntervalBook`): it accumulates every body step's percept
in a :class:`~sins.agent.perception.Perceiver` of the kind the learner asks for
(:attr:`Learner.intervals`) and hands the learner each finished interval. A learner
never counts steps: it begins a trial, receives intervals and returns gains, and ends
the trial.

One registration (:func:`sins.learners.register`) makes a learner known everywhere
(docs/api.md, *Writing a learner*).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from sins.config.base import LearnerSettings

__all__ = [
    "IntervalSpec",
    "Learner",
    "LearnerSettings",
    "PersistentLearner",
    "ScoredLearner",
    "end_trial",
]

if TYPE_CHECKING:
    from sins.agent.avoid_past import DeadEnds
    from sins.agent.body import Percept
    from sins.agent.params import SchemaParams
    from sins.agent.perception import Perceiver


@dataclass(frozen=True)
class IntervalSpec:
    """What a learner perceives between its decisions: the trial loop accumulates every
    body step in a :class:`~sins.agent.perception.Perceiver` of this kind and hands it to
    :meth:`Learner.end_interval` every ``seconds`` of body time."""

    seconds: float
    """The control interval (s of body time; a whole number of body steps, at least one)."""
    representation: Literal["high", "low"] = "high"
    """The perception inputs (paper 4.1): high- or low-level."""
    obstacle_radius: float = 2.0
    """Obstacle-Density counts echoes closer than this (m; high-level inputs)."""

    def steps(self, dt: float) -> int:
        """Body steps of ``dt`` seconds per interval."""
        return max(1, round(self.seconds / dt))


@runtime_checkable
class Learner(Protocol):
    """What sets the navigator's gains. The loop calls :meth:`begin_trial` once, then
    :meth:`end_interval` at the end of every control interval (never, when
    :attr:`intervals` is ``None``: the gains stay as :meth:`begin_trial` set them), then
    :meth:`end_trial`."""

    kind: str
    """The registered name (``sins``, ``momentum``, ``fixed``, …): ``trials.csv``'s ``mode``."""

    @property
    def intervals(self) -> IntervalSpec | None:
        """What the learner perceives between decisions; ``None``: it never decides
        within a trial."""
        ...

    @property
    def experience(self) -> int:
        """Trials of experience it holds (the next trial's random stream counts from it:
        0 for a learner that keeps nothing across invocations)."""
        ...

    def begin_trial(
        self,
        goal: NDArray[np.float64],
        start: Percept,
        v_max: float,
        rng: np.random.Generator,
    ) -> SchemaParams:
        """A trial towards ``goal`` (m, the body's frame) begins with the first percept
        ``start``, the body's speed limit ``v_max`` (m/s) and the learner's random
        stream ``rng``; returns the gains of its first steps."""
        ...

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """The control interval ``interval`` holds is over, closed by ``percept``
        (already added to it); returns the gains of the next interval. The loop begins
        the next interval afterwards: a learner must not reset ``interval``."""
        ...

    def end_trial(self, reached: bool) -> None:
        """The trial is over (``reached``: at the goal). Loops call it through
        :func:`end_trial`, which tells a :class:`ScoredLearner` the trial's time first."""
        ...

    def dead_ends(self, place: str) -> DeadEnds | None:
        """What the navigator's avoid-past memory keeps between this learner's trials at
        ``place`` (:func:`sins.agent.trials.dead_end_place`), when the configuration
        keeps dead ends: the same object every trial, updated by each; ``None``: each
        trial begins with an empty memory (a learner that learns nothing)."""
        ...


@runtime_checkable
class PersistentLearner(Learner, Protocol):
    """A learner whose state lives in a file between invocations (``sins run
    --library``, ``sins robot --library``): built from it with ``Cls(config, state)``
    where ``state`` is what its registry entry's ``state`` function read
    (:meth:`sins.learners.LearnerEntry.load_state`)."""

    def save(self, path: Path) -> None:
        """Write the state to ``path`` atomically."""
        ...

    def snapshot(self) -> bytes:
        """The state as bytes, taken after every trial of a sweep (its checkpoint) and
        read back by its registry entry's ``restore`` function."""
        ...


@runtime_checkable
class ScoredLearner(Learner, Protocol):
    """A learner that learns from each whole trial's time (a black-box tuner,
    :mod:`sins.tuners`): the loop calls :meth:`score_trial` just before
    :meth:`~Learner.end_trial`."""

    def score_trial(self, time: float, reached: bool) -> None:
        """The trial took ``time`` s of body time (the time limit when it did not
        ``reached`` the goal)."""
        ...


def end_trial(learner: Learner, reached: bool, time: float) -> None:
    """End ``learner``'s trial as every loop does: its time first to a
    :class:`ScoredLearner`, then :meth:`Learner.end_trial`."""
    score = getattr(learner, "score_trial", None)
    if score is not None:
        score(time, reached)
    learner.end_trial(reached)
