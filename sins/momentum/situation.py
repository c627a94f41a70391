"""Situation identification of Learning Momentum (Clark, Arkin & Ram 1992; Lee & Arkin
2001): what one control interval of motion says about how the robot is doing."""

from __future__ import annotations

from enum import Enum

from sins.agent.perception import Perceiver
from sins.momentum.settings import MomentumSettings


class Situation(Enum):
    """The four situations, in the order they are tested."""

    NO_MOVEMENT = "no_movement"
    """Hardly moved at all (stalled against something, or balanced between forces)."""
    PROGRESS = "progress"
    """Got closer to the goal."""
    BLOCKED = "blocked"
    """Moved without getting closer, with obstacles near."""
    OPEN = "open"
    """Moved without getting closer, with no obstacle near."""


def identify(
    movement: float, progress: float, obstacles: float, config: MomentumSettings
) -> Situation:
    """The situation of an interval.

    ``movement`` is the net displacement over the interval and ``progress`` the reduction
    of the distance to the goal, both as fractions of ``v_max · T`` (``movement`` in
    [0, 1], ``progress`` in [-1, 1]); ``obstacles`` the mean fraction of echoes closer
    than ``config.obstacle_radius``. No movement is tested first: a robot that did not
    move made no progress either.
    """
    if movement < config.movement_threshold:
        return Situation.NO_MOVEMENT
    if progress > config.progress_threshold:
        return Situation.PROGRESS
    if obstacles > config.obstacle_threshold:
        return Situation.BLOCKED
    return Situation.OPEN


def interval_situation(perceiver: Perceiver, config: MomentumSettings) -> Situation:
    """The situation of the interval ``perceiver`` holds (high-level representation:
    Obstacle-Density counts echoes within ``config.obstacle_radius``)."""
    density, _, movement, towards = perceiver.inputs().tolist()
    return identify(movement, 2.0 * towards - 1.0, density, config)
