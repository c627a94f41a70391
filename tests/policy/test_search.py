"""The offline search (``sins.policy.search``): deterministic for a seed on a tiny budget,
its budget bounded in one line each, and judging refused on development worlds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sins.errors import InputError
from sins.policy.file import load_policy, policy_bytes, save_policy
from sins.policy.search import SearchBudget, check_judging_worlds, train_policy
from sins.sim.world import World, world_from_dict
from tests.conftest import TINY_WORLD
from tests.policy.conftest import SHORT

pytest.importorskip("gymnasium")

TINY = SearchBudget(generations=2, population=4, episodes=2)


def _other_world() -> World:
    data = {**TINY_WORLD, "obstacles": TINY_WORLD["obstacles"][:2]}
    return world_from_dict(data, "other.yaml", name="other")


def test_the_same_seed_gives_the_same_file(tiny_world: World, tmp_path: Path) -> None:
    worlds = [tiny_world, _other_world()]
    seen: list[int] = []
    first = train_policy(worlds, budget=TINY, seed=5, config=SHORT,
                         on_generation=lambda g: seen.append(g.index))
    second = train_policy(worlds, budget=TINY, seed=5, config=SHORT)
    assert policy_bytes(first.policy) == policy_bytes(second.policy)
    assert first.generations == second.generations and seen == [1, 2]
    other = train_policy(worlds, budget=TINY, seed=6, config=SHORT)
    assert policy_bytes(other.policy) != policy_bytes(first.policy)
    path = tmp_path / "p.npz"
    save_policy(first.policy, path)
    held = load_policy(path)
    assert held.kind == "linear" and held.weights.shape == (4, 4)
    assert [w["name"] for w in held.training["worlds"]] == ["tiny", "other"]
    assert held.training["evaluation"]["policy_time"] == first.policy_time


def test_fixed_gains_search_the_bias_alone(tiny_world: World) -> None:
    found = train_policy([tiny_world], kind="fixed", budget=TINY, seed=1, config=SHORT)
    assert found.policy.kind == "fixed" and not found.policy.weights.any()
    assert found.policy.learner == "tuned"


def test_the_final_evaluation_runs_the_same_episodes_whatever_the_budget(
    tiny_world: World,
) -> None:
    short = train_policy([tiny_world], kind="fixed", budget=SearchBudget(1, 2, 1, evaluation=2),
                         seed=4, config=SHORT)
    longer = train_policy([tiny_world], kind="fixed", budget=SearchBudget(2, 4, 2, evaluation=2),
                          seed=4, config=SHORT)
    assert short.start_time == longer.start_time


def test_the_search_leaves_numpys_global_stream_alone(tiny_world: World) -> None:
    np.random.seed(123)  # noqa: NPY002 (the global stream is what is checked)
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    train_policy([tiny_world], kind="fixed", budget=SearchBudget(1, 2, 1), config=SHORT)
    assert (np.random.get_state()[1] == before).all()  # noqa: NPY002


@pytest.mark.parametrize(
    ("budget", "message"),
    [
        (SearchBudget(generations=0), "generations must be an integer in [1, 10000], got 0"),
        (SearchBudget(population=1), "population must be an integer in [2, 1024], got 1"),
        (SearchBudget(episodes=0), "episodes must be an integer in [1, 1024], got 0"),
        (SearchBudget(sigma=0.0), "sigma must be a finite number in (0, 10], got 0.0"),
        (SearchBudget(evaluation=0), "evaluation must be an integer in [1, 1024], got 0"),
        (SearchBudget(population=1024, episodes=8), "population 1024 × episodes 8 = 8192 "
         "episodes at once in a world, more than a vector env holds (4096)"),
    ],
)
def test_a_budget_outside_its_limits_is_one_line(
    tiny_world: World, budget: SearchBudget, message: str
) -> None:
    with pytest.raises(InputError) as err:
        train_policy([tiny_world], budget=budget, config=SHORT)
    assert str(err.value) == message


def test_bad_requests_are_one_line(tiny_world: World) -> None:
    with pytest.raises(InputError, match="kind: unknown policy kind 'tree'"):
        train_policy([tiny_world], kind="tree", config=SHORT)
    with pytest.raises(InputError, match="development worlds must be an integer in"):
        train_policy([], config=SHORT)
    with pytest.raises(InputError, match="tiny: the same development world as tiny"):
        train_policy([tiny_world, tiny_world], config=SHORT)
    with pytest.raises(InputError, match="seed must be an integer"):
        train_policy([tiny_world], seed=-1, config=SHORT)


def test_judging_on_a_development_world_is_refused(tiny_world: World) -> None:
    found = train_policy([tiny_world], kind="fixed", budget=SearchBudget(1, 2, 1), config=SHORT)
    with pytest.raises(InputError, match="tiny: a development world of this policy"):
        check_judging_worlds(found.policy, [_other_world(), tiny_world])
    check_judging_worlds(found.policy, [_other_world()])
