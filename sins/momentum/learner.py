"""Learning Momentum as a :class:`~sins.agent.contract.Learner` of the reactive navigator
(``learner: {kind: momentum}``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Percept
from sins.agent.contract import IntervalSpec
from sins.agent.params import Scale, SchemaParams, clip_unit, denormalise, normalise
from sins.agent.perception import Perceiver
from sins.config import SinsConfig
from sins.momentum.rules import adjust, delta_table
from sins.momentum.settings import MomentumSettings
from sins.momentum.situation import Situation, interval_situation


class MomentumLearner:
    """Learning Momentum: every ``control_interval`` the situation of the interval
    (:func:`~sins.momentum.situation.interval_situation`) moves the gains by a draw from
    its row of the strategy's delta table (:func:`~sins.momentum.rules.adjust`), within
    ``config.ranges``. Every trial starts from ``config.params``; nothing is kept between
    trials but the dead ends of the avoid-past memory, for the trials of one run.
    ``on_adjust`` hears of every adjustment: the time (s), the situation and the new
    gains. Built from a configuration whose ``learner`` is Learning Momentum's settings
    (another learner's configuration gives its defaults)."""

    kind = "momentum"
    experience = 0
    """Learning Momentum holds no experience: every run of trials starts at experience 1."""

    def __init__(self, config: SinsConfig | None = None) -> None:
        from sins.learners import with_learner

        self.config = config = with_learner(config or SinsConfig(), self.kind)
        settings = config.learner
        assert isinstance(settings, MomentumSettings)
        self.settings = settings
        self.ranges = config.ranges.as_array()
        self.table = delta_table(settings.strategy)
        self.intervals = IntervalSpec(settings.control_interval, "high", settings.obstacle_radius)
        self._scale = Scale(self.ranges)
        self._initial = normalise(config.params.to_params().as_array(), self.ranges)
        self._unit = self._initial.copy()
        self._params = SchemaParams.from_array(denormalise(self._unit, self.ranges))
        self._rng = np.random.default_rng(0)
        self.counts: dict[Situation, int] = dict.fromkeys(Situation, 0)
        """How many intervals of each situation this learner has seen (all trials)."""
        self.on_adjust: Callable[[float, Situation, SchemaParams], None] | None = None

    @property
    def gains(self) -> NDArray[np.float64]:
        """The gains in use, normalised ``(4,)``."""
        return self._unit.copy()

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        """A trial begins from ``config.params``; ``rng`` draws its adjustments."""
        self._rng = rng
        self._set(self._initial)
        return self._params

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """The interval ``interval`` holds, closed by ``percept``, is over: judge its
        situation and adjust the gains."""
        situation = interval_situation(interval, self.settings)
        self.counts[situation] += 1
        self._set(adjust(self._unit, self.table[situation], self._rng))
        if self.on_adjust is not None:
            self.on_adjust(percept.time, situation, self._params)
        return self._params

    def end_trial(self, reached: bool) -> None:
        """Nothing to keep: every trial starts from ``config.params``."""
        return None

    def dead_ends(self, place: str) -> DeadEnds | None:
        """New dead ends, for the trials of one run (``sins.agent.trials.iter_trials``
        asks once): Learning Momentum holds no experience, so a run's trials replay
        from their seed alone, whatever ran before."""
        return DeadEnds()

    def _set(self, unit: NDArray[np.float64]) -> None:
        # On floats: the same operations as np.clip and denormalise, bit for bit, for a
        # fraction of their cost on four values (sins.agent.params.Scale)
        values = clip_unit(unit.tolist())
        self._unit = np.array(values)
        self._params = self._scale.params(values)
