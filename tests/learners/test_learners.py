"""One registry builds the learner a configuration names (``sins.learners``); Learning
Momentum runs wherever SINS does (``sins run``, sweeps, the API, the Gym policy) and
refuses a library; fixed gains never decide."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import sins
from sins.agent.trials import run_one_trial
from sins.cbr.learner import SinsLearner
from sins.cbr.library import CaseLibrary, LibraryShape
from sins.cbr.settings import SinsSettings
from sins.cli import app
from sins.config import SinsConfig, TrialConfig
from sins.errors import InputError
from sins.learners import (
    LearnerEntry,
    entries,
    entry,
    learner_kinds,
    make_learner,
    register,
    with_learner,
)
from sins.learners.fixed import FixedGains, FixedSettings
from sins.momentum.learner import MomentumLearner
from sins.momentum.settings import MomentumSettings
from sins.sim.world import World
from sins.sweep.tasks import LearnerTask, run_learner

SHORT = TrialConfig(time_limit=3.0)
MOMENTUM = SinsConfig(learner={"kind": "momentum"}, trial=SHORT)
runner = CliRunner()


def test_the_config_chooses_the_learner() -> None:
    fixed = SinsConfig.model_validate({"learner": "fixed"})
    chosen = [make_learner(c) for c in (SinsConfig(), MOMENTUM, fixed)]
    assert [type(learner) for learner in chosen] == [SinsLearner, MomentumLearner, FixedGains]
    assert [c.learner.kind for c in (SinsConfig(), MOMENTUM, fixed)] == [
        "sins",
        "momentum",
        "fixed",
    ]
    # the kind is the learner's own, and trials.csv's mode
    assert [learner.kind for learner in chosen] == ["sins", "momentum", "fixed"]
    assert chosen[2].intervals is None and chosen[2].experience == 0
    assert chosen[2].params == fixed.params.to_params()


def test_the_registry_knows_the_three_learners() -> None:
    assert learner_kinds()[:3] == ("sins", "momentum", "fixed")
    assert tuple(entries())[:3] == learner_kinds()[:3]
    defaults = {kind: entry(kind).defaults() for kind in ("sins", "momentum", "fixed")}
    models = [SinsSettings, MomentumSettings, FixedSettings]
    assert [type(d) for d in defaults.values()] == models
    assert list(defaults.values()) == [model() for model in models]
    assert entry("sins").persists and not entry("momentum").persists
    assert not entry("fixed").persists and not entry("fixed").learns
    assert entry("momentum").load_class() is MomentumLearner
    with pytest.raises(InputError, match=r"unknown learner 'momentun' \(did you mean 'momentum'"):
        entry("momentun")


def test_with_learner_swaps_the_learner_and_keeps_the_rest() -> None:
    config = SinsConfig(learner={"kind": "sins", "max_cases": 5}, trial=SHORT)
    assert with_learner(config, "sins") is config  # the same learner: unchanged
    moved = with_learner(config, "momentum")
    assert moved.learner == MomentumSettings()  # another learner: its defaults
    assert moved.trial == config.trial and moved.params == config.params
    assert with_learner(moved, "sins").learner == SinsSettings()


def test_a_registration_is_refused_under_a_taken_name() -> None:
    same = entries()["fixed"]
    register(same)  # the same entry again: a no-op
    assert entries()["fixed"] is same
    other = LearnerEntry("fixed", FixedSettings, "sins.learners.fixed:FixedGains", "other")
    with pytest.raises(ValueError, match="registered already"):
        register(other)
    with pytest.raises(ValueError, match="defaults to 'fixed', not 'fixd'"):
        register(LearnerEntry("fixd", FixedSettings, "sins.learners.fixed:FixedGains", "x"))
    assert entries()["fixed"] is same and "fixd" not in entries()


def test_a_library_is_for_sins_only() -> None:
    config = SinsConfig()
    assert isinstance(config.learner, SinsSettings)
    library = CaseLibrary(LibraryShape.from_config(config.learner, config.ranges), 1.0)
    learner = make_learner(config, library)
    assert isinstance(learner, SinsLearner) and learner.library is library
    with pytest.raises(InputError, match=r"Learning Momentum keeps no state between runs"):
        make_learner(MOMENTUM, library)
    with pytest.raises(InputError, match=r"Learning Momentum keeps no case library: drop"):
        sins.make_learner(MOMENTUM, library)


def test_a_sweep_learner_runs_momentum(tiny_world: World) -> None:
    task = LearnerTask(0, 0, 5, 2, MOMENTUM, tiny_world, ())
    result = run_learner(task)
    assert [r["mode"] for r in result.rows] == ["momentum", "momentum"]
    assert result.library is None
    again = run_learner(task)
    assert [r["time"] for r in again.rows] == [r["time"] for r in result.rows]


def test_the_api_runs_momentum(tiny_world: World) -> None:
    agent = sins.Momentum(SinsConfig(trial=SHORT))
    assert agent.config.learner.kind == "momentum"
    rows = sins.run_trials(tiny_world, agent, trials=2, seed=3)
    assert [(r.mode, r.experience) for r in rows] == [("momentum", 1), ("momentum", 2)]


def test_momentum_through_the_gym_env_runs_the_trial_of_the_agent_loop() -> None:
    gym = pytest.importorskip("sins.gym")
    world = sins.load_world(Path(__file__).resolve().parents[2] / "worlds" / "clutter15.yaml")
    config = SinsConfig(learner={"kind": "momentum"}, trial=TrialConfig(time_limit=30.0))
    direct, through = sins.Momentum(config), sins.Momentum(config)
    expected = run_one_trial(world, config, direct, np.random.default_rng(4))
    env, policy = gym.NavigationEnv(world, config), gym.SinsPolicy(through)
    _, agent_rng = np.random.default_rng(4).spawn(2)
    _, learner_rng = agent_rng.spawn(2)
    env.reset(seed=4)
    action = policy.begin(env, learner_rng)
    while True:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            policy.end(terminated)
            break
        action = policy.act(env)
    assert env.result is not None
    assert np.array_equal(env.result.path, expected.path)
    assert sum(through.counts.values()) > 0


@pytest.mark.parametrize(
    ("choose", "warning"),
    [
        (["--learner", "momentum"], None),
        (["--tuner", "momentum"], "--tuner is deprecated; use --learner momentum"),
    ],
)
def test_sins_run_learner_momentum(
    tmp_path: Path, tiny_world_file: Path, choose: list[str], warning: str | None
) -> None:
    out = tmp_path / "out"
    args = ["run", str(tiny_world_file), "--trials", "2", "--time-limit", "3", "--out", str(out)]
    result = runner.invoke(app, [*args, *choose])
    assert result.exit_code == 0, result.output
    text = (out / "trials.csv").read_text()
    assert text.count(",momentum,") == 2
    written = sins.load_config(out / "config.yaml")
    assert written.learner == MomentumSettings()
    if warning is None:
        assert "deprecated" not in result.stderr
    else:
        assert warning in result.stderr


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--learner", "momentum", "--library", "LIB"],
            "neither loads nor saves a case library: drop --library",
        ),
        (
            ["--learner", "momentum", "--trace", "TRACE"],
            "--trace records SINS' learning cycles; the momentum learner has none",
        ),
        (["--learner", "lm"], "--learner: unknown learner 'lm'; the learners are sins, momentum"),
    ],
)
def test_sins_run_refuses_what_momentum_cannot_do(
    tmp_path: Path, tiny_world_file: Path, extra: list[str], message: str
) -> None:
    extra = [
        str(tmp_path / "l.npz") if e == "LIB" else str(tmp_path / "t.csv") if e == "TRACE" else e
        for e in extra
    ]
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(tiny_world_file), "--out", str(out), *extra])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert not (out / "trials.csv").exists() and not (tmp_path / "l.npz").exists()


def test_the_learner_is_a_sweep_factor(tmp_path: Path, tiny_world_file: Path) -> None:
    import yaml

    from sins.sweep.grid import load_grid
    from sins.sweep.tasks import learner_tasks

    def grid(factors: dict[str, list[str]]) -> Path:
        grid_file = tmp_path / "grid.yaml"
        grid_file.write_text(
            yaml.safe_dump(
                {
                    "version": 2,
                    "factors": factors,
                    "worlds": [str(tiny_world_file)],
                    "learners": 1,
                    "trials": 1,
                    "time_limit": 2.0,
                }
            )
        )
        return grid_file

    kinds = load_grid(grid({"learner.kind": ["sins", "momentum", "fixed"]}))
    modes = {}
    for task in learner_tasks(kinds, list(kinds.learner_keys())):
        rows = run_learner(task).rows
        modes[task.config.learner.kind] = rows[0]["mode"]
    assert modes == {"sins": "sins", "momentum": "momentum", "fixed": "fixed"}
    # a learner's setting crossed with a learner without it is refused
    crossed = grid({"learner.kind": ["sins", "momentum"], "learner.strategy": ["squeezing"]})
    with pytest.raises(InputError, match=r"sets learner\.strategy, a setting the sins learner"):
        load_grid(crossed)
