"""One loop, not two: the batched engine and the single-robot path share every kernel
(issue 18). A robot alone (``SimBody``, ``Navigator``, ``TrialRun``, ``IntervalBook``) runs
the engine's own functions on a batch of one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sins.agent.intervals as intervals
import sins.agent.navigator as navigator
import sins.agent.perception as perception
import sins.agent.trial as trial
import sins.engine.lanes as lanes
import sins.sim.fleet as fleet
from sins.agent.trials import run_one_trial, trial_rng
from sins.config import SinsConfig
from sins.learners import make_learner
from sins.sim.simbody import SimBody
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]


def test_the_engine_imports_the_single_path_kernels_themselves() -> None:
    assert lanes.schemas is navigator.schemas
    assert lanes.NoiseDirections is navigator.NoiseDirections
    assert lanes.arrive_kernel is trial.arrive_kernel
    assert lanes.Fleet is fleet.Fleet
    # the control intervals of every lane and of a trial alone: one IntervalBook
    assert lanes.IntervalBook is trial.IntervalBook is intervals.IntervalBook
    assert intervals.PerceptionBatch is perception.PerceptionBatch


def test_a_simulated_robot_is_a_fleet_of_one() -> None:
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    body = SimBody(world, SinsConfig().robot, np.random.default_rng(0))
    assert isinstance(body.fleet, fleet.Fleet) and body.fleet.size == 1


@pytest.mark.parametrize(
    ("module", "name"),
    [
        (navigator, "schemas"),
        (navigator, "_noise_kernel"),
        (trial, "arrive_kernel"),
        (perception, "_add_high"),
        (intervals, "_count"),
        (fleet, "_command_kernel"),
    ],
)
def test_a_trial_alone_calls_the_shared_kernel(
    module: object, name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []
    original = getattr(module, name)

    def spy(*args: object, **kwargs: object) -> object:
        calls.append(name)
        return original(*args, **kwargs)

    monkeypatch.setattr(module, name, spy)
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = SinsConfig()
    config = config.model_copy(
        update={"trial": config.trial.model_copy(update={"time_limit": 5.0})}
    )
    run_one_trial(world, config, make_learner(config), trial_rng(1, 1))
    assert calls, f"a trial alone did not run {name}"
