"""One place builds the tuner a configuration asks for; Learning Momentum runs wherever
SINS does (``sins run``, sweeps, the API, the Gym policy) and refuses a library."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import sins
from sins.agent.trial import StaticTuner
from sins.agent.trials import run_one_trial
from sins.cbr.library import CaseLibrary, LibraryShape
from sins.cbr.tuner import SinsTuner
from sins.cli import app
from sins.config import SinsConfig, TrialConfig
from sins.errors import InputError
from sins.momentum.tuner import MomentumTuner
from sins.sim.world import World
from sins.sweep.tasks import LearnerTask, run_learner
from sins.tuners import make_tuner, tuner_kind, tuner_mode

SHORT = TrialConfig(time_limit=3.0)
MOMENTUM = SinsConfig(tuner="momentum", trial=SHORT)
runner = CliRunner()


def test_the_config_chooses_the_tuner() -> None:
    assert isinstance(make_tuner(SinsConfig()), SinsTuner)
    assert isinstance(make_tuner(MOMENTUM), MomentumTuner)
    fixed = SinsConfig.model_validate({"tuner": "momentum", "cbr": {"enabled": False}})
    assert isinstance(make_tuner(fixed), StaticTuner)  # cbr.enabled: false wins
    assert [tuner_kind(c) for c in (SinsConfig(), MOMENTUM, fixed)] == [
        "sins",
        "momentum",
        "static",
    ]
    assert [tuner_mode(c) for c in (SinsConfig(), MOMENTUM, fixed)] == [
        "learning",
        "momentum",
        "static",
    ]


def test_a_library_is_for_sins_only() -> None:
    config = SinsConfig()
    library = CaseLibrary(LibraryShape.from_config(config.cbr, config.ranges), 1.0)
    tuner = make_tuner(config, library)
    assert isinstance(tuner, SinsTuner) and tuner.library is library
    with pytest.raises(
        InputError, match=r"Learning Momentum .* neither loads nor saves a case library"
    ):
        make_tuner(MOMENTUM, library)


def test_a_sweep_learner_runs_momentum(tiny_world: World) -> None:
    task = LearnerTask(0, 0, 5, 2, MOMENTUM, tiny_world, ())
    result = run_learner(task)
    assert [r["mode"] for r in result.rows] == ["momentum", "momentum"]
    assert result.library is None
    again = run_learner(task)
    assert [r["time"] for r in again.rows] == [r["time"] for r in result.rows]


def test_the_api_runs_momentum(tiny_world: World) -> None:
    agent = sins.Momentum(SinsConfig(trial=SHORT))
    assert agent.config.tuner == "momentum"
    rows = sins.run_trials(tiny_world, agent, trials=2, seed=3)
    assert [(r.mode, r.experience) for r in rows] == [("momentum", 1), ("momentum", 2)]


def test_momentum_through_the_gym_env_runs_the_trial_of_the_agent_loop() -> None:
    gym = pytest.importorskip("sins.gym")
    world = sins.load_world(Path(__file__).resolve().parent.parent / "worlds" / "clutter15.yaml")
    config = SinsConfig(tuner="momentum", trial=TrialConfig(time_limit=30.0))
    direct, through = sins.Momentum(config), sins.Momentum(config)
    expected = run_one_trial(world, config, direct.tuner, np.random.default_rng(4))
    env, policy = gym.NavigationEnv(world, config), gym.SinsPolicy(through)
    _, agent_rng = np.random.default_rng(4).spawn(2)
    _, tuner_rng = agent_rng.spawn(2)
    env.reset(seed=4)
    action = policy.begin(env, tuner_rng)
    while True:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            policy.end(terminated)
            break
        action = policy.act(env)
    assert env.result is not None
    assert np.array_equal(env.result.path, expected.path)
    assert sum(through.tuner.counts.values()) > 0


def test_sins_run_tuner_momentum(tmp_path: Path, tiny_world_file: Path) -> None:
    out = tmp_path / "out"
    args = ["run", str(tiny_world_file), "--trials", "2", "--time-limit", "3", "--out", str(out)]
    result = runner.invoke(app, [*args, "--tuner", "momentum"])
    assert result.exit_code == 0, result.output
    text = (out / "trials.csv").read_text()
    assert text.count(",momentum,") == 2
    assert "tuner: momentum" in (out / "config.yaml").read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--tuner", "momentum", "--library", "LIB"],
            "neither loads nor saves a case library: drop --library",
        ),
        (["--tuner", "momentum", "--trace", "TRACE"], "no case-based learning cycles to --trace"),
        (["--tuner", "lm"], "--tuner 'lm': choose sins or momentum"),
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


def test_the_tuner_is_a_sweep_factor(tmp_path: Path, tiny_world_file: Path) -> None:
    import yaml

    from sins.sweep.grid import load_grid
    from sins.sweep.tasks import learner_tasks

    grid_file = tmp_path / "grid.yaml"
    grid_file.write_text(
        yaml.safe_dump(
            {
                "factors": {"tuner": ["sins", "momentum"], "momentum.strategy": ["squeezing"]},
                "worlds": [str(tiny_world_file)],
                "learners": 1,
                "trials": 1,
                "time_limit": 2.0,
            }
        )
    )
    grid = load_grid(grid_file)
    modes = {}
    for task in learner_tasks(grid, list(grid.learner_keys())):
        rows = run_learner(task).rows
        modes[rows[0]["tuner"]] = rows[0]["mode"]
    assert modes == {"sins": "learning", "momentum": "momentum"}
