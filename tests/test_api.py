"""The public API (``import sins``): the issue's example verbatim, its agreement with
``sins run``, and what each public name promises."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sins
from sins.agent.body import Body
from sins.agent.trials import TRIAL_COLUMNS, sim_body
from sins.runner import RunRequest, execute_run, prepare_run

REPO = Path(__file__).resolve().parents[1]
WORLD = REPO / "worlds" / "clutter15.yaml"


@pytest.fixture
def in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working directory holding nothing but ``worlds/`` (so the example's relative
    paths work and its ``lib.npz`` lands in ``tmp_path``)."""
    (tmp_path / "worlds").symlink_to(REPO / "worlds")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_example_runs_verbatim(in_tmp: Path) -> None:
    import sins

    world = sins.load_world("worlds/clutter15.yaml")  # str or Path
    config = sins.Config()  # defaults; sins.load_config(path) reads YAML
    learner = sins.make_learner(config)  # config.learner: SINS, an empty library
    fixed = sins.FixedGains(config)  # the non-learning navigator (config.params)
    records = sins.run_trials(world, learner, trials=5, seed=1, config=config)
    records[0].time, records[0].reached, records[0].collisions, records[0].experience
    learner.library.save("lib.npz")  # atomic, as the CLI does
    library = sins.CaseLibrary.load("lib.npz")  # validated, as the CLI does
    again = sins.run_trials(
        world, sins.SinsLearner(config, library=library), trials=1, seed=1, config=config
    )
    assert again[0].experience == 6
    trials_dataframe = pd.DataFrame(records)
    result = sins.analyze(trials_dataframe)  # the analysis without files

    assert [r.experience for r in records] == [1, 2, 3, 4, 5]
    assert all(r.reached and r.time < config.trial.time_limit for r in records)
    assert (in_tmp / "lib.npz").is_file() and library.experience == 6 and library.n_cases > 0
    assert list(trials_dataframe.columns) == list(TRIAL_COLUMNS)
    assert "model" in result.ran and "coefficients" in result.tables
    assert sorted(in_tmp.iterdir()) == [in_tmp / "lib.npz", in_tmp / "worlds"]  # no files
    assert fixed.params == config.params.to_params()


def test_the_api_runs_what_sins_run_runs(tmp_path: Path) -> None:
    """Same rows (but the wall time) and a byte-identical library, then the same
    continued trial."""
    lib_cli, lib_api = tmp_path / "cli" / "lib.npz", tmp_path / "lib.npz"
    for trials in (3, 1):
        request = RunRequest(
            world_file=WORLD, trials=trials, seed=4, learner="sins", out=tmp_path / "cli",
            library=lib_cli,
        )
        execute_run(prepare_run(request))
    cli = pd.read_csv(tmp_path / "cli" / "trials.csv")

    learner = sins.SinsLearner(sins.Config())
    rows = sins.run_trials(WORLD, learner, trials=3, seed=4)
    learner.library.save(lib_api)
    rows += sins.run_trials(
        WORLD, sins.SinsLearner(sins.Config(), library=sins.CaseLibrary.load(lib_api)),
        trials=1, seed=4,
    )
    api = pd.DataFrame(rows)
    # ``trial``: the API numbers each call's trials, sins run the rows of its --out
    assert list(api["trial"]) == [1, 2, 3, 1] and list(cli["trial"]) == [1, 2, 3, 4]
    pd.testing.assert_frame_equal(
        api.drop(columns=["wall_time", "trial"]).astype(str),
        cli.drop(columns=["wall_time", "trial"]).astype(str),
    )
    sins.CaseLibrary.load(lib_api)  # still loads after another learner used it


def test_a_saved_library_is_the_cli_library_byte_for_byte(tmp_path: Path) -> None:
    request = RunRequest(
        world_file=WORLD, trials=2, seed=2, learner="sins", out=tmp_path / "cli",
        library=tmp_path / "cli.npz",
    )
    execute_run(prepare_run(request))
    learner = sins.SinsLearner(sins.Config())
    sins.run_trials(WORLD, learner, trials=2, seed=2)
    learner.library.save(tmp_path / "api.npz")
    assert (tmp_path / "api.npz").read_bytes() == (tmp_path / "cli.npz").read_bytes()
    loaded = sins.CaseLibrary.load(str(tmp_path / "api.npz"))
    loaded.save(tmp_path / "again.npz")
    assert (tmp_path / "again.npz").read_bytes() == (tmp_path / "api.npz").read_bytes()


def test_load_world_takes_str_and_path_and_refuses_bad_files(tmp_path: Path) -> None:
    by_str, by_path = sins.load_world(str(WORLD)), sins.load_world(WORLD)
    assert np.array_equal(by_str.circles, by_path.circles) and by_str.name == by_path.name
    assert sins.load_world(WORLD).name == "clutter15"
    with pytest.raises(sins.InputError, match="no such file"):
        sins.load_world(tmp_path / "missing.yaml")


def test_load_config_reads_presets_and_files(tmp_path: Path) -> None:
    assert sins.load_config(None) == sins.Config()
    assert isinstance(sins.load_config("paper"), sins.Config)
    path = tmp_path / "c.yaml"
    path.write_text("trial: {time_limit: 30}\n")
    assert sins.load_config(path).trial.time_limit == 30.0
    path.write_text("trial: {time_limimt: 30}\n")
    with pytest.raises(sins.InputError, match="did you mean 'time_limit'"):
        sins.load_config(str(path))


def test_fixed_gains_run_the_static_navigator() -> None:
    config = sins.Config(params={"obstacle_gain": 0.9, "goal_gain": 1.0})
    fixed = sins.FixedGains(config)
    first = sins.run_trials(WORLD, fixed, trials=2, seed=3)
    second = sins.run_trials(WORLD, fixed, trials=2, seed=3)
    assert [r.experience for r in first] == [1, 2]  # no experience, as --learner fixed
    assert [r.time for r in first] == [r.time for r in second]
    assert {r.mode for r in first} == {"fixed"} and {r.n_cases for r in first} == {0}
    assert fixed.params.obstacle_gain == 0.9


def test_a_learner_continues_its_experience_and_learns_in_place() -> None:
    learner = sins.SinsLearner(sins.Config())
    sins.run_trials(WORLD, learner, trials=2, seed=1)
    assert learner.experience == 2 and learner.library.experience == 2
    rows = sins.run_trials(WORLD, learner, trials=1, seed=1)
    assert rows[0].experience == 3 and rows[0].n_cases == learner.library.n_cases


def test_a_library_of_another_shape_is_refused(tmp_path: Path) -> None:
    learner = sins.SinsLearner(sins.Config())
    sins.run_trials(WORLD, learner, trials=1, seed=1)
    learner.library.save(tmp_path / "lib.npz")
    other = sins.Config(learner={"max_cases": 7})
    with pytest.raises(sins.InputError, match="max_cases=20 but the config has max_cases=7"):
        sins.SinsLearner(other, library=sins.CaseLibrary.load(tmp_path / "lib.npz"))
    with pytest.raises(sins.InputError, match="max_cases"):
        sins.CaseLibrary.load(tmp_path / "lib.npz", other)
    with pytest.raises(sins.InputError, match="no such case library"):
        sins.CaseLibrary.load(tmp_path / "none.npz")


def test_a_loaded_library_takes_the_learners_reward_prior(tmp_path: Path) -> None:
    sins.CaseLibrary.empty(sins.Config()).save(tmp_path / "lib.npz")
    config = sins.Config(learner={"reward_prior": 0.25})
    learner = sins.SinsLearner(config, library=sins.CaseLibrary.load(tmp_path / "lib.npz"))
    assert learner.library.reward_prior == 0.25


def test_a_resetting_learners_library_can_still_be_saved(tmp_path: Path) -> None:
    learner = sins.SinsLearner(sins.Config(learner={"memory": "reset"}, trial={"time_limit": 5.0}))
    sins.run_trials(WORLD, learner, trials=2, seed=1)
    learner.library.save(tmp_path / "lib.npz")
    assert sins.CaseLibrary.load(tmp_path / "lib.npz").experience == 2


def test_run_trials_refuses_bad_arguments() -> None:
    learner = sins.SinsLearner(sins.Config())
    with pytest.raises(ValueError, match="trials must be an integer >= 1"):
        sins.run_trials(WORLD, learner, trials=0)
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        sins.run_trials(WORLD, learner, seed=-1)
    with pytest.raises(ValueError, match=r"config\.learner differs"):
        sins.run_trials(WORLD, learner, config=sins.Config(learner={"max_cases": 5}))
    assert learner.experience == 0


def test_run_trials_takes_the_runs_time_limit_from_config() -> None:
    short = sins.Config(trial={"time_limit": 2.0})
    rows = sins.run_trials(WORLD, sins.SinsLearner(sins.Config()), trials=1, seed=1, config=short)
    assert rows[0].time == 2.0 and not rows[0].reached


def test_run_trials_drives_the_bodies_a_factory_makes() -> None:
    world, config = sins.load_world(WORLD), sins.Config(trial={"time_limit": 20.0})
    made: list[np.random.Generator] = []
    default = sim_body(world, config)

    def body(rng: np.random.Generator) -> Body:
        made.append(rng)
        return default(rng)

    with_factory = sins.run_trials(world, sins.FixedGains(config), trials=2, seed=5, body=body)
    plain = sins.run_trials(world, sins.FixedGains(config), trials=2, seed=5)
    assert len(made) == 2
    assert [r.path_length for r in with_factory] == [r.path_length for r in plain]


def test_analyze_takes_rows_or_a_frame_and_refuses_what_it_cannot_analyse() -> None:
    rows = sins.run_trials(WORLD, sins.SinsLearner(sins.Config()), trials=4, seed=2)
    by_rows, by_frame = sins.analyze(rows), sins.analyze(pd.DataFrame(rows))
    pd.testing.assert_frame_equal(
        by_rows.tables["coefficients"], by_frame.tables["coefficients"]
    )
    with pytest.raises(sins.InputError, match="experience"):
        sins.analyze(pd.DataFrame({"time": [1.0, 2.0]}))


def test_every_public_name_is_documented_and_reachable() -> None:
    for name in sins.__all__:
        value = getattr(sins, name)
        assert name in dir(sins)
        if name != "__version__":
            assert (value.__doc__ or "").strip(), name
    for cls in (sins.SinsLearner, sins.Momentum, sins.FixedGains, sins.CaseLibrary):
        for member, value in vars(cls).items():
            if not member.startswith("_") and (callable(value) or isinstance(value, property)):
                assert (getattr(cls, member).__doc__ or "").strip(), member
    with pytest.raises(AttributeError):
        sins.no_such_name  # noqa: B018
    with pytest.warns(DeprecationWarning, match="sins.Learner is now sins.SinsLearner"):
        assert sins.Learner is sins.SinsLearner


def test_import_sins_is_light() -> None:
    code = (
        "import sys, sins; heavy = ('numpy', 'pandas', 'matplotlib', 'dask', 'statsmodels',"
        " 'pymunk', 'scipy'); print([m for m in heavy if m in sys.modules]);"
        " sins.SinsLearner; print([m for m in ('matplotlib', 'dask', 'statsmodels', 'pandas')"
        " if m in sys.modules])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out == ["[]", "[]"]
