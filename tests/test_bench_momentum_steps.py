"""The benchmark of Learning Momentum's step in the cases (``benchmarks/momentum_steps.py``):
its world sets, arms and the scratch variant that lost (the trial's steps summed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks import momentum_steps as bench
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.config import SinsConfig
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[1]


def test_development_and_judging_worlds_are_disjoint() -> None:
    assert not set(bench.DEVELOPMENT) & set(bench.JUDGING)


def test_every_arm_is_the_learner_it_names() -> None:
    assert set(bench.CHOSEN) <= set(bench.ARMS)
    for arm in bench.ARMS:
        config = bench.arm_config(arm)
        kind = "momentum" if arm.startswith("momentum") else (
            "fixed" if arm.startswith("fixed") else "sins")
        assert config.learner.kind == kind, arm
        if arm.endswith("reset"):
            assert config.learner.memory == "reset"
    for arm, summing in (("directed", "case"), ("directed one", "one")):
        directed = bench.arm_config(arm).learner
        assert (directed.momentum, directed.momentum_sum, directed.new_case_outputs,
                directed.explore_after) == ("steady", summing, "current", 3)
    assert bench.arm_config("sins").learner == SinsConfig().learner
    np.testing.assert_array_equal(
        bench.arm_config("fixed bold").params.to_params().as_array(), [0.5, 2.0, 0.0, 5.0])


def short(config: SinsConfig) -> SinsConfig:
    return config.model_copy(update={"trial": config.trial.model_copy(update={"time_limit": 20.0})})


@pytest.mark.parametrize("summed", [False, True])
def test_summed_steps_differ_from_one_step_only_in_the_gains_installed(summed: bool) -> None:
    """The scratch variant runs and, from the same seed, leaves another library than one
    step from the case's outputs does (its steps add up)."""
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = short(bench.arm_config("steps"))
    plain = SinsLearner(config)
    other = bench.SummedSteps(config) if summed else SinsLearner(config)
    for learner in (plain, other):
        list(iter_trials(world, config, learner, trials=2, seed=3))
    same = np.array_equal(plain.library.cases, other.library.cases)
    assert same != summed
