"""What a library carries between trials (``learner.memory``), the per-cycle trace, and the
shipped ``paper`` configuration."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.library import library_bytes
from sins.cbr.settings import SinsSettings
from sins.cbr.trace import TRACE_COLUMNS, CycleRecord, TraceRecorder, read_trace, trace_csv
from sins.config import SinsConfig, TrialConfig, load_config, preset_names
from sins.errors import InputError
from sins.sim.world import World


def config(**settings: object) -> SinsConfig:
    return SinsConfig(trial=TrialConfig(time_limit=15.0), learner=SinsSettings(**settings))


def run(world: World, cfg: SinsConfig, trials: int, seed: int = 3) -> tuple[SinsLearner, list]:
    learner = SinsLearner(cfg)
    recorder = TraceRecorder()
    learner.on_cycle = recorder
    list(iter_trials(world, cfg, learner, trials=trials, seed=seed))
    return learner, recorder.rows


# ------------------------------------------------------------------ memory modes


def test_reset_starts_every_trial_from_an_empty_library(tiny_world: World) -> None:
    learner, rows = run(tiny_world, config(memory="reset"), trials=3)
    assert learner.library.experience == 3  # experience still counts trials
    for e in (1, 2, 3):
        first = next(r for r in rows if r["experience"] == e)
        assert first["case"] == -1 and first["created"] and first["n_cases"] == 1


def test_learn_keeps_the_library_across_trials(tiny_world: World) -> None:
    _, rows = run(tiny_world, config(memory="learn"), trials=2)
    first_of_2 = next(r for r in rows if r["experience"] == 2)
    assert first_of_2["n_cases"] >= 1 and not (first_of_2["created"] and first_of_2["n_cases"] == 1)


def test_frozen_library_stops_changing_after_freeze_after_trials(tiny_world: World) -> None:
    cfg = config(memory="frozen", freeze_after=2)
    learner = SinsLearner(cfg)
    list(iter_trials(tiny_world, cfg, learner, trials=2, seed=3))
    before = library_bytes(learner.library)
    recorder = TraceRecorder()
    learner.on_cycle = recorder
    list(iter_trials(tiny_world, cfg, learner, trials=2, seed=4, experience_start=2))
    after = learner.library
    after.experience = 2  # only the experience counter may move
    assert library_bytes(after) == before
    assert recorder.rows and all(r["action"] == "none" for r in recorder.rows)
    assert not any(r["created"] for r in recorder.rows)
    assert all(r["next_case"] >= 0 for r in recorder.rows)  # it still retrieves and adapts


def test_frozen_empty_library_keeps_the_initial_gains(tiny_world: World) -> None:
    cfg = config(memory="frozen", freeze_after=0)
    learner, rows = run(tiny_world, cfg, trials=1)
    assert learner.library.n_cases == 0
    initial = cfg.params
    for r in rows:
        assert r["next_case"] == -1
        assert r["next_goal_gain"] == pytest.approx(initial.goal_gain)
        assert r["next_obstacle_gain"] == pytest.approx(initial.obstacle_gain)


# ------------------------------------------------------------------ the trace


def test_trace_rows_follow_the_learner(tiny_world: World) -> None:
    learner, rows = run(tiny_world, config(), trials=2)
    assert len(rows) == learner.stats.cycles
    assert list(rows[0]) == list(TRACE_COLUMNS)
    actions = [r["action"] for r in rows]
    assert actions.count("reinforce") == learner.stats.reinforced
    assert actions.count("explore") == learner.stats.explored
    assert sum(r["created"] for r in rows) == learner.stats.created
    assert sum(r["extended"] for r in rows) == learner.stats.extended
    for prev, cur in itertools.pairwise(rows):
        if prev["experience"] == cur["experience"]:
            # the gains installed at the end of one interval are the next one's in use
            assert cur["used_goal_gain"] == prev["next_goal_gain"]
            assert cur["time"] == pytest.approx(prev["time"] + 1.0)
    for r in rows:
        assert r["reward"] == pytest.approx(1.0 - r["rho"])
        assert 0.0 <= r["rho"] <= 1.0
        assert r["good"] is (r["action"] == "reinforce") or r["action"] == "none"


def test_trace_does_not_change_what_is_learned(tiny_world: World) -> None:
    cfg = config()
    plain = SinsLearner(cfg)
    list(iter_trials(tiny_world, cfg, plain, trials=2, seed=9))
    traced, _ = run(tiny_world, cfg, trials=2, seed=9)
    assert library_bytes(plain.library) == library_bytes(traced.library)


def test_trace_csv_round_trip_and_refusals(tiny_world: World, tmp_path: Path) -> None:
    _, rows = run(tiny_world, config(), trials=1)
    path = tmp_path / "trace.csv"
    path.write_text(trace_csv(rows))
    frame = read_trace(path)
    assert len(frame) == len(rows)
    assert list(frame.columns) == list(TRACE_COLUMNS)
    with pytest.raises(InputError, match="no such file"):
        read_trace(tmp_path / "missing.csv")
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="not a sins trace"):
        read_trace(tmp_path / "other.csv")
    bad = trace_csv(rows).replace(",reinforce,", ",teleport,", 1)
    if ",teleport," in bad:
        (tmp_path / "bad.csv").write_text(bad)
        with pytest.raises(InputError, match="unknown action 'teleport'"):
            read_trace(tmp_path / "bad.csv")
    with pytest.raises(InputError, match="is a directory"):
        read_trace(tmp_path)


def test_cycle_record_row_rounds_and_flattens() -> None:
    record = CycleRecord(
        experience=1,
        time=2.0,
        case=0,
        position=1,
        rho=0.25,
        reward=0.75,
        collisions=0,
        good=True,
        action="reinforce",
        extended=False,
        expected=math.nan,
        next_case=0,
        next_position=2,
        sm=0.0123456789,
        created=False,
        n_cases=1,
        gains_used=(0.5, 1.25, 0.5, 10.5),
        gains_next=(0.1, 2.0, 0.0, 1.0),
    )
    row = record.row()
    assert list(row) == list(TRACE_COLUMNS)
    assert row["sm"] == 0.012346
    assert (row["used_goal_gain"], row["next_noise_persistence"]) == (1.25, 1.0)


# ------------------------------------------------------------------ named configurations


def test_paper_preset_is_shipped_and_complete() -> None:
    assert "paper" in preset_names()
    paper = load_config("paper")
    # the paper's reading of the learning rules (docs/design.md)
    assert isinstance(paper.learner, SinsSettings)
    assert paper.learner.exploration == "case"
    assert paper.learner.new_case_outputs == "random"
    assert paper.learner.reward_prior == 0.5
    assert paper.learner.max_cases == 20


def test_preset_key_in_a_config_file_is_overridden_by_its_siblings(
    tmp_path: Path,
) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text("preset: paper\nlearner:\n  max_cases: 7\n")
    cfg = load_config(path)
    assert isinstance(cfg.learner, SinsSettings)
    assert cfg.learner.max_cases == 7
    assert cfg.learner.exploration == "case"  # from the preset
    path.write_text("preset: papr\n")
    with pytest.raises(InputError, match="unknown configuration 'papr'"):
        load_config(path)


def test_default_and_paper_differ_only_in_learning_rules() -> None:
    """… and in the default navigator's avoid-past schema, which the paper does not have."""
    default, paper = SinsConfig(), load_config("paper")
    assert default.robot == paper.robot
    assert paper.navigator.avoid_past.gain == 0.0 < default.navigator.avoid_past.gain
    assert default.navigator.model_copy(update={"avoid_past": paper.navigator.avoid_past}) == (
        paper.navigator
    )
    assert default.params == paper.params and default.trial == paper.trial
    assert np.array_equal(default.ranges.as_array(), paper.ranges.as_array())
