"""A learner in one module: the obstacle gain follows how cluttered the last interval was.

The whole contract (docs/api.md, *Writing a learner*): a settings model whose ``kind``
names the learner, a class the trial loop drives (begin a trial, take each finished
control interval and return gains, end the trial), one ``register`` call. Run it:

    python examples/clutter_learner.py worlds/clutter15.yaml
"""

from __future__ import annotations

import sys
from typing import Literal

from pydantic import Field

import sins
from sins.agent.contract import IntervalSpec
from sins.agent.params import SchemaParams
from sins.config import LearnerSettings
from sins.learners import LearnerEntry, register, with_learner


class ClutterSettings(LearnerSettings):
    kind: Literal["clutter"] = "clutter"
    interval: float = Field(1.0, gt=0.0, le=60.0)
    """Seconds between decisions."""


class ClutterGain:
    """The obstacle gain is its range's low end in the open and its high end where every
    echo of the last interval was near (Obstacle-Density, paper 4.1); the rest is fixed."""

    kind = "clutter"
    experience = 0

    def __init__(self, config: sins.Config) -> None:
        self.config = with_learner(config, self.kind)
        self.intervals = IntervalSpec(self.config.learner.interval)  # type: ignore[attr-defined]
        self.params = self.config.params.to_params()
        self.low, self.high = self.config.ranges.obstacle_gain

    def begin_trial(self, goal, start, v_max, rng) -> SchemaParams:  # type: ignore[no-untyped-def]
        return self.params

    def end_interval(self, interval, percept) -> SchemaParams:  # type: ignore[no-untyped-def]
        density = float(interval.inputs()[0])
        p = self.params
        gain = self.low + density * (self.high - self.low)
        return SchemaParams(gain, p.goal_gain, p.noise_gain, p.noise_persistence)

    def end_trial(self, reached: bool) -> None:
        return None

    def dead_ends(self, place: str) -> None:
        return None  # it learns nothing: no memory of places either


register(LearnerEntry("clutter", ClutterSettings, f"{__name__}:ClutterGain", "clutter gain",
                      learns=False))

if __name__ == "__main__":
    world = sys.argv[1] if len(sys.argv) > 1 else "worlds/clutter15.yaml"
    config = sins.Config(learner={"kind": "clutter"})
    for row in sins.run_trials(world, sins.make_learner(config), trials=3, seed=1):
        print(f"trial {row.trial}: {row.time:.1f} s, reached {row.reached}, mode {row.mode}")
