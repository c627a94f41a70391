"""Perception (paper 4.1): per-step sensor values averaged over a control
interval into the J = 4 inputs of an association, each normalised to [0, 1].

High-level representation (the default):

* **Obstacle-Density** — fraction of the range sensors whose echo is closer than
  ``obstacle_density_radius``: how much of the ring sees obstacles nearby, no positions.
* **Absolute-Motion** — distance travelled per step over ``v_max · dt``: activity.
* **Relative-Motion** — net displacement over the interval over ``v_max · T``: what the
  activity achieved ("relative position", 4.1). Dithering in place has high
  Absolute-Motion and low Relative-Motion.
* **Motion-Towards-Goal** — reduction of the distance to the goal over the interval,
  over ``v_max · T``, mapped from [-1, 1] to [0, 1] (0.5 = no progress).

Low-level representation (study 2): **Obstacle-Distance-Ahead / -Behind / -Right /
-Left** — the nearest echo in the 90° sector towards, away from, right of and left of
the goal direction, over the sensor's maximum range, averaged over the interval.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.body import Percept

INPUT_NAMES: dict[str, tuple[str, ...]] = {
    "high": ("obstacle_density", "absolute_motion", "relative_motion", "motion_towards_goal"),
    "low": ("obstacle_ahead", "obstacle_behind", "obstacle_right", "obstacle_left"),
}
INPUT_LABELS: dict[str, str] = {
    "obstacle_density": "Obstacle-Density",
    "absolute_motion": "Absolute-Motion",
    "relative_motion": "Relative-Motion",
    "motion_towards_goal": "Motion-Towards-Goal",
    "obstacle_ahead": "Obstacle-Distance-Ahead",
    "obstacle_behind": "Obstacle-Distance-Behind",
    "obstacle_right": "Obstacle-Distance-Right",
    "obstacle_left": "Obstacle-Distance-Left",
}
J = 4


def sector_minima(
    ranges: NDArray[np.float64], bearings: NDArray[np.float64], goal_bearing: float
) -> NDArray[np.float64]:
    """Nearest echo ``(4,)`` in the sectors ahead, behind, right and left of the goal
    direction (each ±45°); a sector with no sensor reads ``inf``."""
    rel = (bearings - goal_bearing + np.pi) % (2.0 * np.pi) - np.pi  # in [-π, π)
    sector = np.round(rel / (np.pi / 2)).astype(np.int64) % 4  # 0 ahead, 1 left, 2 behind, 3 right
    out = np.full(4, np.inf)
    np.minimum.at(out, sector, ranges)
    return out[[0, 2, 3, 1]]


@numba.njit(cache=True)
def _add_high(
    src: NDArray[np.intp],
    dst: NDArray[np.intp],
    pose: NDArray[np.float64],
    ranges: NDArray[np.float64],
    bumps: NDArray[np.int64],
    last: NDArray[np.float64],
    travelled: NDArray[np.float64],
    contacts: NDArray[np.int64],
    steps: NDArray[np.int64],
    sums: NDArray[np.float64],
    unit_step: NDArray[np.float64],
    radius: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """One step of high-level perception for each pair ``(src[k], dst[k])``: the step's
    pose, ranges and bumps in row ``src[k]`` added to interval ``dst[k]``. Compiled
    without fastmath: the same numbers alone and in a batch (``hypot`` is the C
    library's, as ``np.hypot``'s is)."""
    n_sensors = ranges.shape[1]
    for k in range(src.shape[0]):
        s, d = src[k], dst[k]
        px, py = pose[s, 0], pose[s, 1]
        step = np.hypot(px - last[d, 0], py - last[d, 1])
        travelled[d] += step
        last[d, 0], last[d, 1] = px, py
        contacts[d] += bumps[s]
        steps[d] += 1
        near = 0
        for j in range(n_sensors):
            if ranges[s, j] < radius[d]:
                near += 1
        sums[d, 0] += near / n_sensors
        sums[d, 1] += step / unit_step[d]


class PerceptionBatch:
    """The control intervals of ``size`` robots being accumulated, as arrays indexed by
    row (each row is one :class:`Perceiver`'s state): the batched engine adds a step of
    every robot with one call of :meth:`add`."""

    def __init__(self, size: int) -> None:
        self.goal = np.zeros((size, 2))
        self.start = np.zeros((size, 2))
        self.last = np.zeros((size, 2))
        self.steps = np.zeros(size, dtype=np.int64)
        self.travelled = np.zeros(size)
        self.sums = np.zeros((size, J))
        self.contacts = np.zeros(size, dtype=np.int64)
        self.unit_step = np.ones(size)
        """``v_max · dt``: one step at full speed (m)."""
        self.radius = np.zeros(size)
        """Obstacle-Density's radius (m)."""
        self.high = np.zeros(size, dtype=np.bool_)
        """Whether the row's inputs are the high-level ones (else the low-level)."""

    def add(
        self,
        rows: NDArray[np.intp],
        pose: NDArray[np.float64],
        ranges: NDArray[np.float64],
        bumps: NDArray[np.int64],
    ) -> None:
        """Add one step of the high-level perceivers ``rows``: ``pose`` ``(size, ≥2)``,
        ``ranges`` ``(size, S)`` and ``bumps`` ``(size,)`` (collisions during the step) of
        every row, read at those rows."""
        _add_high(
            rows, rows, pose, ranges, bumps, self.last, self.travelled, self.contacts,
            self.steps, self.sums, self.unit_step, self.radius,
        )

    def restart(self, rows: NDArray[np.intp], position: NDArray[np.float64]) -> None:
        """Begin a new interval in each of ``rows`` at ``position[k]`` (``(len(rows), ≥2)``,
        m), towards the same goal."""
        _restart(rows, position, self.start, self.last, self.steps, self.travelled,
                 self.sums, self.contacts)

    def inputs(self, rows: NDArray[np.intp], out: NDArray[np.float64]) -> NDArray[np.float64]:
        """The ``(J,)`` normalised inputs of the interval of each of ``rows`` into
        ``out[k]`` (``(len(rows), J)``); returns ``out``."""
        _inputs(rows, self.high, self.goal, self.start, self.last, self.sums, self.steps,
                self.unit_step, out)
        return out

    def adopt(self, row: int, perceiver: Perceiver) -> None:
        """Move ``perceiver``'s state into ``row``; from now on it reads and writes there."""
        old, i = perceiver.batch, perceiver.row
        for name in ("goal", "start", "last", "steps", "travelled", "sums", "contacts",
                     "unit_step", "radius", "high"):
            getattr(self, name)[row] = getattr(old, name)[i]
        perceiver.batch, perceiver.row = self, row
        perceiver.rows[0] = row


class Perceiver:
    """Accumulates one control interval of sensor values (allocation-free per step).

    Its state is a row of a :class:`PerceptionBatch` (its own batch of one unless the
    batched engine has adopted it into a row of the engine's)."""

    def __init__(self, representation: str, v_max: float, dt: float, density_radius: float) -> None:
        if representation not in INPUT_NAMES:
            raise ValueError(f"unknown representation {representation!r}")
        self.representation = representation
        self.v_max = v_max
        self.dt = dt
        self.density_radius = density_radius
        self.batch = PerceptionBatch(1)
        self.row = 0
        self.rows = np.zeros(1, dtype=np.intp)
        """``[row]``: the perceiver's row as the batch's methods take it."""
        self.batch.unit_step[0] = v_max * dt
        self.batch.radius[0] = density_radius
        self.batch.high[0] = representation == "high"
        self._src = np.zeros(1, dtype=np.intp)
        self._bumps = np.zeros(1, dtype=np.int64)
        self.reset(np.zeros(2), np.zeros(2))

    @property
    def goal(self) -> NDArray[np.float64]:
        return self.batch.goal[self.row]

    @property
    def start(self) -> NDArray[np.float64]:
        """Where the interval began ``(2,)`` (m)."""
        return self.batch.start[self.row]

    @property
    def last(self) -> NDArray[np.float64]:
        """Where the interval's last step ended ``(2,)`` (m)."""
        return self.batch.last[self.row]

    @property
    def steps(self) -> int:
        return int(self.batch.steps[self.row])

    @property
    def travelled(self) -> float:
        """Metres moved over the interval's steps."""
        return float(self.batch.travelled[self.row])

    @property
    def sums(self) -> NDArray[np.float64]:
        return self.batch.sums[self.row]

    @property
    def contacts(self) -> int:
        """Bumps during the interval."""
        return int(self.batch.contacts[self.row])

    def reset(self, position: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        """Begin a new interval at ``position`` (and, at a trial's start, a new goal)."""
        self.batch.goal[self.row] = goal
        self.batch.restart(
            self.rows, np.ascontiguousarray(position, dtype=np.float64).reshape(1, -1)
        )

    def add(self, percept: Percept, contacts: int) -> None:
        """One step's sensor values; ``contacts`` are the bumps during that step."""
        b, i = self.batch, self.row
        if self.representation == "high":
            self._bumps[0] = contacts
            _add_high(
                self._src,
                self.rows,
                np.ascontiguousarray(percept.pose, dtype=np.float64).reshape(1, -1),
                np.ascontiguousarray(percept.ranges, dtype=np.float64).reshape(1, -1),
                self._bumps,
                b.last, b.travelled, b.contacts, b.steps, b.sums, b.unit_step, b.radius,
            )
            return
        pos = percept.pose[:2]
        step = float(np.hypot(pos[0] - b.last[i, 0], pos[1] - b.last[i, 1]))
        b.travelled[i] += step
        b.last[i] = pos
        b.contacts[i] += contacts
        b.steps[i] += 1
        delta = b.goal[i] - pos
        minima = sector_minima(
            percept.ranges, percept.bearings, float(np.arctan2(delta[1], delta[0]))
        )
        b.sums[i] += np.minimum(minima, percept.max_range) / percept.max_range

    def goal_progress(self) -> float:
        """Reduction of the distance to the goal over the interval (m)."""
        b = self.batch
        return goal_progress(b.goal, b.start, b.last, self.row)

    def inputs(self, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """The interval's ``(J,)`` normalised inputs (written into ``out`` when given)."""
        if out is None:
            out = np.empty(J)
        self.batch.inputs(self.rows, out[None])
        return out


@numba.njit(cache=True, boundscheck=True)
def goal_progress(
    goal: NDArray[np.float64], start: NDArray[np.float64], last: NDArray[np.float64], row: int
) -> float:  # pragma: no cover - compiled
    """Reduction of the distance to ``goal[row]`` from ``start[row]`` to ``last[row]``
    (m; :meth:`Perceiver.goal_progress`): ``hypot`` is the C library's, as numpy's
    ``np.hypot`` is, so the same bits as the numpy expression it replaced."""
    before = np.hypot(goal[row, 0] - start[row, 0], goal[row, 1] - start[row, 1])
    after = np.hypot(goal[row, 0] - last[row, 0], goal[row, 1] - last[row, 1])
    return before - after


@numba.njit(cache=True, boundscheck=True)
def _clip01(x: float) -> float:  # pragma: no cover - compiled
    """``np.clip(x, 0.0, 1.0)`` (NaN and -0.0 kept)."""
    if x < 0.0:
        return 0.0
    if x > 1.0:
        return 1.0
    return x


@numba.njit(cache=True)
def _restart(
    rows: NDArray[np.intp],
    position: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    steps: NDArray[np.int64],
    travelled: NDArray[np.float64],
    sums: NDArray[np.float64],
    contacts: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    """:meth:`PerceptionBatch.restart`: interval ``rows[k]`` begins at ``position[k]``."""
    for k in range(rows.shape[0]):
        r = rows[k]
        start[r, 0] = last[r, 0] = position[k, 0]
        start[r, 1] = last[r, 1] = position[k, 1]
        steps[r] = 0
        travelled[r] = 0.0
        for j in range(sums.shape[1]):
            sums[r, j] = 0.0
        contacts[r] = 0


@numba.njit(cache=True)
def _inputs(
    rows: NDArray[np.intp],
    high: NDArray[np.bool_],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    sums: NDArray[np.float64],
    steps: NDArray[np.int64],
    unit_step: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """:meth:`PerceptionBatch.inputs`: the inputs of interval ``rows[k]`` over its
    ``n = max(1, steps)`` steps into ``out[k]``, the operations, in order, of the numpy
    expressions they replaced (no fastmath): high-level with ``span = v_max · dt · n``;
    low-level ``np.clip(sums / n, 0, 1)``."""
    for k in range(rows.shape[0]):
        r = rows[k]
        n = max(1, steps[r])
        if not high[r]:
            for j in range(sums.shape[1]):
                out[k, j] = _clip01(sums[r, j] / n)
            continue
        span = unit_step[r] * n
        net = np.hypot(last[r, 0] - start[r, 0], last[r, 1] - start[r, 1])
        progress = goal_progress(goal, start, last, r)
        out[k, 0] = _clip01(sums[r, 0] / n)
        out[k, 1] = _clip01(sums[r, 1] / n)
        out[k, 2] = _clip01(net / span)
        out[k, 3] = _clip01(0.5 + 0.5 * progress / span)
