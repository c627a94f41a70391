"""The one trials.csv row schema (TrialRow) and what ``sins run`` records beside it: the
starting gains, the configuration's digest and ``config.yaml`` (a run replays from it),
the root seed, and the animation's frame progress."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sins.agent.trials import (
    BOOKKEEPING_COLUMNS,
    CONFIG_COLUMNS,
    GAIN_COLUMNS,
    OUTCOME_COLUMNS,
    TRIAL_COLUMNS,
    iter_trials,
    run_one_trial,
    sim_body,
    trial_rng,
)
from sins.config import (
    ParamsConfig,
    SinsConfig,
    TrialConfig,
    config_digest,
    config_yaml,
    load_config,
)
from sins.learners.fixed import FixedGains
from sins.runner import CONFIG_FILE, RunRequest, execute_run, prepare_run
from sins.sim.world import World


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_columns_are_outcomes_bookkeeping_or_configuration() -> None:
    parts = (*OUTCOME_COLUMNS, *BOOKKEEPING_COLUMNS, *CONFIG_COLUMNS)
    assert sorted(parts) == sorted(TRIAL_COLUMNS) and len(parts) == len(set(parts))
    assert GAIN_COLUMNS == tuple(ParamsConfig.model_fields)
    assert set(GAIN_COLUMNS) <= set(CONFIG_COLUMNS)
    assert TRIAL_COLUMNS[-1] == "wall_time" and "config_digest" in BOOKKEEPING_COLUMNS


def test_the_digest_is_short_stable_and_follows_every_value() -> None:
    base = SinsConfig()
    assert config_digest(base) == config_digest(SinsConfig())
    assert len(config_digest(base)) == 12 and int(config_digest(base), 16) >= 0
    changed = base.model_copy(update={"trial": TrialConfig(time_limit=299.0)})
    assert config_digest(changed) != config_digest(base)


def test_config_yaml_reads_back_to_the_same_configuration(tmp_path: Path) -> None:
    config = SinsConfig(params=ParamsConfig(goal_gain=0.7 + 0.2 + 0.1, noise_persistence=3.0))
    path = tmp_path / "config.yaml"
    path.write_text(config_yaml(config), encoding="utf-8")
    again = load_config(path)
    assert again == config and config_digest(again) == config_digest(config)
    assert config_yaml(again) == config_yaml(config)


def test_a_row_records_the_gains_and_digest(tiny_world: World, short_config: SinsConfig) -> None:
    config = short_config.model_copy(update={"params": ParamsConfig(goal_gain=0.75)})
    record = next(iter_trials(tiny_world, config, FixedGains(config), trials=1, seed=7))
    row = record.row(config, tiny_world, "fixed")
    assert tuple(row) == TRIAL_COLUMNS
    assert row["seed"] == 7 and row["experience"] == 1
    assert (row["obstacle_gain"], row["goal_gain"], row["noise_gain"]) == (0.5, 0.75, 0.5)
    assert row["noise_persistence"] == config.params.noise_persistence
    assert row["config_digest"] == config_digest(config)
    named = record.row(config, "create2", "sins")
    assert named["world"] == "create2" and named["clutter"] == ""
    # SINS' columns hold its settings, and nothing for a learner without them
    assert named["max_cases"] == config.learner.max_cases and row["max_cases"] == ""


def test_a_place_without_a_map_needs_a_goal_and_a_body(
    tiny_world: World, short_config: SinsConfig
) -> None:
    learner = FixedGains(short_config)
    with pytest.raises(ValueError, match="needs a body factory"):
        next(iter_trials("room", short_config, learner, trials=1, seed=1, goal=(1.0, 0.0)))
    with pytest.raises(ValueError, match="needs a goal"):
        next(iter_trials("room", short_config, learner, trials=1, seed=1,
                         body=sim_body(tiny_world, short_config)))


def test_a_named_place_runs_the_same_trial_as_its_world(
    tiny_world: World, short_config: SinsConfig
) -> None:
    """The robot's path through the loop (a name, a body factory, a goal) is the world's."""
    body = sim_body(tiny_world, short_config)
    by_world = run_one_trial(tiny_world, short_config, FixedGains(short_config), trial_rng(3, 1))
    by_name = next(
        iter_trials("tiny", short_config, FixedGains(short_config), trials=1, seed=3,
                    body=body, goal=tiny_world.goal)
    ).result
    assert by_name == by_world
    np.testing.assert_array_equal(by_name.path, by_world.path)


def test_sins_run_writes_its_configuration_and_replays_from_it(
    tiny_world_file: Path, tmp_path: Path
) -> None:
    first = RunRequest(
        world_file=tiny_world_file, trials=2, seed=7, out=tmp_path / "a",
        params={"goal_gain": 0.9}, time_limit=20.0,
    )
    summary = execute_run(prepare_run(first))
    written = tmp_path / "a" / CONFIG_FILE
    assert summary.config_file == written
    config = load_config(written)
    assert config.params.goal_gain == 0.9 and config.trial.time_limit == 20.0
    replay = RunRequest(
        world_file=tiny_world_file, trials=2, seed=7, out=tmp_path / "b",
        config_file=written,
    )
    execute_run(prepare_run(replay))
    a, b = _rows(tmp_path / "a" / "trials.csv"), _rows(tmp_path / "b" / "trials.csv")
    for row in (*a, *b):
        del row["wall_time"]
    assert a == b
    assert {r["seed"] for r in a} == {"7"}
    assert {r["config_digest"] for r in a} == {config_digest(config)}
    assert (tmp_path / "b" / CONFIG_FILE).read_text() == written.read_text()


def test_the_animation_reports_each_frame(tiny_world_file: Path, tmp_path: Path) -> None:
    frames: list[tuple[int, int]] = []
    request = RunRequest(
        world_file=tiny_world_file, trials=1, out=tmp_path / "out", time_limit=3.0,
        animate=tmp_path / "trial.gif",
    )
    execute_run(prepare_run(request), on_frame=lambda done, total: frames.append((done, total)))
    assert frames and frames[-1][0] == frames[-1][1]
    assert [d for d, _ in frames] == list(range(1, len(frames) + 1))
    assert (tmp_path / "trial.gif").stat().st_size > 0


def test_early_late_compares_the_first_and_last_trials() -> None:
    from sins.agent.trials import early_late

    trials = [(e, float(10 * e + learner)) for e in range(1, 31) for learner in range(2)]
    ends = early_late(trials)
    assert ends is not None
    assert (ends.first, ends.last, ends.n) == ((1, 5), (26, 30), 10)
    assert ends.early == 30.5 and ends.late == 280.5  # medians of 10, 11, …, 50, 51
    assert ends.describe() == (
        "trials 1–5 30.5 s → trials 26–30 280.5 s (9.20×; medians of 10 trials each)"
    )


def test_early_late_of_a_short_run_splits_it_in_halves() -> None:
    from sins.agent.trials import early_late

    assert early_late([(1, 80.0)]) is None  # one trial: nothing to compare
    two = early_late([(1, 80.0), (2, 60.0)])
    assert two is not None and two.describe() == "trial 1 80.0 s → trial 2 60.0 s (0.75×)"
    odd = early_late([(e, float(e)) for e in range(1, 8)])  # 7 levels: 3 at each end
    assert odd is not None and (odd.first, odd.last) == ((1, 3), (5, 7))
