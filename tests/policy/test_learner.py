"""The offline learners (``sins.policy.learner``): ``policy`` gives σ(W·x + b) of each
interval's inputs, ``tuned`` σ(b) every step, both deployed like any learner; a trial of
the policy is an episode of the search's vector env."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import sins
from sins.agent.body import Percept
from sins.agent.perception import Perceiver
from sins.agent.trials import run_one_trial
from sins.config import SinsConfig
from sins.errors import InputError
from sins.learners import entry, make_learner
from sins.policy.learner import PolicyLearner, TunedGains
from sins.policy.linear import linear_units, start_bias
from sins.sim.world import World
from tests.policy.conftest import BIAS, SHORT, WEIGHTS

GOAL = np.array([7.0, 7.0])
RANGES = SinsConfig().ranges.as_array()


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-z))


def _config(kind: str, path: Path | None) -> SinsConfig:
    return SinsConfig(learner={"kind": kind, "policy": None if path is None else str(path)})


def test_the_policy_sets_sigma_of_w_x_plus_b(
    policy_file: Callable[..., Path], percept: Callable[..., Percept]
) -> None:
    learner = make_learner(_config("policy", policy_file()))
    assert isinstance(learner, PolicyLearner) and learner.intervals is not None
    interval = Perceiver("high", 0.5, 0.1, 2.0)
    interval.reset(np.array([1.0, 1.0]), GOAL)
    for k in range(1, 11):  # 1 s along +x at 0.25 m/s, six of 24 sensors near
        interval.add(percept(1.0 + 0.025 * k, 1.0, near=6), 0)
    gains = learner.end_interval(interval, percept(1.25, 1.0)).as_array()
    x = interval.inputs()
    np.testing.assert_allclose(x[:3], [0.25, 0.5, 0.5])
    low, span = RANGES[:, 0], RANGES[:, 1] - RANGES[:, 0]
    np.testing.assert_allclose(gains, low + _sigmoid(WEIGHTS @ x + BIAS) * span, rtol=1e-12)
    # the obstacle gain by hand: σ(1 · 0.25 + 0) of [0, 1]
    assert gains[0] == pytest.approx(1.0 / (1.0 + np.exp(-0.25)))


def test_a_trial_begins_with_the_first_percepts_inputs(
    policy_file: Callable[..., Path], percept: Callable[..., Percept]
) -> None:
    learner = make_learner(_config("policy", policy_file()))
    start = percept(1.0, 1.0, near=12)
    gains = learner.begin_trial(GOAL, start, 0.5, np.random.default_rng(0)).as_array()
    x = np.array([0.5, 0.0, 0.0, 0.5])  # half the ring near, no motion yet
    low, span = RANGES[:, 0], RANGES[:, 1] - RANGES[:, 0]
    np.testing.assert_allclose(gains, low + _sigmoid(WEIGHTS @ x + BIAS) * span, rtol=1e-12)


def test_tuned_gains_are_sigma_of_b_every_step(
    policy_file: Callable[..., Path], percept: Callable[..., Percept]
) -> None:
    learner = make_learner(_config("tuned", policy_file("fixed")))
    assert isinstance(learner, TunedGains) and learner.intervals is None
    gains = learner.begin_trial(GOAL, percept(1.0, 1.0), 0.5, np.random.default_rng(0))
    low, span = RANGES[:, 0], RANGES[:, 1] - RANGES[:, 0]
    np.testing.assert_allclose(gains.as_array(), low + _sigmoid(BIAS) * span, rtol=1e-12)
    assert learner.dead_ends("anywhere") is None and learner.experience == 0


@pytest.mark.parametrize("kind", ["policy", "tuned"])
def test_without_a_file_the_gains_stay_at_params(
    kind: str, percept: Callable[..., Percept]
) -> None:
    config = SinsConfig(learner=kind, params={"goal_gain": 1.7})
    learner = make_learner(config)
    assert learner.intervals is None
    first = learner.begin_trial(GOAL, percept(1.0, 1.0), 0.5, np.random.default_rng(0))
    assert first == config.params.to_params()


def test_the_learners_are_registered_and_learn_nothing() -> None:
    for kind in ("policy", "tuned"):
        found = entry(kind)
        assert not found.learns and not found.persists
        assert found.defaults().kind == kind


def test_a_file_of_the_other_kind_is_refused(policy_file: Callable[..., Path]) -> None:
    with pytest.raises(InputError, match="the tuned learner deploys it"):
        make_learner(_config("policy", policy_file("fixed")))
    with pytest.raises(InputError, match="no such file"):
        make_learner(_config("tuned", Path("/nonexistent/p.npz")))


def test_a_rows_gains_are_the_same_alone_and_in_a_batch() -> None:
    rng = np.random.default_rng(7)
    weights, bias, x = rng.normal(size=(257, 4, 4)), rng.normal(size=(257, 4)), rng.random((257, 4))
    batch = linear_units(weights, bias, x)
    alone = np.stack([linear_units(weights[i : i + 1], bias[i : i + 1], x[i : i + 1])[0]
                      for i in range(257)])
    assert batch.tobytes() == alone.tobytes()
    assert start_bias(np.array([0.5, 1.25, 0.5, 10.5]), RANGES).tolist() == [0.0] * 4


def test_a_trial_of_the_policy_is_an_episode_of_the_vector_env(
    policy_file: Callable[..., Path], tiny_world: World
) -> None:
    """What the search measures is what ``sins run --learner policy`` runs: the same seed
    gives the same time, bit for bit."""
    seeding = pytest.importorskip("gymnasium.utils.seeding")
    from sins.policy.rollout import Rollouts

    config = SHORT.model_copy(update={"learner": _config("policy", policy_file()).learner})
    learner = make_learner(config)
    assert isinstance(learner, PolicyLearner) and learner.policy is not None
    policy = learner.policy
    with Rollouts([tiny_world], config) as rollouts:
        episodes = rollouts.run(policy.weights[None], policy.bias[None],
                                np.array([[3, 4]], dtype=np.uint64))
    assert episodes.reached.all()
    for e, seed in enumerate((3, 4)):
        trial = run_one_trial(tiny_world, config, learner, seeding.np_random(seed)[0])
        assert trial.time == episodes.times[0, 0, e]
        assert trial.reached


def test_sins_run_trials_deploys_it(policy_file: Callable[..., Path], tiny_world: World) -> None:
    config = SHORT.model_copy(update={"learner": _config("tuned", policy_file("fixed")).learner})
    rows = sins.run_trials(tiny_world, sins.make_learner(config), trials=2, seed=1, config=config)
    assert [r.mode for r in rows] == ["tuned", "tuned"]
