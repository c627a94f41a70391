"""The native vector env (sins.gym.vector): env i is a single NavigationEnv seeded
seed + i, bit for bit, across episode ends and Gymnasium's next-step autoreset."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import sins
import sins.gym
from sins.gym import NavigationEnv
from sins.gym.vector import NavigationVectorEnv
from sins.sim.fleet import MAX_FLEET
from sins.sim.world import World, world_from_dict

ROOT = Path(__file__).resolve().parents[2]
CLUTTER = ROOT / "worlds" / "clutter15.yaml"
TOWARD = np.array([0.0, 1.0, 0.0, 0.0])  # all goal gain: straight to the goal
WILD = np.array([0.0, 1.0, 1.0, 1.0])  # no avoidance, full persistent noise: bumps


def corridor() -> World:
    """A small arena with discs beside the straight line from start to goal: the goal
    is reachable within a short time limit, and noisy gains without a safety margin
    bump into the discs."""
    data: dict[str, Any] = {
        "arena": {"width": 14.0, "height": 8.0},
        "start": [2.0, 4.0],
        "goal": [12.0, 4.0],
        "obstacles": [
            {"x": 5.0, "y": 2.9, "r": 0.5},
            {"x": 7.0, "y": 5.2, "r": 0.6},
            {"x": 9.5, "y": 3.0, "r": 0.5},
        ],
    }
    return world_from_dict(data, "corridor.yaml", name="corridor")


def config(limit: float, margin: float | None = None, **sections: Any) -> sins.Config:
    """Trials of ``limit`` s, more ``sections`` (``learner={...}``); a safety ``margin`` of 0
    lets a robot bump into what it does not avoid."""
    navigator = {} if margin is None else {"safety_margin": margin}
    return sins.Config(trial={"time_limit": limit}, navigator=navigator, **sections)


def make_vec(num_envs: int, world: World | Path, cfg: sins.Config) -> NavigationVectorEnv:
    env = gymnasium.make_vec(
        sins.gym.ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point",
        world=world, config=cfg,
    )
    assert isinstance(env, NavigationVectorEnv)
    return env


def action_plan(num_envs: int, steps: int) -> np.ndarray:
    """``(steps, num_envs, 4)``: env 0 heads for the goal, env 1 bumps around, the
    others act at random."""
    plan = np.random.default_rng(5).random((steps, num_envs, 4))
    plan[:, 0] = TOWARD
    plan[:, 1] = WILD
    return plan


def single_run(
    env: NavigationEnv, seed: int, actions: np.ndarray, reseed: dict[int, int | None]
) -> list[tuple[Any, ...]]:
    """What env ``i`` of a vector env should give: ``reset(seed)``, then each action as
    ``SyncVectorEnv`` with next-step autoreset steps one env; ``reseed`` maps a step to
    the seed of a ``reset`` called before it."""
    out: list[tuple[Any, ...]] = [env.reset(seed=seed)]
    pending = False
    for k, action in enumerate(actions):
        if k in reseed:
            out.append(env.reset(seed=reseed[k]))
            pending = False
        if pending:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
        else:
            out.append(env.step(action))
        pending = bool(out[-1][2] or out[-1][3])
    return out


def vector_run(
    env: NavigationVectorEnv, seed: int, plan: np.ndarray, reseed: dict[int, list[int | None]]
) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = [env.reset(seed=seed)]
    for k, actions in enumerate(plan):
        if k in reseed:
            out.append(env.reset(seed=reseed[k]))
        out.append(env.step(actions))
    return out


def same_info(vector: dict[str, Any], i: int, single: dict[str, Any]) -> None:
    assert set(vector) == {"time", "_time", "collisions", "_collisions"}
    assert vector["_time"][i] and vector["_collisions"][i]
    assert vector["time"][i] == single["time"] and vector["collisions"][i] == single["collisions"]


def same_as_single(
    got: list[tuple[Any, ...]], i: int, want: list[tuple[Any, ...]]
) -> list[tuple[int, bool, bool, int]]:
    """Assert that env ``i`` of the vector run ``got`` is the single run ``want``, bit for
    bit; returns ``(call, terminated, truncated, collisions)`` of each of its steps."""
    assert len(want) == len(got)
    steps = []
    for k, (w, g) in enumerate(zip(want, got, strict=True)):
        assert g[0][i].tobytes() == w[0].tobytes()  # bit-identical observations
        if len(w) == 2:  # a reset
            same_info(g[1], i, w[1])
            continue
        assert g[1][i] == w[1] and g[2][i] == w[2] and g[3][i] == w[3]
        same_info(g[4], i, w[4])
        steps.append((k, bool(w[2]), bool(w[3]), int(w[4]["collisions"])))
    return steps


CASES: dict[str, dict[str, Any]] = {
    "default": {},
    "stuck-window": {"learner": {"stuck_window": 3}},
    "low-level": {"learner": {"representation": "low"}},
    "noisy-robot": {"robot": {"sonar": {"noise_sd": 0.05}, "odometry_noise": 0.02}},
    "drifting-differential": {"robot": {
        "sonar": {"noise_sd": 0.05}, "odometry_noise": 0.02, "odometry_scale_sd": 0.03,
        "odometry_heading_sd": 0.1, "wheel_slip": 0.7, "drive": "differential"}},
    "realistic-sonar": {"robot": {"sonar": {
        "beam_width": 30.0, "beam_rays": 4, "critical_angle": 10.0, "noise_sd": 0.01,
        "noise_range": 0.01, "dropout": 0.01, "blanking": 0.15, "sweep_steps": 4}}},
}
CORRIDOR_LIMITS = {"drifting-differential": 25.0}
"""Longer corridor trials than 20 s: the drifting differential robot heading straight for
the goal takes 21.9 s to reach it (its believed straight line is a curve)."""


@pytest.mark.parametrize("world", ["corridor", "clutter15"])
@pytest.mark.parametrize("case", list(CASES))
def test_each_env_is_a_single_env_seeded_seed_plus_i(world: str, case: str) -> None:
    n, steps, seed = 5, 45, 10
    sections = CASES[case]
    where: World | Path = corridor() if world == "corridor" else CLUTTER
    limit = CORRIDOR_LIMITS.get(case, 20.0)
    cfg = config(limit, 0.0, **sections) if world == "corridor" else config(6.0, **sections)
    plan = action_plan(n, steps)
    reseed: dict[int, list[int | None]] = {30: [None, 3, None, 4, 99]}
    got = vector_run(make_vec(n, where, cfg), seed, plan, reseed)
    ends = {"terminated": 0, "truncated": 0, "collisions": 0}
    ended = set()
    for i in range(n):
        want = single_run(
            NavigationEnv(where, cfg), seed + i, plan[:, i],
            {k: v[i] for k, v in reseed.items()},
        )
        for _, terminated, truncated, collisions in same_as_single(got, i, want):
            ends["terminated"] += terminated
            ends["truncated"] += truncated
            if terminated or truncated:
                ended.add(i)
            ends["collisions"] = max(ends["collisions"], collisions)
    assert ended == set(range(n)) and ends["truncated"] > 0  # episodes end, autoreset
    if world == "corridor":
        assert ends["terminated"] >= 1 and ends["collisions"] > 0


def test_64_envs_are_64_single_envs_through_mixed_episode_ends() -> None:
    """The batch the benchmark runs: every env's numbers alone and among 63 others, as
    episodes end at the goal or the limit at different steps, some envs autoreset while
    the rest go on, and some are reseeded in the middle."""
    n, steps, seed = 64, 40, 3
    cfg = config(24.0, 0.0)
    plan = action_plan(n, steps)
    plan[:, 2::3] = TOWARD  # a third head straight for the goal, the others wander
    reseed: dict[int, list[int | None]] = {25: [7 * i if i % 5 == 0 else None for i in range(n)]}
    got = vector_run(make_vec(n, corridor(), cfg), seed, plan, reseed)
    ended_at: dict[int, set[int]] = {}
    how = set()
    for i in range(n):
        want = single_run(
            NavigationEnv(corridor(), cfg), seed + i, plan[:, i],
            {k: v[i] for k, v in reseed.items()},
        )
        for k, terminated, truncated, _ in same_as_single(got, i, want):
            if terminated or truncated:
                ended_at.setdefault(k, set()).add(i)
                how.add("terminated" if terminated else "truncated")
    assert how == {"terminated", "truncated"}
    assert len(ended_at) > 1  # episodes end at several steps ...
    assert any(0 < len(envs) < n for envs in ended_at.values())  # ... while others go on


def test_it_matches_gymnasiums_own_sync_vector_env() -> None:
    """Same observations, rewards, flags and infos (keys, masks, dtypes) as
    ``make_vec(..., vectorization_mode="sync")`` over ``NavigationEnv`` copies."""
    n, cfg = 4, config(20.0)
    kwargs = {"num_envs": n, "world": corridor(), "config": cfg}
    sync = gymnasium.make_vec(sins.gym.ENV_ID, vectorization_mode="sync", **kwargs)
    native = make_vec(n, corridor(), cfg)
    for a, b in zip(
        vector_run(sync, 2, action_plan(n, 30), {}),  # type: ignore[arg-type]
        vector_run(native, 2, action_plan(n, 30), {}),
        strict=True,
    ):
        for x, y in zip(a[:-1], b[:-1], strict=True):
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes()
        assert a[-1].keys() == b[-1].keys()
        for key in a[-1]:
            assert a[-1][key].dtype == b[-1][key].dtype
            assert np.array_equal(a[-1][key], b[-1][key])
    sync.close()


def test_autoreset_is_next_step_and_ignores_the_action() -> None:
    env = make_vec(2, corridor(), config(2.0))
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    first, _ = env.reset(seed=0)
    env.step(np.full((2, 4), 0.5))
    _, _, terminated, truncated, _ = env.step(np.full((2, 4), 0.5))
    assert truncated.all() and not terminated.any()  # 2 s: two intervals
    obs, reward, terminated, truncated, info = env.step(np.array([TOWARD, WILD]))
    assert not terminated.any() and not truncated.any() and (reward == 0.0).all()
    assert (info["time"] == 0.0).all()
    assert env.results[0] is not None and env.results[0].time == 2.0
    # The new episodes go on from each env's own stream, whatever the ignored actions.
    again = make_vec(2, corridor(), config(2.0))
    again.reset(seed=0)
    for _ in range(2):
        again.step(np.full((2, 4), 0.5))
    assert np.array_equal(again.step(np.zeros((2, 4)))[0], obs)
    assert np.array_equal(obs[:, 4:], first[:, 4:])  # back at the start


def test_a_reset_mask_resets_only_those_envs() -> None:
    env = make_vec(3, CLUTTER, config(20.0))
    env.reset(seed=1)
    moved, *_ = env.step(np.full((3, 4), 0.5))
    obs, info = env.reset(seed=7, options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(obs[[0, 2]], moved[[0, 2]])
    assert info["_time"].tolist() == [False, True, False]
    assert env.seeds == (1, 8, 3)
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(3, dtype=np.bool_)})
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": [True, False, True]})


# ------------------------------------------------------------- Gymnasium's contract
# gymnasium.utils.env_checker.check_env checks single envs only (Gymnasium 1.4 has no
# vector checker): these are its checks that apply to a vector env.


def test_it_is_a_gymnasium_vector_env_with_the_single_envs_spaces() -> None:
    env = make_vec(3, CLUTTER, config(20.0))
    single = NavigationEnv(CLUTTER, config(20.0))
    assert isinstance(env, VectorEnv) and env.unwrapped is env and env.num_envs == 3
    assert env.single_action_space == single.action_space
    assert env.single_observation_space == single.observation_space
    assert env.action_space.shape == (3, 4) and env.observation_space.shape == (3, 6)
    assert env.action_space.dtype == env.observation_space.dtype == np.float64
    assert env.spec is not None and env.spec.id == sins.gym.ENV_ID


def test_every_output_has_its_stated_type_shape_and_space() -> None:
    env = make_vec(4, CLUTTER, config(3.0))
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and isinstance(info, dict)
    for _ in range(8):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert obs.dtype == reward.dtype == np.float64 and reward.shape == (4,)
        assert terminated.dtype == truncated.dtype == np.bool_ and terminated.shape == (4,)
        assert ((reward >= 0.0) & (reward <= 1.0)).all()
        assert info["collisions"].dtype == np.int64 and info["_time"].all()


def test_reset_and_step_are_deterministic_and_do_not_reuse_their_data() -> None:
    env = make_vec(3, CLUTTER, config(20.0))
    plan = np.random.default_rng(2).random((5, 3, 4))
    a, b = vector_run(env, 4, plan, {}), vector_run(env, 4, plan, {})
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x[0], y[0]) and x[0] is not y[0]
    assert not np.array_equal(vector_run(env, 5, plan, {})[-1][0], a[-1][0])
    obs, _ = env.reset(seed=4)
    kept = obs.copy()
    env.step(plan[0])
    assert np.array_equal(obs, kept)  # the returned array is the caller's


def test_gymnasiums_vector_wrappers_accept_it() -> None:
    env = gymnasium.wrappers.vector.RecordEpisodeStatistics(make_vec(2, corridor(), config(2.0)))
    env.reset(seed=0)
    env.step(np.full((2, 4), 0.5))
    *_, info = env.step(np.full((2, 4), 0.5))
    assert info["_episode"].all() and info["episode"]["l"].tolist() == [2, 2]
    env.close()


def test_close_releases_the_engine() -> None:
    env = make_vec(2, CLUTTER, config(20.0))
    env.reset(seed=0)
    env.close()
    assert env.closed
    with pytest.raises(RuntimeError, match="closed"):
        env.step(np.zeros((2, 4)))
    env.close()  # twice is fine


# ------------------------------------------------------------- bad input


@pytest.mark.parametrize("num_envs", [0, -1, MAX_FLEET + 1])
def test_num_envs_out_of_range_is_refused(num_envs: int) -> None:
    with pytest.raises(ValueError, match=f"num_envs must be in 1..{MAX_FLEET}"):
        make_vec(num_envs, CLUTTER, config(20.0))


@pytest.mark.parametrize("num_envs", [2.0, "2", True])
def test_num_envs_must_be_an_integer(num_envs: object) -> None:
    with pytest.raises(ValueError, match="num_envs must be an integer"):
        NavigationVectorEnv(num_envs, CLUTTER)  # type: ignore[arg-type]


def test_bad_actions_are_refused_by_name() -> None:
    env = make_vec(2, CLUTTER, config(20.0))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 4)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\), expected \(2, 4\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        env.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="float array"):
        env.step([["a"] * 4] * 2)  # type: ignore[arg-type]
    bad = np.zeros((2, 4))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"envs \[1\] are not finite"):
        env.step(bad)
    bad[1, 2], bad[0, 0] = 0.0, np.inf
    with pytest.raises(ValueError, match=r"envs \[0\] are not finite"):
        env.step(bad)
    env.step(np.full((2, 4), 7.0))  # out of [0, 1]: clipped, as the single env does


def test_bad_seeds_and_render_modes_are_refused() -> None:
    env = make_vec(2, CLUTTER, config(20.0))
    with pytest.raises(ValueError, match="a list of 2 seeds"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="seed must be"):
        env.reset(seed="1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="seed must be"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="-3 is not a whole number"):
        env.reset(seed=[1, -3])
    with pytest.raises(ValueError, match="does not render"):
        NavigationVectorEnv(2, CLUTTER, render_mode="human")


# ------------------------------------------------------------- the example


def _example(monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    path = ROOT / "examples" / "vector_rollout.py"
    spec = importlib.util.spec_from_file_location("vector_rollout", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # its dataclass looks itself up
    spec.loader.exec_module(module)
    return module


def test_the_example_rolls_out_many_envs_through_autoresets(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    example = _example(monkeypatch)
    for policy in ("fixed", "random"):
        result = example.rollout(CLUTTER, num_envs=3, steps=7, policy=policy, config=config(3.0))
        assert result.env_steps == 21 and result.episodes == 6  # ends at 3 and 6 (7: reset)
        assert 0.0 < result.mean_reward <= 1.0 and result.cpu_seconds >= 0.0
    with pytest.raises(ValueError, match="policy"):
        example.rollout(CLUTTER, policy="greedy")


def test_the_examples_help_describes_every_option(monkeypatch: pytest.MonkeyPatch) -> None:
    parser = _example(monkeypatch).parser()
    options = [a for a in parser._actions if a.option_strings and a.dest != "help"]
    assert {a.dest for a in options} == {"world", "envs", "steps", "policy", "time_limit", "seed"}
    assert all(a.help and len(a.help) > 15 for a in options)
    for bad in (["--envs", "0"], ["--envs", str(MAX_FLEET + 1)], ["--steps", "x"],
                ["--time-limit", "nan"], ["--time-limit", "0"], ["--seed", "-1"]):
        with pytest.raises(SystemExit) as exit_:
            parser.parse_args(bad)
        assert exit_.value.code == 2

