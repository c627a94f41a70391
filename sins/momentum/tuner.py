"""Learning Momentum as a ``Tuner`` of the reactive navigator (``tuner: momentum``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from sins.agent.body import Body, Percept
from sins.agent.params import Scale, SchemaParams, clip_unit, denormalise, normalise
from sins.agent.perception import Perceiver
from sins.config import SinsConfig
from sins.momentum.rules import adjust, delta_table
from sins.momentum.situation import Situation, interval_situation

MODE = "momentum"
"""The ``mode`` column of Learning Momentum's trials."""


class MomentumTuner:
    """Learning Momentum: every ``momentum.control_interval`` the situation of the
    interval (:func:`~sins.momentum.situation.interval_situation`) moves the gains by a
    draw from its row of the delta table (:func:`~sins.momentum.rules.adjust`), within
    ``config.ranges``. Every trial starts from ``config.params``; nothing is kept between
    trials. ``on_adjust`` hears of every adjustment: the time (s), the situation and the
    new gains."""

    def __init__(self, config: SinsConfig) -> None:
        self.config = config
        self.momentum = config.momentum
        self.ranges = config.ranges.as_array()
        self.table = delta_table(config.momentum)
        self._scale = Scale(self.ranges)
        self._initial = normalise(config.params.to_params().as_array(), self.ranges)
        self._unit = self._initial.copy()
        self._params = SchemaParams.from_array(denormalise(self._unit, self.ranges))
        self._rng = np.random.default_rng(0)
        self._perceiver: Perceiver | None = None
        self._interval_steps = 1
        self._steps = 0
        self._contacts = 0
        self.counts: dict[Situation, int] = dict.fromkeys(Situation, 0)
        """How many intervals of each situation this tuner has seen (all trials)."""
        self.on_adjust: Callable[[float, Situation, SchemaParams], None] | None = None

    @property
    def gains(self) -> NDArray[np.float64]:
        """The gains in use, normalised ``(4,)``."""
        return self._unit.copy()

    def begin_trial(
        self, goal: NDArray[np.float64], body: Body, rng: np.random.Generator
    ) -> SchemaParams:
        self._rng = rng
        self._interval_steps = max(1, round(self.momentum.control_interval / body.dt))
        self._perceiver = Perceiver("high", body.v_max, body.dt, self.momentum.obstacle_radius)
        percept = body.sense()
        self._perceiver.reset(percept.pose[:2], goal)
        self._contacts = percept.contacts
        self._steps = 0
        self._set(self._initial)
        return self._params

    def observe(self, percept: Percept) -> SchemaParams:
        perceiver = self._perceiver
        assert perceiver is not None, "begin_trial first"
        if self._steps:
            perceiver.add(percept, percept.contacts - self._contacts)
            self._contacts = percept.contacts
            if self._steps % self._interval_steps == 0:
                self.end_interval(percept)
        self._steps += 1
        return self._params

    @property
    def interval_steps(self) -> int:
        """Body steps per adjustment interval (set by ``begin_trial``)."""
        return self._interval_steps

    @property
    def perceiver(self) -> Perceiver | None:
        """The current interval's perception (``None`` before the first trial)."""
        return self._perceiver

    def end_interval(self, percept: Percept) -> SchemaParams:
        """The interval ``percept`` closes is over, its step already added to
        :attr:`perceiver`: judge its situation, adjust the gains, begin the next one."""
        perceiver = self._perceiver
        assert perceiver is not None, "begin_trial first"
        situation = interval_situation(perceiver, self.momentum)
        self.counts[situation] += 1
        self._set(adjust(self._unit, self.table[situation], self._rng))
        if self.on_adjust is not None:
            self.on_adjust(percept.time, situation, self._params)
        perceiver.reset(percept.pose[:2], perceiver.goal)
        return self._params

    def end_trial(self, reached: bool) -> None:
        return None

    def _set(self, unit: NDArray[np.float64]) -> None:
        # On floats: the same operations as np.clip and denormalise, bit for bit, for a
        # fraction of their cost on four values (sins.agent.params.Scale)
        values = clip_unit(unit.tolist())
        self._unit = np.array(values)
        self._params = self._scale.params(values)
