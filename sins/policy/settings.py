"""The ``learner:`` sections of the two offline learners: ``kind: policy`` and ``kind: tuned``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from sins.config.base import LearnerSettings

MAX_PATH_CHARS = 4096
"""Longest policy file name a configuration may hold."""


class PolicySettings(LearnerSettings):
    """A situation-dependent policy found offline: gains = σ(W·x + b) every control
    interval on the SINS inputs x (docs/policy.md)."""

    kind: Literal["policy"] = "policy"
    policy: str | None = Field(None, min_length=1, max_length=MAX_PATH_CHARS)
    """The policy file (.npz) ``sins policy train`` wrote (a path from the current directory;
    ``sins run --policy FILE`` sets it); none: the gains stay at ``params``."""


class TunedSettings(LearnerSettings):
    """Fixed gains found offline: σ(b) every step of every trial (``sins policy train
    --kind fixed``; docs/policy.md)."""

    kind: Literal["tuned"] = "tuned"
    policy: str | None = Field(None, min_length=1, max_length=MAX_PATH_CHARS)
    """The file of fixed gains (.npz) ``sins policy train --kind fixed`` wrote (``sins run
    --policy FILE`` sets it); none: the gains stay at ``params``."""
