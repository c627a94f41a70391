"""The numbers of every learner, recorded before the learner contract (issue 27) and held
since: the same seed gives the same trials, bit for bit, on a clutter world, a trap world
and the TurtleBot3 map, alone (``iter_trials``) and in the batched engine, and the Gym
environments give the same episodes.

The digests below were computed by the code before the restructuring (commit 7156c85);
only :func:`config_for` and :func:`agent_for`, which build the configurations and agents
in the current spelling, may change with the code. A digest that changes means a trial's
numbers changed: that is a new ``sins.agent.trials.NUMERICS``, not an edit here."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.agent.trials import TrialRecord, iter_trials
from sins.config import SinsConfig, deep_merge, load_config
from sins.engine.lockstep import LearnerJob, run_lockstep
from sins.learners import make_learner
from sins.sim.world import World, load_world

ROOT = Path(__file__).resolve().parents[1]
WORLDS = {
    "clutter15": "worlds/clutter15.yaml",
    "box-canyon": "worlds/box-canyon.yaml",
    "turtlebot3": "worlds/turtlebot3.yaml",
}
TB3_ROBOT = {"robot": {"radius": 0.105, "v_max": 0.22}}
"""The TurtleBot3 map's own robot (the ``turtlebot3`` preset's)."""

GOLDEN: dict[str, str] = {
    "default/clutter15": "cea299442143dae2",
    "default/box-canyon": "b54568f6bb0fcba5",
    "default/turtlebot3": "14503ca23fde1a9f",
    "paper/clutter15": "df3b7ce93e7e0f6d",
    "paper/box-canyon": "c3f0802e79fdc337",
    "paper/turtlebot3": "c5e9f3014e8616a3",
    "momentum/clutter15": "ac2b2158c51c8d61",
    "momentum/box-canyon": "e4d57a4b013f7158",
    "momentum/turtlebot3": "fd82345d0a51abbe",
    "fixed/clutter15": "e0940f42557b8faf",
    "fixed/box-canyon": "a94b7cfe748c050f",
    "fixed/turtlebot3": "b92d59147564aa56",
    "cautious/clutter15": "622f81013294028f",
    "low/clutter15": "184f9d688d046c8d",
    "reset/clutter15": "512d6a23e4631d46",
    "squeezing/clutter15": "e75d60099e3fc1f6",
}
"""Two trials of one learner, seed 7: :func:`trials_digest` of their records."""

GOLDEN_GYM: dict[str, tuple[str, str]] = {
    "default/sins": ("9483f7586edbbd6b", "2763332136938390"),
    "default/momentum": ("2b008347f6230e34", "e35804bebbad39f9"),
    "default/fixed": ("d8cdebd7f5230c88", "f838b2ac5eb3d13c"),
    "paper/sins": ("a62f3b4864e746dc", "b605d9b14894a7e5"),
    "paper/momentum": ("213557cb2631e388", "8b98b7cdf8504766"),
    "paper/fixed": ("8352074f93bdb9c8", "cd1dcbffde0774af"),
}
"""Two episodes (seeds 3, 4) of ``NavigationEnv`` on clutter15 driven by ``SinsPolicy``."""

GOLDEN_VECTOR = "96573410b96fa87a"
"""150 steps of a 4-env vector env, seed 11, actions from ``default_rng(5)``."""


CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "default": ("default", {}),
    "paper": ("paper", {}),
    "momentum": ("default", {"learner": {"kind": "momentum"}}),
    "fixed": ("default", {"learner": {"kind": "fixed"}}),
    "cautious": ("cautious", {}),
    "low": ("default", {"learner": {"representation": "low", "adaptation": "select-best"}}),
    "reset": ("default", {"learner": {"memory": "reset"}}),
    "squeezing": ("default", {"learner": {"kind": "momentum", "strategy": "squeezing"}}),
}
"""Each case: a shipped configuration and what it changes (in the current spelling)."""


def config_for(case: str, world: str) -> SinsConfig:
    preset, over = CASES[case]
    data = deep_merge(load_config(preset).model_dump(mode="json"), over)
    if world == "turtlebot3":
        data = deep_merge(data, TB3_ROBOT)
    return SinsConfig.model_validate(data)


def trials_digest(records: list[TrialRecord]) -> str:
    """SHA-256 (16 hex digits) of every number a trial produced and its path."""
    h = hashlib.sha256()
    for r in records:
        res = r.result
        numbers = [
            r.experience, res.time, res.reached, res.collisions, res.virtual_collisions,
            res.path_length, res.steps, r.n_cases, r.mean_case_length,
        ]
        h.update(json.dumps(numbers).encode())
        h.update(np.ascontiguousarray(res.path, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def _world(name: str) -> World:
    return load_world(ROOT / WORLDS[name])


@pytest.mark.parametrize("key", sorted(GOLDEN))
def test_trials_are_those_recorded_before_the_learner_contract(key: str) -> None:
    case, world_name = key.split("/")
    world, config = _world(world_name), config_for(case, world_name)
    alone = list(iter_trials(world, config, make_learner(config), trials=2, seed=7))
    assert trials_digest(alone) == GOLDEN[key]
    batched = run_lockstep([LearnerJob(world, config, make_learner(config), 2, 7)])[0]
    assert trials_digest(batched) == GOLDEN[key]


def agent_for(kind: str, config: SinsConfig) -> Any:
    from sins.api import FixedGains, Momentum, SinsLearner

    return {"sins": SinsLearner, "momentum": Momentum, "fixed": FixedGains}[kind](config)


@pytest.mark.parametrize("key", sorted(GOLDEN_GYM))
def test_gym_episodes_are_those_recorded_before_the_learner_contract(key: str) -> None:
    pytest.importorskip("gymnasium")
    from sins.gym import NavigationEnv, SinsPolicy

    preset, kind = key.split("/")
    config = load_config(preset)
    env = NavigationEnv(_world("clutter15"), config)
    policy = SinsPolicy(agent_for(kind, config))
    digests = []
    for seed in (3, 4):
        h = hashlib.sha256()
        env.reset(seed=seed)
        action = policy.begin(env, np.random.default_rng(seed))
        while True:
            obs, reward, terminated, truncated, _ = env.step(action)
            h.update(np.asarray(obs).tobytes())
            h.update(np.float64(reward).tobytes())
            if terminated or truncated:
                policy.end(terminated)
                break
            action = policy.act(env)
        digests.append(h.hexdigest()[:16])
    assert tuple(digests) == GOLDEN_GYM[key]


def test_the_vector_env_gives_the_steps_recorded_before_the_learner_contract() -> None:
    gymnasium = pytest.importorskip("gymnasium")
    import sins.gym  # noqa: F401  (registers the environment)

    env = gymnasium.make_vec(
        "sins/Navigation-v0", num_envs=4, vectorization_mode="vector_entry_point",
        world=_world("clutter15"),
    )
    env.reset(seed=11)
    h = hashlib.sha256()
    rng = np.random.default_rng(5)
    for _ in range(150):
        obs, reward, terminated, truncated, _ = env.step(rng.random((4, 4)))
        for part in (obs, reward, terminated, truncated):
            h.update(np.asarray(part).tobytes())
    env.close()
    assert h.hexdigest()[:16] == GOLDEN_VECTOR
