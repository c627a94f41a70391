"""The lockstep engine gives every learner exactly the rows it gets alone (sins.engine)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sins.agent.trials import iter_trials
from sins.config import SinsConfig, load_config
from sins.engine import LearnerJob, run_lockstep
from sins.learners import make_learner, with_learner
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]


def short(config: SinsConfig, limit: float = 40.0) -> SinsConfig:
    return config.model_copy(
        update={"trial": config.trial.model_copy(update={"time_limit": limit})}
    )


def fields(record):
    r = dataclasses.asdict(record)
    r.pop("wall_time")
    result = r.pop("result")
    path = result.pop("path")
    return r, result, path


def jobs():
    clutter = load_world(ROOT / "worlds" / "clutter15.yaml")
    canyon = load_world(ROOT / "worlds" / "box-canyon.yaml")
    default = short(SinsConfig())
    fixed = with_learner(default, "fixed")
    momentum = with_learner(default, "momentum")
    steps = default.model_copy(  # the cycle in Python: Learning Momentum's step in the cases
        update={"learner": default.learner.model_copy(update={"momentum": "steady"})}
    )
    paper = short(load_config("paper"))
    past = default.navigator.avoid_past.model_copy(update={"keep": "dead-ends"})
    keep = default.model_copy(
        update={"navigator": default.navigator.model_copy(update={"avoid_past": past})}
    )
    fixed_keep = with_learner(keep, "fixed")
    motion = {"odometry_scale_sd": 0.03, "odometry_heading_sd": 0.1, "wheel_slip": 0.7,
              "odometry_noise": 0.02}
    drifting = default.model_copy(update={"robot": default.robot.model_copy(update=motion)})
    differential = drifting.model_copy(
        update={"robot": drifting.robot.model_copy(update={"drive": "differential"})}
    )
    realistic = short(load_config("realistic"))  # the sonar beam model, every part on
    out = []
    for k, (world, config) in enumerate(
        [
            (clutter, default),
            (clutter, fixed),
            (canyon, default),
            (clutter, momentum),
            (clutter, paper),
            (canyon, fixed),
            (clutter, default),
            (clutter, steps),
            (canyon, short(load_config("directed"))),  # the steps summed per case
            (canyon, keep),  # the dead ends kept from trial to trial (keep: dead-ends)
            (canyon, fixed_keep),
            (clutter, drifting),  # odometry drift and wheel slip (robot.odometry_*, wheel_slip)
            (canyon, differential),  # the same on a differential drive (robot.drive)
            (clutter, with_learner(differential, "fixed")),
            (clutter, realistic),
            (canyon, with_learner(realistic, "momentum")),
            (clutter, with_learner(short(load_config("create2-lidar")), "fixed")),
        ]
    ):
        out.append((world, config, 3 + k % 3, 11 + k))
    return out


def test_every_learner_gets_the_rows_it_gets_alone():
    specs = jobs()
    lanes = [
        LearnerJob(world, config, make_learner(config), trials, seed)
        for world, config, trials, seed in specs
    ]
    batched = run_lockstep(lanes)
    for (world, config, trials, seed), records in zip(specs, batched, strict=True):
        alone = list(iter_trials(world, config, make_learner(config), trials=trials, seed=seed))
        assert len(records) == len(alone) == trials
        for got, want in zip(records, alone, strict=True):
            g, gr, gp = fields(got)
            w, wr, wp = fields(want)
            assert g == w
            assert gr == wr
            np.testing.assert_array_equal(gp, wp)
    # the libraries the learners end with are the same too
    for job, (world, config, trials, seed) in zip(lanes, specs, strict=True):
        learner = make_learner(config)
        list(iter_trials(world, config, learner, trials=trials, seed=seed))
        lib_a, lib_b = getattr(job.learner, "library", None), getattr(learner, "library", None)
        if lib_a is not None:
            np.testing.assert_array_equal(lib_a.cases, lib_b.cases)
            np.testing.assert_array_equal(lib_a.rewards, lib_b.rewards)


def test_a_learner_without_trials_yields_nothing():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = short(SinsConfig(), 5.0)
    out = run_lockstep([LearnerJob(world, config, make_learner(config), 0, 1),
                        LearnerJob(world, config, make_learner(config), 1, 2)])
    assert [len(r) for r in out] == [0, 1]


@pytest.mark.parametrize("trials", [-1])
def test_negative_trials_are_refused(trials):
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = SinsConfig()
    with pytest.raises(ValueError, match="trials"):
        run_lockstep([LearnerJob(world, config, make_learner(config), trials, 1)])
