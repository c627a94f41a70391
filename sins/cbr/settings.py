"""The SINS learner's settings: the ``learner:`` section with ``kind: sins`` (paper 4;
docs/design.md). The paper's constants are the defaults where it gives them; where the
project chose otherwise on its development worlds the choice and its benchmark are named
(``--config paper`` writes the paper's rules out in full)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from sins.config.base import LearnerSettings
from sins.config.limits import MAX_LIBRARY_MEMORY

K = 4
"""The four schema parameters a case recommends (``sins.agent.params.PARAM_NAMES``)."""


class SinsSettings(LearnerSettings):
    """Continuous case-based reasoning over the reactive navigator (paper Algorithm 1)."""

    kind: Literal["sins"] = "sins"
    max_cases: int = Field(20, ge=1, le=10_000)
    """C: the most cases the library holds (paper 5.2: a factor of study 1)."""
    max_case_size: int = Field(10, ge=2, le=1000)
    """S: the most associations one case holds (study 1's other factor)."""
    representation: Literal["high", "low"] = "high"
    """The perception inputs (paper 4.1; study 2)."""
    adaptation: Literal["stochastic", "select-best"] = "stochastic"
    """How explored outputs are chosen from the expected rewards (paper 4.4; study 2)."""
    reward: Literal["external", "none"] = "external"
    """``none``: every outcome reinforces, the paper's no-reward control (5.6)."""
    control_interval: float = Field(1.0, gt=0.0, le=3600.0)
    """T, seconds of robot time between CBR cycles."""
    history_depth: int = Field(20, ge=2, le=1000)
    """How many associations the environment history E holds."""
    alpha: float = Field(0.5, ge=0.0, le=1e6)
    """ρ's weight of a collision (paper 4.3)."""
    beta: float = Field(1.0, ge=0.0, le=1e6)
    """ρ's weight of the shortfall of speed towards the goal (paper 4.3)."""
    learning_rate: float = Field(0.9, gt=0.0, le=1.0)
    """λ of reinforcement."""
    temperature: float = Field(0.1, gt=0.0, le=1e6)
    """Boltzmann temperature of stochastic exploration (the paper's bare exp(R) is 1.0)."""
    reward_bins: int = Field(8, ge=2, le=100)
    """Bins over each parameter's range in a case's expected-reward table."""
    reward_prior: float = Field(1.0, ge=0.0, le=1.0)
    """Initial expected reward of every bin. 1.0 (optimistic: a value not yet tried looks
    as good as the best outcome, so exploration tries it); the paper's reading is 0.5."""
    reward_rate: float = Field(0.3, gt=0.0, le=1.0)
    """Step size of the expected-reward update R ← R + rate·(r − R)."""
    good_threshold: float = Field(0.5, ge=0.0, le=1.0)
    """An interval is good when there was no collision and ρ is at most this (the reward
    1 − ρ at least 1 − threshold)."""
    stuck_window: int = Field(10, ge=0, le=1000)
    """Intervals over which the robot counts as stuck when its best distance to the goal
    has hardly improved (``sins.cbr.outcome.Stuck``); while stuck, intervals are judged
    by their speed away from where it got stuck instead of towards the goal. 0: never
    (the paper's rule, ``--config paper``); the default 10 was chosen on the development
    trap worlds (docs/design.md, "Escaping traps")."""
    obstacle_density_radius: float = Field(2.0, gt=0.0, le=100.0)
    """Obstacle-Density counts echoes closer than this (m)."""
    exploration: Literal["case", "trial"] = "trial"
    """Where explored outputs go after a bad interval: ``case`` — into the case at once
    (paper 4.4), to be used the next time the case recommends that position; ``trial``
    — installed for the next interval only, and written into the case only if that
    interval's outcome is good (a failed trial leaves the case as it was)."""
    commit: Literal["good", "better"] = "good"
    """With ``exploration: trial``: outputs on trial replace the case's when the outcome
    is good (``good``), or only when their reward also beats the expected reward of the
    case's own outputs (``better``; the ``cautious`` preset)."""
    explore_after: int = Field(1, ge=1, le=100)
    """Consecutive bad intervals of one case before it explores (1: every bad one)."""
    momentum: Literal["off", "steady", "ballooning", "squeezing"] = "off"
    """Learning Momentum's step inside the cases (not in the paper; docs/design.md,
    *Learning Momentum's step in the cases*): ``off`` — a case's outputs move only by
    reinforcement and exploration (paper 4.4); a strategy's name — every interval the
    gains installed are the matched case's outputs (or those on trial) plus one draw from
    that strategy's delta table (:mod:`sins.momentum.rules`) for the situation of the
    interval just over, and a good interval reinforces the case towards the gains used,
    so the case keeps where the steps took it. The situation is read as Learning
    Momentum's default settings read it, from SINS' own inputs."""
    momentum_sum: Literal["one", "case"] = "one"
    """With ``momentum``: how its steps add up. ``one`` — each interval's gains are the
    case's outputs plus one step; ``case`` — plus the sum of the steps taken while the
    same case has stayed matched (clipped to ±1 of each range), from zero again when
    another case is matched and at every trial start, as Learning Momentum's gains
    move by summed steps."""
    new_case_outputs: Literal["random", "current"] = "random"
    """What a new case's second association recommends: uniformly random outputs (paper
    2.2), or the outputs in use when it was created."""
    memory: Literal["learn", "reset", "frozen"] = "learn"
    """What the library carries from trial to trial: ``learn`` — everything (the full
    learner); ``reset`` — nothing, the library is emptied at every trial start
    (within-trial adaptation only); ``frozen`` — it learns for the first
    ``freeze_after`` trials of experience, then only retrieves and adapts."""
    freeze_after: int = Field(0, ge=0, le=1_000_000)
    """With ``memory: frozen``: trials of experience after which learning stops."""

    @model_validator(mode="after")
    def _sizes(self) -> SinsSettings:
        need = library_memory(self)
        if need > MAX_LIBRARY_MEMORY:
            raise ValueError(
                f"a library of max_cases {self.max_cases} × max_case_size "
                f"{self.max_case_size} with {self.reward_bins} reward bins needs "
                f"{need / 2**20:.0f} MiB, more than the {MAX_LIBRARY_MEMORY // 2**20} MiB limit"
            )
        return self


def library_memory(settings: SinsSettings) -> int:
    """Bytes of a case library's arrays at capacity (``sins.cbr.library.CaseLibrary``):
    cases ``(C, S, 8)``, seven per-case statistics, rewards ``(C, 1, 4, bins)``, float64."""
    per_case = settings.max_case_size * 8 + 7 + K * settings.reward_bins
    return 8 * settings.max_cases * per_case
