"""The ``Body`` protocol: what the agent needs from a robot, simulated or real.

The agent and the CBR code only ever see this. ``sins.sim.simbody.SimBody`` implements it on
pymunk; ``sins.robot`` implements it over a serial iRobot Create 2.

Conventions (SI units, odometry frame = the frame the robot started in, or the world
frame in simulation): angles in radians, counter-clockwise from +x.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


class Percept(NamedTuple):
    """One reading of the robot's sensors.

    Attributes:
        time: body clock, seconds since the trial began.
        pose: ``(3,)`` odometry estimate ``x, y`` (m) and heading (rad).
        ranges: ``(S,)`` clearance from the robot's surface to the nearest echo along each
            range sensor, metres, capped at the sensor's maximum range (``max_range``
            means "nothing seen").
        bearings: ``(S,)`` absolute direction of each range sensor in the odometry frame.
        max_range: the sensor's maximum range, metres.
        contacts: cumulative number of collision events (bumps) since the trial began.
    """

    time: float
    pose: NDArray[np.float64]
    ranges: NDArray[np.float64]
    bearings: NDArray[np.float64]
    max_range: float
    contacts: int


@runtime_checkable
class Body(Protocol):
    """A robot the agent can drive, one fixed step at a time."""

    @property
    def dt(self) -> float:
        """Length of one control step, seconds."""
        ...

    @property
    def radius(self) -> float:
        """Robot radius, metres."""
        ...

    @property
    def v_max(self) -> float:
        """Maximum speed the navigator may command, m/s."""
        ...

    def sense(self) -> Percept:
        """Read the sensors now."""
        ...

    def act(self, velocity: NDArray[np.float64]) -> None:
        """Command a velocity ``(2,)`` (m/s, odometry frame) and advance one step."""
        ...

    def clock(self) -> float:
        """Seconds since the trial began, on the body's clock."""
        ...

    def stop(self) -> None:
        """Stop moving (end of trial, or an emergency)."""
        ...
