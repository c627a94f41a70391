"""Loading trials.csv, identifying factors and cells, medians, and every bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sins.analysis import AnalysisOptions, analyze
from sins.analysis.data import cell_medians, describe_study, load_trials
from sins.analysis.design import standardise
from sins.analysis.notes import Notes
from sins.analysis.synthetic import make_single_run, make_study1, make_study2
from sins.errors import InputError


def write(tmp_path: Path, frame: pd.DataFrame) -> Path:
    frame.to_csv(tmp_path / "trials.csv", index=False)
    return tmp_path


def test_factors_are_the_varying_config_columns(tmp_path: Path) -> None:
    trials = make_study1(1, experiences=5)
    study = describe_study(trials, tmp_path / "trials.csv")
    assert study.factor_names == ["max_cases", "max_case_size"]
    assert [f.kind for f in study.factors] == ["numeric", "numeric"]
    assert study.factor("max_cases").levels == (10.0, 20.0, 40.0, 80.0)
    assert study.constant == {
        "mode": "sins", "representation": "high", "adaptation": "stochastic",
        "reward": "external", "world": "synthetic-15", "clutter": 0.15,
    }
    assert study.n_cells == 16
    assert study.n_learners == 80
    assert study.experience.levels == (1.0, 2.0, 3.0, 4.0, 5.0)


def test_categorical_and_domain_factors_are_ordered_after_design(tmp_path: Path) -> None:
    a = make_study2(1, experiences=4)
    b = make_study2(2, experiences=4)
    b["world"] = "other"
    study = describe_study(pd.concat([a, b]), tmp_path / "trials.csv")
    assert study.factor_names == ["representation", "adaptation", "world"]
    assert [f.role for f in study.factors] == ["design", "design", "domain"]
    assert study.factor("adaptation").levels == ("select-best", "stochastic")


def test_medians_are_per_cell_and_experience(tmp_path: Path) -> None:
    trials = make_study1(2, experiences=4)
    study = describe_study(trials, tmp_path / "trials.csv")
    med = cell_medians(study)
    assert list(med.columns) == ["cell", "max_cases", "max_case_size", "experience", "median",
                                 "mean", "q1", "q3", "iqr", "n"]
    assert len(med) == 16 * 4
    assert (med["n"] == 5).all()
    one = trials[(trials["max_cases"] == 20) & (trials["max_case_size"] == 15)
                 & (trials["experience"] == 3)]["time"]
    row = med[(med["max_cases"] == 20) & (med["max_case_size"] == 15)
              & (med["experience"] == 3)].iloc[0]
    assert row["median"] == pytest.approx(float(np.median(one)))
    assert row["q1"] == pytest.approx(float(np.percentile(one, 25)))
    assert row["iqr"] == pytest.approx(float(np.percentile(one, 75) - np.percentile(one, 25)))
    assert row["mean"] == pytest.approx(float(one.mean()))


def test_standardisation_uses_the_sample_sd_over_the_medians(tmp_path: Path) -> None:
    study = describe_study(make_study1(3), tmp_path / "trials.csv")
    med = cell_medians(study)
    std = standardise(med, study.all_factors)
    assert std.mean["experience"] == pytest.approx(15.5)
    assert std.sd["experience"] == pytest.approx(float(med["experience"].std(ddof=1)))
    # the paper's E' = 0.52 at E = 20 (paper 5.5)
    assert float(std.z("experience", 20)) == pytest.approx(0.52, abs=0.005)
    table = std.table()
    assert list(table.columns) == ["factor", "mean", "sd"]


def test_a_plain_run_without_learner_column_is_one_learner(tmp_path: Path) -> None:
    trials = make_single_run(1)
    assert "learner" not in trials.columns
    study = describe_study(trials, tmp_path / "trials.csv")
    assert study.factors == ()
    assert (study.trials["learner"] == 0).all()
    assert study.n_cells == 1


def test_option_factors_and_ignore(tmp_path: Path) -> None:
    trials = make_study1(1, experiences=4)
    trials["operator"] = np.where(trials["learner"] % 2 == 0, "ann", "bob")
    study = describe_study(trials, tmp_path / "trials.csv",
                           AnalysisOptions(ignore=("operator",)))
    assert study.factor_names == ["max_cases", "max_case_size"]
    study = describe_study(trials, tmp_path / "trials.csv",
                           AnalysisOptions(factors=("max_cases",)))
    assert study.factor_names == ["max_cases"]


# --- bad input: each raises InputError with one line naming the problem and the fix ---


def assert_one_line(err: pytest.ExceptionInfo[InputError], *words: str) -> None:
    text = str(err.value)
    assert "\n" not in text
    for w in words:
        assert w in text, (w, text)


def test_no_trials_csv(tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "no trials.csv", str(tmp_path), "sins run")


def test_empty_and_header_only_files(tmp_path: Path) -> None:
    (tmp_path / "trials.csv").write_text("")
    with pytest.raises(InputError) as err:
        load_trials(tmp_path)
    assert_one_line(err, "empty")
    (tmp_path / "trials.csv").write_text("experience,time\n")
    with pytest.raises(InputError) as err:
        load_trials(tmp_path)
    assert_one_line(err, "no trials")


def test_missing_required_columns(tmp_path: Path) -> None:
    write(tmp_path, make_study1(1, experiences=3).drop(columns=["time"]))
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "'time'", "experience")


def test_bad_experience_and_time_values(tmp_path: Path) -> None:
    trials = make_study1(1, experiences=3)
    trials.loc[4, "experience"] = 0
    write(tmp_path, trials)
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "'experience'", "integers >= 1", "line(s) 6")
    trials = make_study1(1, experiences=3)
    trials["time"] = trials["time"].astype(object)
    trials.loc[2, "time"] = "n/a"
    write(tmp_path, trials)
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "'time'", "time limit on failure")


def test_a_single_experience_level(tmp_path: Path) -> None:
    write(tmp_path, make_study1(1, experiences=1))
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "experience", "more trials per learner")


def test_a_required_factor_with_one_level(tmp_path: Path) -> None:
    write(tmp_path, make_study1(1, experiences=3))
    with pytest.raises(InputError) as err:
        analyze(tmp_path, options=AnalysisOptions(factors=("max_cases", "clutter")))
    assert_one_line(err, "'clutter'", "single level", "at least two values")


def test_an_unknown_requested_factor(tmp_path: Path) -> None:
    write(tmp_path, make_study1(1, experiences=3))
    with pytest.raises(InputError) as err:
        analyze(tmp_path, options=AnalysisOptions(factors=("max_cases", "gain")))
    assert_one_line(err, "gain", "choose from")


def test_a_measurement_mistaken_for_a_factor(tmp_path: Path) -> None:
    trials = make_study1(1, experiences=4)
    trials["battery"] = np.linspace(1.0, 0.5, len(trials))
    write(tmp_path, trials)
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "'battery'", "ignore")
    result = analyze(tmp_path, options=AnalysisOptions(ignore=("battery",), plots=False,
                                                      mixed_model=False))
    assert "coefficients" in result.tables


def test_empty_factor_values(tmp_path: Path) -> None:
    trials = make_study2(1, experiences=3)
    trials.loc[0, "adaptation"] = None
    write(tmp_path, trials)
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "'adaptation'", "empty")


def test_blank_clutter_of_hand_made_worlds_is_not_a_factor(tmp_path: Path) -> None:
    a = make_single_run(1, experiences=6, learner_column=True)
    b = make_single_run(2, experiences=6, learner_column=True)
    b["world"], b["clutter"] = "custom", None
    study = describe_study(pd.concat([a, b]), tmp_path / "trials.csv")
    assert study.factor_names == ["world"]
    b["clutter"] = None
    a["clutter"] = None
    study = describe_study(pd.concat([a, b]), tmp_path / "trials.csv")
    assert study.factor_names == ["world"] and "clutter" in study.constant


def _with_run_columns(trials: pd.DataFrame, goal_gain: float = 1.25,
                      digest: str = "0123456789ab") -> pd.DataFrame:
    """``trials`` with the columns sins.agent.trials.TrialRow adds to the synthetic ones."""
    return trials.assign(obstacle_gain=0.5, goal_gain=goal_gain, noise_gain=0.5,
                         noise_persistence=10.5, config_digest=digest)


def test_the_trials_csv_that_sins_run_writes(tmp_path: Path) -> None:
    """The real column set (sins.agent.trials.TRIAL_COLUMNS): no learner, blank clutter."""
    from sins.agent.trials import TRIAL_COLUMNS

    trials = _with_run_columns(make_single_run(4, experiences=12))
    trials["clutter"] = ""
    assert set(TRIAL_COLUMNS) <= set(trials.columns)
    trials[list(TRIAL_COLUMNS)].to_csv(tmp_path / "trials.csv", index=False)
    study = describe_study(load_trials(tmp_path), tmp_path / "trials.csv")
    assert study.factors == ()  # trial and wall_time are measurements, not factors
    assert {"clutter", "mode", "world", "goal_gain", "noise_persistence"} <= set(study.constant)
    assert "config_digest" not in study.constant
    result = analyze(tmp_path, options=AnalysisOptions(plots=False))
    assert "single_factor" in result.ran


def test_the_config_digest_is_bookkeeping_never_a_factor(tmp_path: Path) -> None:
    a = _with_run_columns(make_single_run(1, experiences=6, learner_column=True), digest="a" * 12)
    b = _with_run_columns(make_single_run(2, experiences=6, learner_column=True), digest="b" * 12)
    b["max_cases"] = 10
    study = describe_study(pd.concat([a, b]), tmp_path / "trials.csv")
    assert study.factor_names == ["max_cases"]


def test_a_varying_starting_gain_is_a_factor(tmp_path: Path) -> None:
    a = _with_run_columns(make_single_run(1, experiences=6, learner_column=True), goal_gain=1.0)
    b = _with_run_columns(make_single_run(2, experiences=6, learner_column=True), goal_gain=1.5)
    study = describe_study(pd.concat([a, b]), tmp_path / "trials.csv")
    assert study.factor_names == ["goal_gain"]
    assert study.factor("goal_gain").levels == (1.0, 1.5)


def test_a_recorded_gain_beside_the_sweep_factor_it_repeats_is_used_once(tmp_path: Path) -> None:
    """A sweep over params.goal_gain writes that column and the goal_gain record: one factor."""
    frames = []
    for i, gain in enumerate((1.0, 1.5)):
        one = _with_run_columns(make_single_run(i, experiences=6, learner_column=True), gain)
        frames.append(one.assign(**{"params.goal_gain": gain}))
    notes = Notes()
    study = describe_study(pd.concat(frames), tmp_path / "trials.csv", notes=notes)
    assert study.factor_names == ["params.goal_gain"]
    assert any("'goal_gain' varies with the factor 'params.goal_gain'" in text
               for _, text in notes.items)


def test_gains_blank_on_rows_of_an_older_sins_are_not_a_factor(tmp_path: Path) -> None:
    old = make_single_run(1, experiences=6, learner_column=True)
    new = _with_run_columns(make_single_run(1, experiences=6, learner_column=True))
    new["experience"] += 6  # a library continued by a newer sins
    study = describe_study(pd.concat([old, new]), tmp_path / "trials.csv")
    assert study.factor_names == []


def test_too_few_observations(tmp_path: Path) -> None:
    write(tmp_path, make_study1(1, max_cases=(10, 40), max_case_size=(5,), experiences=2))
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err, "4 observation(s)", "4 parameters", "experience levels")


def test_not_a_csv(tmp_path: Path) -> None:
    (tmp_path / "trials.csv").write_bytes(b'a,b\n1,"2\n')
    with pytest.raises(InputError) as err:
        analyze(tmp_path)
    assert_one_line(err)


def test_bad_options() -> None:
    with pytest.raises(InputError, match="alpha"):
        AnalysisOptions(alpha=1.5)
    with pytest.raises(InputError, match="ridge_tol"):
        AnalysisOptions(ridge_tol=-1)


@pytest.mark.parametrize("bad", [float("inf"), float("-inf")])
def test_a_factor_value_that_is_not_finite_is_bad_input(tmp_path: Path, bad: float) -> None:
    trials = make_study1(1, experiences=4)
    trials["max_cases"] = trials["max_cases"].astype(float)
    trials.loc[trials.index[:3], "max_cases"] = bad
    with pytest.raises(InputError, match=r"'max_cases' has 3 value.s. that are not finite"):
        analyze(write(tmp_path, trials), tmp_path / "report")
