"""The Gymnasium environment ``sins/Navigation-v0``: the API checker, seeding, the action
mapping, termination and truncation, and its agreement with the agent loop."""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sins
import sins.gym
from sins.agent.params import SchemaParams
from sins.agent.trials import run_one_trial
from sins.cbr.trace import CycleRecord
from sins.gym import NavigationEnv, SinsPolicy
from sins.gym.env import goal_bearing_distance
from sins.sim.world import World

REPO = Path(__file__).resolve().parents[2]
WORLD = REPO / "worlds" / "clutter15.yaml"
SHORT = sins.Config(trial={"time_limit": 20.0})


def make(world: World | str | Path = WORLD, config: sins.Config = SHORT) -> NavigationEnv:
    env = gymnasium.make(sins.gym.ENV_ID, world=world, config=config).unwrapped
    assert isinstance(env, NavigationEnv)
    return env


def episode(
    env: NavigationEnv, seed: int, act: Callable[[int], np.ndarray]
) -> list[tuple[np.ndarray, float, bool, bool, dict]]:
    """Step ``act(k)`` from ``reset(seed)`` to the end."""
    env.reset(seed=seed)
    steps = []
    for k in range(10_000):
        out = env.step(act(k))
        steps.append(out)
        if out[2] or out[3]:
            return steps
    raise AssertionError("no end")


def test_the_environment_passes_the_gymnasium_checker() -> None:
    env = gymnasium.make("sins/Navigation-v0", world=str(WORLD))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    assert env.action_space.shape == (4,) and env.observation_space.shape == (6,)


def test_observations_stay_in_their_stated_bounds() -> None:
    env = make()
    space = env.observation_space
    obs, _ = env.reset(seed=3)
    assert obs in space
    assert obs[5] == pytest.approx(np.hypot(24.0, 24.0))  # start (3, 3), goal (27, 27)
    assert obs[4] == pytest.approx(np.pi / 4)
    rng = np.random.default_rng(0)
    for obs, reward, *_ in episode(env, 3, lambda k: rng.random(4)):
        assert obs in space and 0.0 <= reward <= 1.0


def test_the_goal_observations_are_pythons_math_robot_by_robot() -> None:
    rng = np.random.default_rng(0)
    goal = np.array([27.0, 27.0])
    pose = rng.normal(10.0, 20.0, (200, 3))
    got = goal_bearing_distance(goal, pose, 40.0)
    for (x, y, _), (bearing, distance) in zip(pose.tolist(), got.tolist(), strict=True):
        dx, dy = 27.0 - x, 27.0 - y
        assert bearing == math.atan2(dy, dx) and distance == min(math.hypot(dx, dy), 40.0)
    assert (got[:, 1] == 40.0).any() and (got[:, 1] < 40.0).any()


def test_reset_with_a_seed_is_deterministic_and_seeds_differ() -> None:
    env = make()
    actions = np.random.default_rng(1).random((400, 4))
    a = episode(env, 7, lambda k: actions[k])
    b = episode(env, 7, lambda k: actions[k])
    c = episode(env, 8, lambda k: actions[k])
    assert len(a) == len(b)
    for (oa, ra, *_), (ob, rb, *_) in zip(a, b, strict=True):
        assert np.array_equal(oa, ob) and ra == rb
    assert not all(
        np.array_equal(x[0], y[0]) for x, y in zip(a, c, strict=False)
    )  # navigator noise is seeded


def test_an_action_maps_to_the_configured_gain_ranges() -> None:
    ranges = {"obstacle_gain": [0.0, 2.0], "goal_gain": [0.5, 1.5], "noise_gain": [0.0, 0.5],
              "noise_persistence": [1.0, 11.0]}
    env = make(config=sins.Config(ranges=ranges, trial={"time_limit": 20.0}))
    env.reset(seed=0)
    assert env.gains == env.config.params.to_params()
    env.step(np.array([0.0, 1.0, 0.5, 0.25]))
    assert env.gains == SchemaParams(0.0, 1.5, 0.25, 3.5)
    env.step(np.array([-3.0, 7.0, 1.0, 0.0]))  # clipped to [0, 1]
    assert env.gains == SchemaParams(0.0, 1.5, 0.5, 1.0)


def test_one_step_is_one_control_interval() -> None:
    env = make(config=sins.Config(learner={"control_interval": 0.5}, trial={"time_limit": 20.0}))
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.full(4, 0.5))
    assert info["time"] == pytest.approx(0.5) and len(env.interval_percepts) == 5


def test_terminated_at_the_goal(make_world: Callable[..., World]) -> None:
    env = make(make_world(12.0, 6.0), SHORT)
    toward = np.array([0.0, 1.0, 0.0, 0.0])  # all goal gain: straight there
    steps = episode(env, 0, lambda k: toward)
    *_, (obs, _, terminated, truncated, info) = steps
    assert terminated and not truncated and obs[5] <= env.config.trial.goal_tolerance
    assert env.result is not None and env.result.reached and env.result.time == info["time"]
    assert info["time"] < 20.0 and steps[0][1] > 0.9  # full speed towards the goal: ρ ≈ 0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(toward)


def test_truncated_at_the_time_limit() -> None:
    env = make(config=sins.Config(trial={"time_limit": 3.0}))
    steps = episode(env, 0, lambda k: np.full(4, 0.5))
    assert len(steps) == 3 and [s[3] for s in steps] == [False, False, True]
    assert not any(s[2] for s in steps)
    assert steps[-1][4]["time"] == pytest.approx(3.0)
    assert env.result is not None and not env.result.reached and env.result.time == 3.0


def test_render_modes_other_than_none_are_refused() -> None:
    with pytest.raises(ValueError, match="does not render"):
        NavigationEnv(WORLD, render_mode="human")


@pytest.mark.parametrize(
    "settings",
    [{}, {"stuck_window": 5}],
    ids=["default", "stuck-window"],
)
def test_a_sins_learner_through_the_env_runs_the_trials_of_run_trials(
    settings: dict[str, object],
) -> None:
    """Same body, navigator and learner streams ⇒ the very trials the agent loop runs, and
    the env's rewards are 1 − ρ of the learner's own cycles, whichever outcome rule the
    configuration chooses (rules that remember the trial included)."""
    world = sins.load_world(WORLD)
    config = sins.Config(trial={"time_limit": 150.0}, learner=settings)
    direct, through_env = sins.SinsLearner(config), sins.SinsLearner(config)
    cycles: list[CycleRecord] = []
    through_env.on_cycle = cycles.append
    env, policy = make(world, config), SinsPolicy(through_env)
    for seed in (10, 11):
        expected = run_one_trial(world, config, direct, np.random.default_rng(seed))
        _, agent_rng = np.random.default_rng(seed).spawn(2)
        _, learner_rng = agent_rng.spawn(2)
        cycles.clear()
        env.reset(seed=seed)
        action, rewards = policy.begin(env, learner_rng), []
        while True:
            _, reward, terminated, truncated, _ = env.step(action)
            rewards.append(reward)
            if terminated or truncated:
                policy.end(terminated)
                break
            action = policy.act(env)
        assert env.result is not None
        assert (env.result.time, env.result.collisions) == (expected.time, expected.collisions)
        assert np.array_equal(env.result.path, expected.path)
        assert rewards[: len(cycles)] == pytest.approx([c.reward for c in cycles], abs=1e-12)
    assert through_env.library.n_cases == direct.library.n_cases
    assert np.array_equal(through_env.library.cases, direct.library.cases)


def test_fixed_gains_act_at_config_params() -> None:
    env, fixed = make(), SinsPolicy(sins.FixedGains(SHORT))
    env.reset(seed=0)
    action = fixed.begin(env, np.random.default_rng(0))
    env.step(action)
    assert env.gains.as_array() == pytest.approx(SHORT.params.to_params().as_array())


def _example(monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    path = REPO / "examples" / "gym_fixed_vs_learned.py"
    spec = importlib.util.spec_from_file_location("gym_fixed_vs_learned", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # its dataclass looks itself up
    spec.loader.exec_module(module)
    return module


def test_the_example_compares_fixed_and_learned_gains(monkeypatch: pytest.MonkeyPatch) -> None:
    results = _example(monkeypatch).compare(WORLD, episodes=2, seed=1, config=SHORT)
    assert set(results) == {"fixed", "learned"}
    for runs in results.values():
        assert len(runs) == 2 and all(0.0 < r.time <= 20.0 and r.ret >= 0.0 for r in runs)


def test_the_examples_help_describes_every_option(monkeypatch: pytest.MonkeyPatch) -> None:
    parser = _example(monkeypatch).parser()
    options = [a for a in parser._actions if a.option_strings and a.dest != "help"]
    assert {a.dest for a in options} == {"world", "episodes", "seed"}
    assert all(a.help and len(a.help) > 15 for a in options)
    assert parser.description and "Navigation-v0" in parser.description
    with pytest.raises(SystemExit) as bad:
        parser.parse_args(["--episodes", "0"])
    assert bad.value.code == 2
