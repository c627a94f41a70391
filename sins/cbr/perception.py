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

import numpy as np
from numpy.typing import NDArray

from sins.body import Percept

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


class Perceiver:
    """Accumulates one control interval of sensor values (allocation-free per step)."""

    def __init__(self, representation: str, v_max: float, dt: float, density_radius: float) -> None:
        if representation not in INPUT_NAMES:
            raise ValueError(f"unknown representation {representation!r}")
        self.representation = representation
        self.v_max = v_max
        self.dt = dt
        self.density_radius = density_radius
        self.goal = np.zeros(2)
        self.reset(np.zeros(2), np.zeros(2))

    def reset(self, position: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
        """Begin a new interval at ``position`` (and, at a trial's start, a new goal)."""
        self.goal = np.asarray(goal, dtype=np.float64)
        self.start = np.array(position, dtype=np.float64)
        self.last = self.start.copy()
        self.steps = 0
        self.travelled = 0.0
        self.sums = np.zeros(J)
        self.contacts = 0

    def add(self, percept: Percept, contacts: int) -> None:
        """One step's sensor values; ``contacts`` are the bumps during that step."""
        pos = percept.pose[:2]
        step = float(np.hypot(pos[0] - self.last[0], pos[1] - self.last[1]))
        self.travelled += step
        self.last[0], self.last[1] = pos[0], pos[1]
        self.contacts += contacts
        self.steps += 1
        if self.representation == "high":
            self.sums[0] += (
                np.count_nonzero(percept.ranges < self.density_radius) / percept.ranges.size
            )
            self.sums[1] += step / (self.v_max * self.dt)
        else:
            delta = self.goal - pos
            minima = sector_minima(
                percept.ranges, percept.bearings, float(np.arctan2(delta[1], delta[0]))
            )
            self.sums += np.minimum(minima, percept.max_range) / percept.max_range

    def goal_progress(self) -> float:
        """Reduction of the distance to the goal over the interval (m)."""
        before = float(np.hypot(*(self.goal - self.start)))
        after = float(np.hypot(*(self.goal - self.last)))
        return before - after

    def inputs(self) -> NDArray[np.float64]:
        """The interval's ``(J,)`` normalised inputs."""
        n = max(1, self.steps)
        if self.representation == "low":
            return np.clip(self.sums / n, 0.0, 1.0)
        span = self.v_max * self.dt * n
        net = float(np.hypot(*(self.last - self.start)))
        values = np.array(
            [
                self.sums[0] / n,
                self.sums[1] / n,
                net / span,
                0.5 + 0.5 * self.goal_progress() / span,
            ]
        )
        return np.clip(values, 0.0, 1.0)


class History:
    """The environment history E: the newest ``depth`` associations, newest first.

    A mirrored ring buffer (paper footnote 7: no copying on push): every row is written
    twice, ``depth`` apart, so ``view()`` is always one contiguous slice.
    """

    def __init__(self, depth: int, width: int) -> None:
        self.depth = depth
        self._buf = np.zeros((2 * depth, width))
        self._head = depth  # index of the newest row in the upper copy
        self.length = 0

    def clear(self) -> None:
        self._buf[:] = 0.0
        self._head = self.depth
        self.length = 0

    def push(self, association: NDArray[np.float64]) -> None:
        self._head = (self._head - 1) % self.depth
        self._buf[self._head] = association
        self._buf[self._head + self.depth] = association
        self.length = min(self.length + 1, self.depth)

    def view(self) -> NDArray[np.float64]:
        """``(depth, D)``: row 0 is the newest association; rows past ``length`` are zeros."""
        return self._buf[self._head : self._head + self.depth]
