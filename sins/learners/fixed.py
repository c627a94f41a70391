"""Fixed gains: the non-learning navigator (``learner: {kind: fixed}``; the paper's Fig. 1
without its CBR box). The motor schemas run at the configuration's ``params`` every step
of every trial; nothing is learnt, not even the dead ends the avoid-past memory could
keep (``sins run --learner fixed`` is the baseline every learner is measured against)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from sins.agent.contract import IntervalSpec
from sins.agent.params import SchemaParams
from sins.config.base import LearnerSettings

if TYPE_CHECKING:
    from sins.agent.avoid_past import DeadEnds
    from sins.agent.body import Percept
    from sins.agent.perception import Perceiver
    from sins.config.schema import SinsConfig


class FixedSettings(LearnerSettings):
    """Fixed gains have no settings: their gains are the configuration's ``params``."""

    kind: Literal["fixed"] = "fixed"


class FixedGains:
    """The motor schemas at ``config.params`` every step (a :class:`sins.learners.Learner`
    that never decides). ``params`` may be set between trials, or between steps by an
    outside policy (``sins.gym``)."""

    kind = "fixed"
    intervals: IntervalSpec | None = None
    experience = 0
    """Fixed gains hold no experience: every run of trials starts at experience 1."""

    def __init__(self, config: SinsConfig | None = None) -> None:
        from sins.config.schema import SinsConfig
        from sins.learners import with_learner

        self.config = with_learner(config if config is not None else SinsConfig(), self.kind)
        """The configuration, its learner fixed gains (``learner: {kind: fixed}``)."""
        self.params = self.config.params.to_params()
        """The gains of every step (``config.params``)."""

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        """The gains of every step of the trial: :attr:`params`."""
        return self.params

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """Never called (no :attr:`intervals`); the gains stay :attr:`params`."""
        return self.params

    def end_trial(self, reached: bool) -> None:
        """Nothing is learnt."""
        return None

    def dead_ends(self, place: str) -> DeadEnds | None:
        """``None``: fixed gains keep nothing, not even the dead ends."""
        return None
