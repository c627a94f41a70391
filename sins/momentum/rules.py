"""The delta tables of Learning Momentum and the adjustment rule.

A table gives, for each situation and each gain, the interval ``[low, high]`` its change
per control interval is drawn from, uniformly, as a fraction of the gain's range; the
adjusted gains are clamped to their range (Lee & Arkin 2001 keep every parameter
between limits). The pattern follows Clark, Arkin & Ram (1992) and Lee & Arkin (2001):

* **no movement** — the noise gain up (and its persistence), the goal and obstacle
  gains a little down: shake loose;
* **progress** — the goal gain up, the others a little down: keep going, a bit harder;
* **no progress, obstacles near** — ballooning: the obstacle gain up, the goal gain a
  little down (push away from what blocks); squeezing: the obstacle gain down, the goal
  gain a little up (slip between what blocks);
* **no progress, no obstacle near** — the goal gain and the noise a little up.

The magnitudes are this project's (the papers' own numbers are for MissionLab's
parameters and units). Another table is another strategy: a new entry of
:data:`STRATEGIES` (the settings' ``strategy`` names it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sins.agent.params import clip_unit
from sins.momentum.situation import Situation

Table = dict[Situation, NDArray[np.float64]]
"""Situation → ``(4, 2)`` ``[low, high]`` per gain in ``PARAM_NAMES`` order."""


def _row(
    obstacle: tuple[float, float],
    goal: tuple[float, float],
    noise: tuple[float, float],
    persistence: tuple[float, float],
) -> NDArray[np.float64]:
    return np.array([obstacle, goal, noise, persistence], dtype=np.float64)


_SHARED: Table = {
    Situation.NO_MOVEMENT: _row((-0.1, 0.0), (-0.1, 0.0), (0.1, 0.3), (0.0, 0.1)),
    Situation.PROGRESS: _row((-0.1, 0.0), (0.05, 0.2), (-0.1, 0.0), (-0.1, 0.0)),
    Situation.OPEN: _row((-0.1, 0.0), (0.0, 0.1), (0.0, 0.1), (0.0, 0.1)),
}

BALLOONING: Table = {
    **_SHARED,
    Situation.BLOCKED: _row((0.05, 0.2), (-0.1, 0.0), (0.0, 0.1), (0.0, 0.1)),
}
"""The ballooning strategy's table."""
SQUEEZING: Table = {
    **_SHARED,
    Situation.BLOCKED: _row((-0.2, -0.05), (0.0, 0.1), (0.0, 0.1), (0.0, 0.1)),
}
"""The squeezing strategy's table."""


STEADY: Table = {
    **BALLOONING,
    Situation.PROGRESS: _row((0.0, 0.0), (0.05, 0.2), (-0.1, 0.0), (0.0, 0.0)),
}
"""The steady strategy's table: ballooning's, but progress leaves the obstacle gain and
the noise persistence where they are. Ballooning's progress row lowers both, and on
clutter (where most intervals make progress) takes them to the bottom of their ranges
within a trial, where the fastest fixed gains have the obstacle gain near the middle of
its range (benchmarks/momentum-steps.md; docs/design.md, *Learning Momentum's step in
the cases*)."""

STRATEGIES: dict[str, Table] = {"ballooning": BALLOONING, "squeezing": SQUEEZING,
                                "steady": STEADY}
"""Each strategy's delta table, by the name ``strategy`` gives it."""


def delta_table(strategy: str) -> Table:
    """The delta table of ``strategy`` (a copy: the caller may change it)."""
    return dict(STRATEGIES[strategy])


def step(row: NDArray[np.float64], uniforms: NDArray[np.float64]) -> NDArray[np.float64]:
    """The change ``(4,)`` of one draw from ``row`` ``(4, 2)``: ``uniforms`` ``(4,)`` in
    [0, 1) placed in each gain's ``[low, high]``."""
    low = row[:, 0]
    return low + uniforms * (row[:, 1] - low)


def adjust(
    unit: NDArray[np.float64], row: NDArray[np.float64], rng: np.random.Generator
) -> NDArray[np.float64]:
    """The gains ``unit`` ``(4,)`` (normalised to [0, 1] by their ranges) moved by one draw
    from ``row`` ``(4, 2)`` and clamped to [0, 1]. Draws ``rng.uniform`` once per gain."""
    change = rng.uniform(row[:, 0], row[:, 1])
    # on floats: np.clip(unit + change, 0, 1) costs more than its arithmetic (clip_unit
    # is the same operations, bit for bit)
    return np.array(clip_unit([u + c for u, c in zip(unit.tolist(), change.tolist(), strict=True)]))
