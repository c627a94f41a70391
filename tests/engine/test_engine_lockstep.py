"""The lockstep engine gives every learner exactly the rows it gets alone (sins.engine)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sins.agent.trials import iter_trials
from sins.config import SinsConfig, load_config
from sins.engine import Learner, run_lockstep
from sins.sim.world import load_world
from sins.tuners import make_tuner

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
    static = default.model_copy(update={"cbr": default.cbr.model_copy(update={"enabled": False})})
    momentum = default.model_copy(update={"tuner": "momentum"})
    paper = short(load_config("paper"))
    past = default.navigator.avoid_past.model_copy(update={"keep": "dead-ends"})
    keep = default.model_copy(
        update={"navigator": default.navigator.model_copy(update={"avoid_past": past})}
    )
    static_keep = keep.model_copy(update={"cbr": static.cbr})
    out = []
    for k, (world, config) in enumerate(
        [
            (clutter, default),
            (clutter, static),
            (canyon, default),
            (clutter, momentum),
            (clutter, paper),
            (canyon, static),
            (clutter, default),
            (canyon, keep),  # the dead ends kept from trial to trial (keep: dead-ends)
            (canyon, static_keep),
        ]
    ):
        out.append((world, config, 3 + k % 3, 11 + k))
    return out


def test_every_learner_gets_the_rows_it_gets_alone():
    specs = jobs()
    learners = [
        Learner(world, config, make_tuner(config), trials, seed)
        for world, config, trials, seed in specs
    ]
    batched = run_lockstep(learners)
    for (world, config, trials, seed), records in zip(specs, batched, strict=True):
        alone = list(iter_trials(world, config, make_tuner(config), trials=trials, seed=seed))
        assert len(records) == len(alone) == trials
        for got, want in zip(records, alone, strict=True):
            g, gr, gp = fields(got)
            w, wr, wp = fields(want)
            assert g == w
            assert gr == wr
            np.testing.assert_array_equal(gp, wp)
    # the libraries the learners end with are the same too
    for learner, (world, config, trials, seed) in zip(learners, specs, strict=True):
        tuner = make_tuner(config)
        list(iter_trials(world, config, tuner, trials=trials, seed=seed))
        lib_a, lib_b = getattr(learner.tuner, "library", None), getattr(tuner, "library", None)
        if lib_a is not None:
            np.testing.assert_array_equal(lib_a.cases, lib_b.cases)
            np.testing.assert_array_equal(lib_a.rewards, lib_b.rewards)


def test_a_learner_without_trials_yields_nothing():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = short(SinsConfig(), 5.0)
    out = run_lockstep([Learner(world, config, make_tuner(config), 0, 1),
                        Learner(world, config, make_tuner(config), 1, 2)])
    assert [len(r) for r in out] == [0, 1]


@pytest.mark.parametrize("trials", [-1])
def test_negative_trials_are_refused(trials):
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    config = SinsConfig()
    with pytest.raises(ValueError, match="trials"):
        run_lockstep([Learner(world, config, make_tuner(config), trials, 1)])
