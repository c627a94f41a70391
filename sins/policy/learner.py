"""The two offline learners as :class:`~sins.agent.contract.Learner`\\ s of the navigator:
``policy`` (σ(W·x + b) every control interval) and ``tuned`` (σ(b) every step).

Both read the file their settings name (``learner.policy``; :mod:`sins.policy.file`) when
built, refusing a file of the other kind or of other gain ranges, and learn nothing: every
trial depends on its seed alone, and they keep no dead ends (as fixed gains). Without a
file the gains stay at ``config.params``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Percept
from sins.agent.contract import IntervalSpec
from sins.agent.params import SchemaParams
from sins.agent.perception import Perceiver
from sins.config import SinsConfig
from sins.learners.fixed import FixedGains
from sins.policy.file import PolicyFile, check_ranges, load_policy
from sins.policy.settings import PolicySettings, TunedSettings


def _policy_for(config: SinsConfig, kind: str) -> PolicyFile | None:
    """The file ``config.learner.policy`` names, of ``kind`` and ``config``'s ranges."""
    settings = config.learner
    assert isinstance(settings, PolicySettings | TunedSettings)
    if settings.policy is None:
        return None
    policy = load_policy(Path(settings.policy), kind)
    check_ranges(policy, config, settings.policy)
    return policy


def _params(values: NDArray[np.float64]) -> SchemaParams:
    return SchemaParams(*values.tolist())


class PolicyLearner:
    """A situation-dependent policy found offline (``learner: {kind: policy, policy:
    FILE}``): every control interval of the file's task the gains are σ(W·x + b) of the
    interval's inputs x, over the gains' ranges. A trial's first gains are those of its
    first percept's inputs (no motion yet), as the vector env's first observation
    gives them during the search, so a trial here is an episode there."""

    kind = "policy"
    experience = 0
    """A policy holds no experience: every run of trials starts at experience 1."""

    def __init__(self, config: SinsConfig | None = None) -> None:
        from sins.learners import with_learner

        self.config = with_learner(config if config is not None else SinsConfig(), self.kind)
        self.policy = _policy_for(self.config, "linear")
        """The policy (``None``: no file, the gains stay at ``config.params``)."""
        self._params = self.config.params.to_params()
        self.intervals: IntervalSpec | None = None if self.policy is None else self.policy.task

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        """The gains for the inputs of the first percept ``start`` alone."""
        if self.policy is None:
            return self._params
        task = self.policy.task
        # the vector env's first observation: one percept added to a fresh interval (its
        # time step only scales motion, and there is none yet)
        first = Perceiver(task.representation, v_max, 1.0, task.obstacle_radius)
        first.reset(start.pose[:2], goal)
        first.add(start, 0)
        return _params(self.policy.gains(first.inputs()))

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """The gains of the next interval: σ(W·x + b) of this one's inputs."""
        if self.policy is None:
            return self._params
        return _params(self.policy.gains(interval.inputs()))

    def end_trial(self, reached: bool) -> None:
        """Nothing is learnt."""
        return None

    def dead_ends(self, place: str) -> DeadEnds | None:
        """``None``: the policy keeps nothing between trials, not even the dead ends."""
        return None


class TunedGains(FixedGains):
    """Fixed gains found offline (``learner: {kind: tuned, policy: FILE}``, a file
    ``sins policy train --kind fixed`` wrote): :class:`~sins.learners.fixed.FixedGains`
    at σ(b) instead of ``config.params`` — every step of every trial, nothing learnt,
    no dead ends kept."""

    kind = "tuned"

    def __init__(self, config: SinsConfig | None = None) -> None:
        super().__init__(config)
        self.policy = _policy_for(self.config, "fixed")
        """The file's gains (``None``: no file, the gains are ``config.params``)."""
        if self.policy is not None:
            self.params = _params(self.policy.gains(np.zeros(self.policy.weights.shape[1])))
