"""The reactive navigator: AuRA motor schemas (paper 3.1; Arkin 1989; docs/design.md).

Three schemas each give a 2-D vector in units of ``v_max``; the robot follows their sum,
its length clipped to 1, times ``v_max``:

* ``avoid_obstacles`` — every sonar echo is an obstacle point at clearance ``d``:
  magnitude 0 beyond the sphere of influence ``s``, ``G_o (s - d) / (s - m)`` between the
  safety margin ``m`` and ``s``, and ``margin_magnitude`` (a "very large" value that does
  not scale with the gain — a reflex) inside the margin; direction away from the echo.
  Echoes combine by ``aggregation``: ``sum`` or ``max``.
* ``move_to_goal`` — ``G_g`` times the unit vector towards the goal.
* ``noise`` — ``G_n`` times a random unit vector, redrawn every ``P_n`` steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sins.body import Percept
from sins.config import NavigatorConfig
from sins.params import SchemaParams


def away_vectors(bearings: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit vectors ``(S, 2)`` pointing away from each bearing."""
    return np.stack([-np.cos(bearings), -np.sin(bearings)], axis=1)


def avoid_obstacles(
    ranges: NDArray[np.float64],
    bearings: NDArray[np.float64],
    gain: float,
    sphere: float,
    margin: float,
    margin_magnitude: float,
    aggregation: str = "sum",
    away: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """AVOID-STATIC-OBSTACLE vector ``(2,)`` from echoes at clearances ``ranges`` ``(S,)``
    (m) in directions ``bearings`` ``(S,)`` (rad). ``away`` may pass precomputed
    ``away_vectors(bearings)``."""
    magnitude = np.where(
        ranges <= margin,
        margin_magnitude,
        np.maximum(sphere - ranges, 0.0) * (gain / (sphere - margin)),
    )
    if away is None:
        away = away_vectors(bearings)
    if aggregation == "max":
        i = int(np.argmax(magnitude))
        return away[i] * magnitude[i]
    return magnitude @ away


def move_to_goal(
    position: NDArray[np.float64], goal: NDArray[np.float64], gain: float
) -> NDArray[np.float64]:
    """MOVE-TO-GOAL vector ``(2,)``: ``gain`` times the unit vector towards ``goal``."""
    dx, dy = float(goal[0] - position[0]), float(goal[1] - position[1])
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return np.zeros(2)
    return np.array([dx * gain / dist, dy * gain / dist])


def combine(vectors: tuple[NDArray[np.float64], ...], v_max: float) -> NDArray[np.float64]:
    """Sum schema vectors (each ``(2,)``), clip the length to 1, scale to m/s."""
    x = sum(float(v[0]) for v in vectors)
    y = sum(float(v[1]) for v in vectors)
    norm = math.hypot(x, y)
    scale = v_max / norm if norm > 1.0 else v_max
    return np.array([x * scale, y * scale])


@dataclass
class SchemaOutput:
    """One step of the navigator: the commanded velocity (m/s) and each schema's vector."""

    velocity: NDArray[np.float64]
    avoid: NDArray[np.float64]
    goal: NDArray[np.float64]
    noise: NDArray[np.float64]


class Navigator:
    """The three motor schemas with their state (the persistent noise direction)."""

    def __init__(self, config: NavigatorConfig, v_max: float, rng: np.random.Generator) -> None:
        self.config = config
        self.v_max = v_max
        self._rng = rng
        self._noise_dir = np.zeros(2)
        self._noise_age = 0
        self._bearings: NDArray[np.float64] | None = None
        self._away = np.zeros((0, 2))

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new trial with a new random stream."""
        self._rng = rng
        self._noise_age = 0

    def _noise(self, gain: float, persistence: float) -> NDArray[np.float64]:
        if self._noise_age <= 0:
            angle = float(self._rng.uniform(0.0, 2.0 * np.pi))
            self._noise_dir = np.array([math.cos(angle), math.sin(angle)])
            self._noise_age = max(1, round(persistence))
        self._noise_age -= 1
        return self._noise_dir * gain

    def step(
        self, percept: Percept, goal: NDArray[np.float64], params: SchemaParams
    ) -> SchemaOutput:
        """Schema vectors for one step, and the velocity to command."""
        cfg = self.config
        if percept.bearings is not self._bearings:  # a body's ring rarely changes
            self._bearings = percept.bearings
            self._away = away_vectors(percept.bearings)
        avoid = avoid_obstacles(
            percept.ranges,
            percept.bearings,
            params.obstacle_gain,
            cfg.sphere_of_influence,
            cfg.safety_margin,
            cfg.margin_magnitude,
            cfg.aggregation,
            self._away,
        )
        to_goal = move_to_goal(percept.pose[:2], goal, params.goal_gain)
        noise = self._noise(params.noise_gain, params.noise_persistence)
        velocity = combine((avoid, to_goal, noise), self.v_max)
        return SchemaOutput(velocity, avoid, to_goal, noise)
