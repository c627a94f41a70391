"""Learning Momentum's settings: the ``learner:`` section with ``kind: momentum``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from sins.config.base import LearnerSettings


class MomentumSettings(LearnerSettings):
    """Learning Momentum (Clark, Arkin & Ram 1992; Lee & Arkin 2001): the gains move a
    little every control interval by the situation the robot is in (docs/design.md,
    *Learning Momentum*)."""

    kind: Literal["momentum"] = "momentum"
    strategy: Literal["ballooning", "squeezing", "steady"] = "ballooning"
    """What the robot does when it makes no progress among obstacles: push them away
    (``ballooning``: obstacle gain up, out of a box canyon) or mind them less
    (``squeezing``: obstacle gain down, between close obstacles); ``steady`` is
    ballooning with a progress that leaves the obstacle gain and the noise persistence
    alone (not in the sources; docs/design.md). Each strategy is one delta table
    (:mod:`sins.momentum.rules`)."""
    control_interval: float = Field(1.0, gt=0.0, le=3600.0)
    """Seconds of robot time between adjustments."""
    movement_threshold: float = Field(0.1, ge=0.0, le=1.0)
    """No movement: net displacement over the interval below this fraction of ``v_max · T``."""
    progress_threshold: float = Field(0.1, ge=-1.0, le=1.0)
    """Progress: distance to the goal reduced by more than this fraction of ``v_max · T``."""
    obstacle_radius: float = Field(1.5, gt=0.0, le=100.0)
    """An echo closer than this is an obstacle near (m; the default sphere of influence)."""
    obstacle_threshold: float = Field(0.0, ge=0.0, lt=1.0)
    """Obstacles are near when the interval's mean fraction of echoes closer than
    ``obstacle_radius`` exceeds this (0: any echo in any step)."""
