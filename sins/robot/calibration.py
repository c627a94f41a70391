"""Calibration of a Create 2 for SINS: where its sensors look and what their signals mean.

A YAML file (``sins robot --calibration FILE``) overrides any of the defaults below; keys
not listed here are rejected with the file, the key and a suggestion. Every field has a
unit in its name. The defaults (``sins robot calibration`` prints them)::

    version: 1
    robot_radius_m: 0.174        # half the Create 2's 348 mm diameter
    max_range_m: 0.15            # what a light-bump sensor can see, from the robot's edge
    light_bump:
      # bearings of the six light-bump sensors, left to right (packets 46..51), degrees
      # from straight ahead, counter-clockwise (left) positive
      bearings_deg: [65.0, 38.0, 12.0, -12.0, -38.0, -65.0]
      # raw signal (0..4095) -> clearance (m); signals strictly increasing, ranges
      # strictly decreasing. Below the first signal nothing is seen (max_range_m);
      # the default follows signal = 0.3 / range**2.
      signal_to_range:
        - [13, 0.15]
        - [19, 0.125]
        - [30, 0.10]
        - [53, 0.075]
        - [120, 0.05]
        - [333, 0.03]
        - [750, 0.02]
        - [3000, 0.01]
    bumpers:
      # bearings at which a pressed left / right bumper half reports range 0, degrees
      bearings_deg: [35.0, -35.0]
    odometry:
      ticks_per_rev: 508.8
      wheel_diameter_m: 0.072
      wheelbase_m: 0.235

To calibrate ``signal_to_range`` on a real robot, stand a matt white board at known
distances in front of each sensor and note the signals (``docs/robot.md``).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import Field, field_validator, model_validator

from sins.config import MAX_ROBOT_RADIUS, Frozen, parse_model, read_yaml

CALIBRATION_VERSION = 1


class LightBumpCalibration(Frozen):
    """The six infrared light-bump sensors (packets 46–51, left to right)."""

    bearings_deg: tuple[float, float, float, float, float, float] = (
        65.0,
        38.0,
        12.0,
        -12.0,
        -38.0,
        -65.0,
    )
    signal_to_range: tuple[tuple[float, float], ...] = (
        (13.0, 0.15),
        (19.0, 0.125),
        (30.0, 0.10),
        (53.0, 0.075),
        (120.0, 0.05),
        (333.0, 0.03),
        (750.0, 0.02),
        (3000.0, 0.01),
    )

    @field_validator("bearings_deg")
    @classmethod
    def _bearings_in_range(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not -180.0 <= b <= 180.0 for b in v):
            raise ValueError("bearings must be within -180..180 degrees")
        return v

    @field_validator("signal_to_range")
    @classmethod
    def _monotone(cls, v: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        if len(v) < 2:
            raise ValueError("needs at least two [signal, range_m] points")
        signals = [s for s, _ in v]
        ranges = [r for _, r in v]
        if any(not 0 <= s <= 4095 for s in signals):
            raise ValueError("signals must be within 0..4095")
        if any(b <= a for a, b in itertools.pairwise(signals)):
            raise ValueError("signals must be strictly increasing")
        if any(b >= a for a, b in itertools.pairwise(ranges)):
            raise ValueError("ranges must be strictly decreasing")
        if ranges[-1] < 0:
            raise ValueError("ranges must be >= 0")
        return v


class BumperCalibration(Frozen):
    """The two halves of the mechanical bumper (packet 7), left then right."""

    bearings_deg: tuple[float, float] = (35.0, -35.0)

    @field_validator("bearings_deg")
    @classmethod
    def _bearings_in_range(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not -180.0 <= b <= 180.0 for b in v):
            raise ValueError("bearings must be within -180..180 degrees")
        return v


class OdometryCalibration(Frozen):
    """Drive geometry for dead reckoning from encoder counts."""

    ticks_per_rev: float = Field(default=508.8, gt=0, le=1e6)
    wheel_diameter_m: float = Field(default=0.072, gt=0, le=1.0)
    wheelbase_m: float = Field(default=0.235, gt=0, le=2.0)


class Calibration(Frozen):
    """Everything ``sins.robot`` needs to know about one particular robot."""

    version: int = CALIBRATION_VERSION
    robot_radius_m: float = Field(default=0.174, gt=0, le=MAX_ROBOT_RADIUS)
    max_range_m: float = Field(default=0.15, gt=0, le=10.0)
    light_bump: LightBumpCalibration = LightBumpCalibration()
    bumpers: BumperCalibration = BumperCalibration()
    odometry: OdometryCalibration = OdometryCalibration()

    @field_validator("version")
    @classmethod
    def _known_version(cls, v: int) -> int:
        if v != CALIBRATION_VERSION:
            raise ValueError(
                f"unsupported calibration version {v} (expected {CALIBRATION_VERSION})"
            )
        return v

    @model_validator(mode="after")
    def _table_within_range(self) -> Calibration:
        if self.light_bump.signal_to_range[0][1] > self.max_range_m:
            raise ValueError("light_bump.signal_to_range reaches beyond max_range_m")
        return self

    # --- derived arrays ------------------------------------------------------------------

    @property
    def n_sensors(self) -> int:
        """``S``: six light-bump sensors then two bumper halves."""
        return 8

    def relative_bearings(self) -> NDArray[np.float64]:
        """``(8,)`` sensor bearings relative to the heading, radians: six light bumps (left
        to right), then the left and right bumper."""
        deg = (*self.light_bump.bearings_deg, *self.bumpers.bearings_deg)
        return np.radians(np.array(deg, dtype=np.float64))

    def signals_to_ranges(self, signals: NDArray[np.float64]) -> NDArray[np.float64]:
        """Clearances (m) for raw light-bump signals ``(..., 6)``; ``max_range_m`` when weak."""
        table = np.array(self.light_bump.signal_to_range, dtype=np.float64)
        ranges = np.interp(
            np.asarray(signals, dtype=np.float64), table[:, 0], table[:, 1], left=self.max_range_m
        )
        return np.minimum(ranges, self.max_range_m)

    def ranges_to_signals(self, ranges: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse of :meth:`signals_to_ranges` (for the emulator): raw signal per clearance;
        0 beyond the table's longest range."""
        table = np.array(self.light_bump.signal_to_range, dtype=np.float64)
        return np.interp(
            np.asarray(ranges, dtype=np.float64),
            table[::-1, 1],
            table[::-1, 0],
            right=0.0,
        )


def default_calibration() -> Calibration:
    """The documented defaults."""
    return Calibration()


def dump_calibration(cal: Calibration) -> str:
    """YAML text of ``cal`` (loadable by :func:`load_calibration`)."""
    data = cal.model_dump(mode="json")
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def parse_calibration(data: Any, source: str = "calibration") -> Calibration:
    """Validate already-loaded YAML data; raise ``InputError`` naming ``source`` and the key."""
    return parse_model(Calibration, data, source)


def load_calibration(path: str | Path | None) -> Calibration:
    """Read a calibration YAML file (safe loader); ``None`` gives the defaults.

    Raises:
        InputError: a missing or malformed file, an unknown key (with a suggestion) or a
            bad value, in one line naming the file and the key.
    """
    if path is None:
        return default_calibration()
    p = Path(path)
    return parse_calibration(read_yaml(p), str(p))
