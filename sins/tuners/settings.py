"""The tuners' settings: the ``learner:`` section with ``kind: tpe`` or ``kind: cmaes``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from sins.config.base import LearnerSettings


class TpeSettings(LearnerSettings):
    """Optuna's TPE over the four gains (each within ``ranges``), one setting per trial."""

    kind: Literal["tpe"] = "tpe"
    startup_trials: int = Field(5, ge=1, le=1000)
    """Trials before TPE models the times — the first at ``params``, the rest random
    (Optuna's ``n_startup_trials``; its default, 10, is a third of a 30-trial run)."""
    candidates: int = Field(24, ge=1, le=10_000)
    """Candidates TPE draws and ranks for each proposal (Optuna's ``n_ei_candidates``)."""


class CmaesSettings(LearnerSettings):
    """CMA-ES over the four gains normalised to [0, 1] by ``ranges``, starting at ``params``;
    one candidate per trial, a generation every ``population`` trials."""

    kind: Literal["cmaes"] = "cmaes"
    sigma: float = Field(0.25, gt=0.0, le=1.0)
    """The initial step size, as a fraction of each gain's range."""
    population: int = Field(8, ge=2, le=1000)
    """Candidates per generation (λ; cma's default for four variables, 4 + ⌊3 ln 4⌋ = 8)."""
