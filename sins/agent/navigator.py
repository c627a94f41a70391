"""The reactive navigator: AuRA motor schemas (paper 3.1; Arkin 1989; docs/design.md).

The schemas each give a 2-D vector in units of ``v_max``; the robot follows their sum,
its length clipped to 1, times ``v_max``:

* ``avoid_obstacles`` — every sonar echo is an obstacle point at clearance ``d``:
  magnitude 0 beyond the sphere of influence ``s``, ``G_o (s - d) / (s - m)`` between the
  safety margin ``m`` and ``s``, and ``margin_magnitude`` (a "very large" value that does
  not scale with the gain — a reflex) inside the margin; direction away from the echo.
  The echoes' vectors are summed (AuRA/MissionLab style: a wall seen by several
  transducers repels more).
* ``move_to_goal`` — ``G_g`` times the unit vector towards the goal.
* ``noise`` — ``G_n`` times a random unit vector, redrawn every ``P_n`` steps.
* ``avoid_past`` (not in the paper; Balch & Arkin 1993; off in ``--config paper``) —
  away from where the robot has spent time this trial
  (:class:`~sins.agent.avoid_past.PastMemory`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds, PastMemory
from sins.agent.body import Percept
from sins.agent.params import SchemaParams
from sins.config import NavigatorConfig


def away_vectors(bearings: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit vectors ``(S, 2)`` pointing away from each bearing."""
    return np.ascontiguousarray(np.stack([-np.cos(bearings), -np.sin(bearings)], axis=1))


# The schemas' arithmetic, compiled without fastmath: IEEE operations in a fixed order
# (sums in sensor order, no BLAS), so a robot's numbers are the same on any CPU and in a
# batch of any size. `schemas` runs them for a batch; the public functions below call them
# for one robot (an inlined njit function is callable from Python as it stands).


@numba.njit(cache=True, inline="always")
def _avoid(
    ranges: NDArray[np.float64],
    away: NDArray[np.float64],
    gain: float,
    sphere: float,
    margin: float,
    margin_magnitude: float,
) -> tuple[float, float]:  # pragma: no cover - compiled
    scale = gain / (sphere - margin)
    x = y = 0.0
    for s in range(ranges.shape[0]):
        r = ranges[s]
        m = margin_magnitude if r <= margin else max(sphere - r, 0.0) * scale
        x += m * away[s, 0]
        y += m * away[s, 1]
    return x, y


@numba.njit(cache=True, inline="always")
def _to_goal(px: float, py: float, gx: float, gy: float, gain: float) -> tuple[float, float]:
    dx, dy = gx - px, gy - py
    dist = math.sqrt(dx * dx + dy * dy)
    if dist < 1e-9:
        return 0.0, 0.0
    return dx * gain / dist, dy * gain / dist


@numba.njit(cache=True, inline="always")
def _combine(x: float, y: float, v_max: float) -> tuple[float, float]:
    norm = math.sqrt(x * x + y * y)
    scale = v_max / norm if norm > 1.0 else v_max
    return x * scale, y * scale


@numba.njit(cache=True)
def _schemas_kernel(
    ranges: NDArray[np.float64],
    away: NDArray[np.float64],
    position: NDArray[np.float64],
    goal: NDArray[np.float64],
    gains: NDArray[np.float64],
    noise: NDArray[np.float64],
    v_max: NDArray[np.float64],
    sphere: float,
    margin: float,
    margin_magnitude: float,
    live: NDArray[np.bool_],
    past: NDArray[np.float64],
    use_past: bool,
    use_noise: bool,
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    for i in range(ranges.shape[0]):
        if not live[i]:
            for k in range(8):
                out[i, k] = 0.0
            continue
        ax, ay = _avoid(ranges[i], away, gains[i, 0], sphere, margin, margin_magnitude)
        gx, gy = _to_goal(position[i, 0], position[i, 1], goal[i, 0], goal[i, 1], gains[i, 1])
        nx = ny = 0.0
        if use_noise:
            nx, ny = noise[i, 0] * gains[i, 2], noise[i, 1] * gains[i, 2]
        sx, sy = ax + gx + nx, ay + gy + ny
        if use_past:
            sx += past[i, 0]
            sy += past[i, 1]
        vx, vy = _combine(sx, sy, v_max[i])
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = vx, vy, ax, ay
        out[i, 4], out[i, 5], out[i, 6], out[i, 7] = gx, gy, nx, ny


def schemas(
    ranges: NDArray[np.float64],
    away: NDArray[np.float64],
    position: NDArray[np.float64],
    goal: NDArray[np.float64],
    gains: NDArray[np.float64],
    noise_direction: NDArray[np.float64],
    v_max: NDArray[np.float64],
    config: NavigatorConfig,
    live: NDArray[np.bool_] | None = None,
    out: NDArray[np.float64] | None = None,
    past: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The schemas for a batch of ``B`` robots at once.

    Args:
        ranges: ``(B, S)`` echo clearances (m); ``away``: ``(S, 2)`` :func:`away_vectors`.
        position, goal: ``(B, 2)`` (m). ``gains``: ``(B, 3)`` obstacle, goal and noise
            gains. ``noise_direction``: ``(B, 2)`` unit noise vectors. ``v_max``: ``(B,)``.
        live: which rows to compute (others read 0); default all.
        past: ``(B, 2)`` avoid-past vectors (:class:`PastMemory`) added to the sum, or
            ``None`` (the paper's three schemas).

    Returns:
        ``(B, 8)``: the commanded velocity (m/s), then the avoid, goal and noise vectors
        (units of ``v_max``), two columns each.
    """
    b = ranges.shape[0]
    if out is None:
        out = np.empty((b, 8))
    if live is None:
        live = np.ones(b, dtype=np.bool_)
    _schemas_kernel(
        ranges,
        away,
        position,
        goal,
        gains,
        noise_direction,
        v_max,
        config.sphere_of_influence,
        config.safety_margin,
        config.margin_magnitude,
        live,
        _NO_PAST if past is None else past,
        past is not None,
        config.noise,
        out,
    )
    return out


_NO_PAST = np.zeros((0, 2))


def avoid_obstacles(
    ranges: NDArray[np.float64],
    bearings: NDArray[np.float64],
    gain: float,
    sphere: float,
    margin: float,
    margin_magnitude: float,
    away: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """AVOID-STATIC-OBSTACLE vector ``(2,)`` from echoes at clearances ``ranges`` ``(S,)``
    (m) in directions ``bearings`` ``(S,)`` (rad). ``away`` may pass precomputed
    ``away_vectors(bearings)``."""
    if away is None:
        away = away_vectors(bearings)
    x, y = _avoid(
        np.ascontiguousarray(ranges, dtype=np.float64),
        np.ascontiguousarray(away, dtype=np.float64),
        float(gain),
        float(sphere),
        float(margin),
        float(margin_magnitude),
    )
    return np.array([x, y])


def move_to_goal(
    position: NDArray[np.float64], goal: NDArray[np.float64], gain: float
) -> NDArray[np.float64]:
    """MOVE-TO-GOAL vector ``(2,)``: ``gain`` times the unit vector towards ``goal``."""
    x, y = _to_goal(
        float(position[0]), float(position[1]), float(goal[0]), float(goal[1]), float(gain)
    )
    return np.array([x, y])


def combine(vectors: tuple[NDArray[np.float64], ...], v_max: float) -> NDArray[np.float64]:
    """Sum schema vectors (each ``(2,)``), clip the length to 1, scale to m/s."""
    x = sum((float(v[0]) for v in vectors), 0.0)  # float when empty: one kernel signature
    y = sum((float(v[1]) for v in vectors), 0.0)
    vx, vy = _combine(x, y, float(v_max))
    return np.array([vx, vy])


@dataclass
class SchemaOutput:
    """One step of the navigator: the commanded velocity (m/s) and each schema's vector
    (``past``: the avoid-past schema's, zero when it is off)."""

    velocity: NDArray[np.float64]
    avoid: NDArray[np.float64]
    goal: NDArray[np.float64]
    noise: NDArray[np.float64]
    past: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))

    @classmethod
    def from_row(
        cls, row: NDArray[np.float64], past: NDArray[np.float64] | None
    ) -> SchemaOutput:
        """One robot's row ``(8,)`` of :func:`schemas` and its avoid-past vector ``(2,)``
        (``None``: the schema is off), as copies."""
        return cls(
            row[0:2].copy(),
            row[2:4].copy(),
            row[4:6].copy(),
            row[6:8].copy(),
            np.zeros(2) if past is None else past.copy(),
        )


NOISE_BLOCK = 64
"""Noise directions drawn ahead per robot, in one call: a stream gives the same numbers
drawn one at a time or in blocks, so this changes no number, only the cost."""


@numba.njit(cache=True)
def _noise_kernel(
    age: NDArray[np.int64],
    direction: NDArray[np.float64],
    persistence: NDArray[np.float64],
    live: NDArray[np.bool_],
    angles: NDArray[np.float64],
    used: NDArray[np.int64],
    refill: NDArray[np.intp],
) -> int:  # pragma: no cover - compiled
    """One step of every live robot's noise direction. When a live robot must draw a new
    direction and has no angle left, nothing is stepped: those robots go into
    ``refill`` and their number is returned (0: stepped)."""
    n = 0
    for i in range(age.shape[0]):
        if live[i] and age[i] <= 0 and used[i] >= NOISE_BLOCK:
            refill[n] = i
            n += 1
    if n:
        return n
    for i in range(age.shape[0]):
        if not live[i]:
            continue
        if age[i] <= 0:
            angle = angles[i, used[i]]
            used[i] += 1
            direction[i, 0], direction[i, 1] = math.cos(angle), math.sin(angle)
            age[i] = max(1, int(np.rint(persistence[i]))) - 1
        else:
            age[i] -= 1
    return 0


class NoiseDirections:
    """The NOISE schema's persistent random directions for ``size`` robots: robot ``i``
    draws a uniform angle from its own stream, keeps the direction for
    ``max(1, round(P_n))`` steps, then draws the next (angles are drawn
    :data:`NOISE_BLOCK` at a time, which gives the same angles)."""

    def __init__(self, size: int) -> None:
        self.direction = np.zeros((size, 2))
        """``(size, 2)`` unit vectors in use."""
        self.age = np.zeros(size, dtype=np.int64)
        self._angles = np.zeros((size, NOISE_BLOCK))
        self._used = np.full(size, NOISE_BLOCK, dtype=np.int64)
        self._rngs: list[np.random.Generator | None] = [None] * size
        self._refill = np.zeros(size, dtype=np.intp)

    def reset(self, robot: int, rng: np.random.Generator) -> None:
        """A new trial for ``robot``: a new stream, and a new direction at its first step."""
        self._rngs[robot] = rng
        self._used[robot] = NOISE_BLOCK
        self.age[robot] = 0

    def advance(self, persistence: NDArray[np.float64], live: NDArray[np.bool_]) -> None:
        """One step of every live robot, with noise persistences ``persistence`` (steps)."""
        args = (self.age, self.direction, persistence, live, self._angles, self._used,
                self._refill)
        n = _noise_kernel(*args)
        if n:
            for i in self._refill[:n].tolist():
                rng = self._rngs[i]
                assert rng is not None, "reset a robot's noise before its first step"
                self._angles[i] = rng.uniform(0.0, 2.0 * np.pi, NOISE_BLOCK)
                self._used[i] = 0
            _noise_kernel(*args)



class Navigator:
    """The motor schemas with their state (the persistent noise direction, and the
    avoid-past memory if ``config.avoid_past.gain`` > 0), for one robot: :func:`schemas`,
    :class:`NoiseDirections` and :class:`PastMemory` for a batch of one. ``dt`` (s) is the
    control step, the time one :meth:`step` adds to the avoid-past memory: the body's
    (``body.dt``), which the caller must give (a default would be silently wrong for a
    body with another step)."""

    def __init__(
        self,
        config: NavigatorConfig,
        v_max: float,
        rng: np.random.Generator,
        *,
        dt: float,
        kept: DeadEnds | None = None,
    ) -> None:
        self.config = config
        self.kept = kept
        """What the avoid-past memory keeps between trials (``None``: nothing; the
        learner's, with ``keep: dead-ends``; unused without the memory)."""
        self.v_max = v_max
        self._noise = NoiseDirections(1)
        self._noise.reset(0, rng)
        self._past: PastMemory | None = None
        if config.avoid_past.gain > 0.0:
            self._past = PastMemory(config.avoid_past, 1, dt)
        self._bearings: NDArray[np.float64] | None = None
        self._away = np.zeros((0, 2))
        self._v_max = np.array([v_max])
        self._live = np.ones(1, dtype=np.bool_)
        self._out = np.empty((1, 8))
        self._gains = np.zeros((1, 3))
        self._persistence = np.zeros(1)
        self._position = np.zeros((1, 2))
        self._goal = np.zeros((1, 2))

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new trial with a new random stream (and no memory of the last, but
        what :attr:`kept` holds)."""
        self._noise.reset(0, rng)
        if self._past is not None:
            self._past.reset(0)
            if self.kept is not None:
                self._past.recall(0, self.kept)

    def end_trial(self, path: NDArray[np.float64]) -> None:
        """The trial is over; ``path`` ``(rows, ≥2)`` is where it went (odometry): keep its
        dead ends in :attr:`kept`, if given."""
        if self._past is not None and self.kept is not None:
            self._past.keep(0, path, self.kept)

    def step(
        self, percept: Percept, goal: NDArray[np.float64], params: SchemaParams
    ) -> SchemaOutput:
        """Schema vectors for one step, and the velocity to command."""
        if percept.bearings is not self._bearings:  # a body's ring rarely changes
            self._bearings = percept.bearings
            self._away = away_vectors(percept.bearings)
        self._persistence[0] = params.noise_persistence
        self._noise.advance(self._persistence, self._live)
        gains = self._gains[0]
        gains[0], gains[1], gains[2] = params.obstacle_gain, params.goal_gain, params.noise_gain
        self._position[0] = percept.pose[:2]
        self._goal[0] = goal
        past = (
            None
            if self._past is None
            else self._past.advance(self._position, self._goal, self._live)
        )
        out = schemas(
            np.ascontiguousarray(percept.ranges, dtype=np.float64).reshape(1, -1),
            self._away,
            self._position,
            self._goal,
            self._gains,
            self._noise.direction,
            self._v_max,
            self.config,
            self._live,
            self._out,
            past,
        )[0]
        return SchemaOutput.from_row(out, None if past is None else past[0])
