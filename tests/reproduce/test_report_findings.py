"""The report's finding rows on synthetic frames (no simulation): each situation of
issue 20 that made a verdict contradict its own numbers, pinned."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from sins.reproduce import report as r
from sins.reproduce.plan import PlanSize, build_plan, robustness_experience
from sins.reproduce.verdicts import Verdict


def _trials(times: dict[int, list[float]], reward: str = "none",
            reached_below: float = 300.0, **columns: str) -> pd.DataFrame:
    """Trials of several learners: ``times[experience]`` lists one time per learner."""
    rows = []
    for e, ts in times.items():
        for learner, t in enumerate(ts):
            rows.append({"cell": 0, "learner": learner, "experience": e, "time": t,
                         "reached": t < reached_below, "reward": reward, **columns})
    return pd.DataFrame(rows)


# --- #34: interval and test from one model ------------------------------------------


def test_a_time_ratio_whose_interval_excludes_1_is_never_judged_not_significant() -> None:
    first = [60.0, 58.0, 62.0, 57.0, 61.0, 59.0]
    late = [41.0, 40.0, 43.0, 39.0, 42.0]
    f = r.time_falls_finding(first, late, 10, 0.05)
    # a clear fall of about a third: significant, the paper's ratio (0.40) outside: partly
    assert f.verdict is Verdict.PARTLY
    assert "CI 0.6" in f.ours and "… 0.7" in f.ours


def test_a_time_ratio_whose_interval_holds_1_is_not_reproduced() -> None:
    f = r.time_falls_finding([40.0, 38.0, 44.0, 36.0], [41.0, 37.0, 39.0], 10, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED


# --- #25: a difference in learning needs learning -------------------------------------


def test_clutter_slowing_learning_is_not_reversed_by_slopes_that_are_not_there() -> None:
    f = r.clutter_slows_learning((-17.3, -2.86), (-0.9, 0.758), (-2.1, 0.448), 0.0489, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED
    assert "neither learns" in f.ours and "p = 0.0489" in f.ours


def test_clutter_slowing_learning_reproduced_and_reversed() -> None:
    f = r.clutter_slows_learning((-17.3, -2.86), (-9.0, 0.001), (-1.0, 0.6), 0.01, 0.05)
    assert f.verdict is Verdict.REPRODUCED and "only 15 % learns" in f.ours
    f = r.clutter_slows_learning((-17.3, -2.86), (-1.0, 0.6), (-9.0, 0.001), 0.01, 0.05)
    assert f.verdict is Verdict.REVERSED and "only 20 % learns" in f.ours


def test_select_best_faster_with_neither_method_learning_is_not_reversed() -> None:
    flat = {e: [100.0, 104.0, 98.0, 102.0] for e in range(1, 10)}
    sel = r._thirds(_trials(flat, adaptation="select-best"))
    sto = r._thirds(_trials(flat, adaptation="stochastic"))
    f = r.select_best_converges_faster(-12.79, sel, sto, 0.01, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED and "neither learns" in f.ours


# --- #11: R² has its own rule ---------------------------------------------------------


def test_an_r2_far_below_the_papers_is_not_reproduced_and_says_lower() -> None:
    f = r.r2_finding(0.798, 0.298, (0.231, 0.365))
    assert f.verdict is Verdict.NOT_REPRODUCED
    assert f.ours.endswith("lower than the paper's")
    assert r.r2_finding(0.30, 0.298, (0.231, 0.365)).verdict is Verdict.REPRODUCED


# --- #31: no improvement without external reward ------------------------------------


def test_a_deterioration_without_reward_is_named_in_the_row() -> None:
    # the quick report: the no-reward runs going 137.8 → 300.0 s, half reaching the goal
    rng = np.random.default_rng(3)
    times = {e: list(rng.uniform(125, 150, 4)) for e in range(1, 4)}
    times |= {e: [300.0, 300.0, 300.0, 300.0] for e in range(4, 7)}
    times |= {e: [300.0, 300.0, 300.0, 300.0] for e in range(7, 10)}
    f, sentence = r.no_improvement_finding(_trials(times), 0.05)
    assert f.ours.startswith("significantly worse")
    assert "goal reached 100 % → 0 %" in f.ours
    # the paper's claim is that learning without reward need not improve navigation (its
    # own first runs drove every gain to zero and went nowhere): a deterioration does not
    # contradict it, an improvement does
    assert f.verdict is Verdict.REPRODUCED
    assert "none" in sentence and "300.0 s" in sentence


def test_an_improvement_without_reward_is_not_reproduced() -> None:
    times = {e: [200.0 - 10 * e + d for d in (0.0, 3.0, -2.0, 5.0)] for e in range(1, 10)}
    f, _ = r.no_improvement_finding(_trials(times), 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED and f.ours.startswith("significantly better")


def test_no_change_without_reward_is_reproduced() -> None:
    times = {e: [100.0, 110.0, 95.0, 105.0] for e in range(1, 10)}
    f, _ = r.no_improvement_finding(_trials(times), 0.05)
    assert f.verdict is Verdict.REPRODUCED and f.ours.startswith("no significant change")


def _libs(gains_none: dict[str, list[float]]) -> pd.DataFrame:
    rows = []
    base = {"obstacle_gain": 0.36, "goal_gain": 1.50, "noise_gain": 0.46}
    for i in range(5):
        rows.append({"cell": 0, "reward": "external", "n_cases": 20,
                     "prediction_error": 0.05 + 0.002 * i,
                     **{k: val + 0.01 * i for k, val in base.items()}})
        rows.append({"cell": 1, "reward": "none", "n_cases": 20,
                     "prediction_error": 0.05 + 0.002 * i,
                     **{k: gains_none[k][i] for k in base}})
    return pd.DataFrame(rows)


def test_gains_that_do_not_all_fall_are_only_partly_the_papers() -> None:
    # the committed full report: goal gain lower without reward, obstacle gain higher
    libs = _libs({"obstacle_gain": [0.50, 0.51, 0.49, 0.52, 0.50],
                  "goal_gain": [1.28, 1.30, 1.29, 1.27, 1.31],
                  "noise_gain": [0.46, 0.48, 0.47, 0.49, 0.50]})
    f = r.gains_fall_finding(libs, 0.05)
    assert f.verdict is Verdict.PARTLY and "1 of 3 significantly lower" in f.ours


def test_gains_driven_to_zero_reproduce_the_paper() -> None:
    libs = _libs({k: [0.0] * 5 for k in ("obstacle_gain", "goal_gain", "noise_gain")})
    f = r.gains_fall_finding(libs, 0.05)
    assert f.verdict is Verdict.REPRODUCED and "3 of 3" in f.ours
    assert r.predictions_finding(libs, 0.05).verdict is Verdict.REPRODUCED


def test_worse_predictions_without_reward_are_not_reproduced() -> None:
    libs = _libs({k: [0.4] * 5 for k in ("obstacle_gain", "goal_gain", "noise_gain")})
    libs.loc[libs["reward"] == "none", "prediction_error"] = [0.09, 0.10, 0.095, 0.1, 0.098]
    f = r.predictions_finding(libs, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED and f.ours.endswith("significantly worse")


# --- the robustness level and the pluralisation ------------------------------------


@pytest.mark.parametrize("size", [PlanSize.quick(), PlanSize.full()])
def test_the_stage_table_and_the_text_name_the_same_experience(size: PlanSize) -> None:
    plan = build_plan(size)
    e = robustness_experience(size)
    assert f"at E = {e} " in plan.stage("robustness").title
    surface = pd.DataFrame([{
        "experience": float(x), "stationary_max_cases": 60.0,
        "stationary_max_case_size": 12.0, "verdict": "saddle", "inside": True,
        "best_max_cases": 10.0, "best_max_case_size": 16.0, "best_predicted": 99.0,
    } for x in sorted({1, e, size.trials})])
    res = SimpleNamespace(analysis=SimpleNamespace(tables={"surface": surface}))
    _, md = r._surface(res, plan, {"robustness_config": {"max_cases": 10,
                                                         "max_case_size": 16}})
    assert f"runs the best configuration at E = {e}" in md
    if e < 20:  # the quick plan says it departs from the paper, and how
        assert f"(the paper: E = 20; this plan stops at E = {e})" in md
    else:
        assert "as the paper did" in md


def _unseen(emax: int, memory: str) -> pd.DataFrame:
    return pd.DataFrame([{"cell": 0, "learner": lr, "experience": e, "world": "unseen15-s601",
                          "learner.memory": memory, "time": 100.0 + lr - e,
                          "reached": True} for e in range(1, emax + 1) for lr in range(3)])


@pytest.mark.parametrize(("emax", "late"), [(3, "the last trial of"), (12, "the last 2 trials")])
def test_late_trials_are_counted_in_words(tmp_path: Path, emax: int, late: str) -> None:
    sins_t = pd.concat([_unseen(emax, "learn"), _unseen(emax, "reset")], ignore_index=True)
    fixed = _unseen(1, "learn").drop(columns="learner.memory")
    results = {"unseen_sins": SimpleNamespace(trials=sins_t),
               "fixed_default": SimpleNamespace(trials=fixed.assign(time=200.0)),
               "fixed_tuned": SimpleNamespace(trials=fixed.assign(time=90.0)),
               "tuning": SimpleNamespace(trials=pd.DataFrame({"cell": [0, 1]}))}
    _, md = r._beyond(results, {"tuned_params": {"goal_gain": 2.0}}, tmp_path, 0.05)
    assert f"Late = {late}" in md and "last 1 trials" not in md


# --- a best combination that the runner-up matches -------------------------------------


def _study2_at(times: dict[tuple[str, str], list[float]]) -> pd.DataFrame:
    return pd.DataFrame([{"representation": rep, "adaptation": ad, "time": t}
                         for (rep, ad), ts in times.items() for t in ts])


def test_an_observed_best_that_the_runner_up_matches_is_not_reproduced() -> None:
    # the committed full report: high + stochastic 95.2 s against low + select-best
    # 98.2 s, while the section's own tests find no effect of either factor
    at = _study2_at({("high", "stochastic"): [95.2, 80.0, 120.0, 101.0, 90.0],
                     ("low", "select-best"): [98.2, 85.0, 118.0, 104.0, 93.0],
                     ("high", "select-best"): [116.9, 110.0, 130.0, 120.0, 112.0],
                     ("low", "stochastic"): [105.3, 100.0, 125.0, 108.0, 99.0]})
    f = r.best_combination_finding(at, 15, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED
    assert f.ours.startswith("high + stochastic (95.2 s")
    assert "runner-up low + select-best" in f.ours


def test_a_clear_best_combination_is_reproduced() -> None:
    at = _study2_at({("high", "stochastic"): [50.0, 52.0, 51.0, 49.0, 53.0],
                     ("low", "select-best"): [98.0, 95.0, 99.0, 101.0, 97.0],
                     ("high", "select-best"): [110.0, 111.0, 112.0, 109.0, 108.0]})
    assert r.best_combination_finding(at, 15, 0.05).verdict is Verdict.REPRODUCED


def test_too_few_trials_say_so_instead_of_an_interval() -> None:
    # the quick plan's study 3: four first trials against two late ones
    f = r.time_falls_finding([58.0, 66.0, 61.0, 70.0], [43.0, 41.0], 7, 0.05)
    assert f.verdict is Verdict.NOT_REPRODUCED
    assert "CI unbounded: too few trials to reject any ratio" in f.ours and "p = 0.133" in f.ours
