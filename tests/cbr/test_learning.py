"""The pure learning rules of ``sins.cbr.learning`` against hand-worked small examples.

Every expected number is written out (worked by hand in the comment beside it) or comes
from an independent formula in the test (numpy's mean/var, Boltzmann probabilities).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from sins.cbr.learning import (
    choose_values,
    explore,
    is_good_prediction,
    is_poor_match,
    outcome,
    prediction_error,
    reinforce,
    update_rewards,
    update_stats,
    value_bins,
)

# ------------------------------------------------------------------ update_stats


def test_update_stats_first_value_has_zero_variance() -> None:
    assert update_stats(0, 0.0, 0.0, 0.7) == (1, 0.7, 0.0)
    # Whatever the stale mean/var passed in, the first value starts afresh.
    assert update_stats(0, 3.0, 9.0, -0.25) == (1, -0.25, 0.0)


def test_update_stats_paper_formula_by_hand_for_three_values() -> None:
    # values 1, 2, 4
    # after 1: used 1, mean 1, var 0
    # after 2: mean' = (1·1 + 2)/2 = 3/2; var' = 0·0 + (1/2)² + (1/2)²/1 = 1/2
    # after 4: mean' = (2·3/2 + 4)/3 = 7/3
    #          var' = (1/2)(1/2) + (7/3 − 3/2)² + (4 − 7/3)²/2 = 9/36 + 25/36 + 50/36 = 7/3
    used, mean, var = update_stats(0, 0.0, 0.0, 1.0)
    assert (used, mean, var) == (1, 1.0, 0.0)
    used, mean, var = update_stats(used, mean, var, 2.0)
    assert used == 2
    assert mean == pytest.approx(1.5, abs=1e-15)
    assert var == pytest.approx(0.5, abs=1e-15)
    used, mean, var = update_stats(used, mean, var, 4.0)
    assert used == 3
    assert mean == pytest.approx(7.0 / 3.0, rel=1e-14)
    assert var == pytest.approx(7.0 / 3.0, rel=1e-14)


def test_update_stats_matches_numpy_sample_mean_and_variance() -> None:
    values = [0.31, 1.2, -0.5, 2.0, 0.7, 0.7, 13.0, 0.0, 1e-3]
    used, mean, var = 0, 0.0, 0.0
    for k, value in enumerate(values, start=1):
        used, mean, var = update_stats(used, mean, var, value)
        assert used == k
        assert mean == pytest.approx(np.mean(values[:k]), rel=1e-12, abs=1e-15)
        expected_var = np.var(values[:k], ddof=1) if k > 1 else 0.0
        assert var == pytest.approx(expected_var, rel=1e-12, abs=1e-15)


# ------------------------------------------------------------------ outcome


V_MAX = 0.5


@pytest.mark.parametrize(
    ("collisions", "velocity", "expected"),
    [
        (0, V_MAX, 0.0),  # full speed, no bump: perfect
        (0, 0.0, 1.0),  # no motion: 1·(v_max − 0)/v_max
        (1, V_MAX / 2, 1.0),  # 0.5·1 + 1·(1/2) = 1.0
        (0, -0.2, 1.0),  # moving away: (0.5 + 0.2)/0.5 = 1.4, clipped to 1
        (0, 0.75 * V_MAX, 0.25),  # (0.5 − 0.375)/0.5
        (0, V_MAX / 2, 0.5),
        (1, V_MAX, 0.5),  # the collision term alone
        (3, V_MAX, 1.0),  # 1.5, clipped
        (0, 2 * V_MAX, 0.0),  # faster than v_max: −1, clipped to 0
    ],
)
def test_outcome_with_paper_constants(collisions: int, velocity: float, expected: float) -> None:
    assert outcome(collisions, velocity, V_MAX, alpha=0.5, beta=1.0) == pytest.approx(
        expected, abs=1e-15
    )


def test_outcome_defaults_are_the_papers_alpha_and_beta() -> None:
    # α = 0.5, β = 1: one bump at 3/4 speed → 0.5 + 0.25
    assert outcome(1, 0.75 * V_MAX, V_MAX) == pytest.approx(0.75, abs=1e-15)


def test_outcome_uses_alpha_and_beta() -> None:
    # α = 0.2, β = 0.5: 0.2·1 + 0.5·(0.5 − 0.25)/0.5 = 0.45
    assert outcome(1, 0.25, V_MAX, alpha=0.2, beta=0.5) == pytest.approx(0.45, abs=1e-15)


# ------------------------------------------------------------------ reinforce


def _case_and_env() -> tuple[np.ndarray, np.ndarray]:
    """A 3-association case (D = 2) in a 5-row buffer and a 4-row history."""
    case = np.array(
        [
            [0.0, 1.0],  # C(0)
            [0.5, 0.5],  # C(1)
            [1.0, 0.0],  # C(2)
            [9.0, 9.0],  # capacity rows: must never change
            [9.0, 9.0],
        ]
    )
    env = np.array(
        [
            [1.0, 1.0],  # E(0), newest
            [0.0, 0.0],  # E(1)
            [0.2, 0.4],  # E(2)
            [0.8, 0.8],  # E(3)
        ]
    )
    return case, env


def test_reinforce_every_row_by_hand() -> None:
    case, env = _case_and_env()
    reinforce(case, env, env_length=4, q=2, rate=0.9)
    # C(i) += 0.9/(i+1) · (E(2 − i) − C(i))
    # C(0): [0, 1] + 0.9  · ([0.2, 0.4] − [0, 1])    = [0.18, 0.46]
    # C(1): [.5,.5] + 0.45 · ([0, 0] − [.5, .5])     = [0.275, 0.275]
    # C(2): [1, 0] + 0.3  · ([1, 1] − [1, 0])        = [1.0, 0.3]
    np.testing.assert_allclose(
        case,
        [[0.18, 0.46], [0.275, 0.275], [1.0, 0.3], [9.0, 9.0], [9.0, 9.0]],
        rtol=0,
        atol=1e-15,
    )


def test_reinforce_leaves_rows_beyond_q_unchanged() -> None:
    case, env = _case_and_env()
    reinforce(case, env, env_length=4, q=1, rate=0.9)
    # C(0): [0, 1] + 0.9 · ([0, 0] − [0, 1])         = [0, 0.1]
    # C(1): [.5,.5] + 0.45 · ([1, 1] − [.5, .5])      = [0.725, 0.725]
    # C(2) and the capacity rows: untouched
    np.testing.assert_allclose(
        case,
        [[0.0, 0.1], [0.725, 0.725], [1.0, 0.0], [9.0, 9.0], [9.0, 9.0]],
        rtol=0,
        atol=1e-15,
    )


def test_reinforce_short_history_updates_only_rows_with_a_partner() -> None:
    case, env = _case_and_env()
    env[2:] = np.nan  # rows past env_length are garbage and must not be read
    reinforce(case, env, env_length=2, q=2, rate=0.9)
    # q − i < 2 ⇒ i ∈ {1, 2}; C(0) has no partner E(2) and keeps its value
    np.testing.assert_allclose(
        case,
        [[0.0, 1.0], [0.275, 0.275], [1.0, 0.3], [9.0, 9.0], [9.0, 9.0]],
        rtol=0,
        atol=1e-15,
    )


def test_reinforce_with_rate_one_copies_the_newest_association() -> None:
    case, env = _case_and_env()
    reinforce(case, env, env_length=1, q=0, rate=1.0)
    # only C(0) ↔ E(0), step 1/(0+1) = 1: C(0) becomes E(0)
    np.testing.assert_array_equal(case[0], [1.0, 1.0])
    np.testing.assert_array_equal(case[1:3], [[0.5, 0.5], [1.0, 0.0]])


# ------------------------------------------------------------------ prediction_error


def test_prediction_error_is_weighted_squared_distance() -> None:
    predicted = np.array([0.1, 0.2, 0.3, 0.4])
    actual = np.array([0.4, 0.2, 0.0, 0.4])
    # 0.3² + 0 + 0.3² + 0 = 0.18
    assert prediction_error(predicted, actual, np.ones(4)) == pytest.approx(0.18, abs=1e-15)
    # weights 2, 1, 0, 1: 2·0.09 + 0 + 0 + 0 = 0.18
    w = np.array([2.0, 1.0, 0.0, 1.0])
    assert prediction_error(predicted, actual, w) == pytest.approx(0.18, abs=1e-15)
    assert prediction_error(actual, actual, np.ones(4)) == 0.0


# ------------------------------------------------------------------ value_bins


def test_value_bins_edges_and_interior() -> None:
    values = np.array([0.0, 0.25, 0.2499, 0.5, 0.99, 1.0, -0.1, 1.5])
    np.testing.assert_array_equal(value_bins(values, 4), [0, 1, 0, 2, 3, 3, 0, 3])


@pytest.mark.parametrize("bins", [2, 3, 4, 5, 8, 10, 16, 100])
def test_value_bins_one_over_bins_starts_bin_one(bins: int) -> None:
    got = value_bins(np.array([0.0, 1.0 / bins, 1.0]), bins)
    np.testing.assert_array_equal(got, [0, 1, bins - 1])


# ------------------------------------------------------------------ update_rewards


def test_update_rewards_moves_only_the_used_bins() -> None:
    rewards = np.full((4, 5), 0.5)
    rewards[1, 2] = 0.1
    before = rewards.copy()
    values = np.array([0.0, 0.5, 0.99, 0.3])  # bins 0, 2, 4, 1 of 5
    update_rewards(rewards, values, reward=0.8, rate=0.3)
    expected = before.copy()
    expected[0, 0] = 0.5 + 0.3 * (0.8 - 0.5)  # 0.59
    expected[1, 2] = 0.1 + 0.3 * (0.8 - 0.1)  # 0.31
    expected[2, 4] = 0.59
    expected[3, 1] = 0.59
    np.testing.assert_allclose(rewards, expected, rtol=0, atol=1e-15)
    assert np.count_nonzero(rewards != before) == 4


# ------------------------------------------------------------------ choose_values


def test_select_best_picks_the_centre_of_the_best_bin() -> None:
    rewards = np.array(
        [
            [0.1, 0.9, 0.2, 0.3],  # bin 1 → 0.375
            [0.0, 0.0, 0.0, 0.4],  # bin 3 → 0.875
            [0.8, 0.7, 0.7, 0.7],  # bin 0 → 0.125
            [0.5, 0.5, 0.51, 0.5],  # bin 2 → 0.625
        ]
    )
    for seed in range(20):
        got = choose_values(rewards, "select-best", 0.1, np.random.default_rng(seed))
        np.testing.assert_array_equal(got, [0.375, 0.875, 0.125, 0.625])


def test_select_best_breaks_ties_at_random_but_reproducibly() -> None:
    rewards = np.array([[0.5, 0.7, 0.7, 0.1]])  # bins 1 and 2 tie
    draws = [
        float(choose_values(rewards, "select-best", 0.1, np.random.default_rng(s))[0])
        for s in range(200)
    ]
    assert set(draws) == {0.375, 0.625}  # both tied centres, nothing else
    assert 60 < draws.count(0.375) < 140  # roughly a fair coin
    again = [
        float(choose_values(rewards, "select-best", 0.1, np.random.default_rng(s))[0])
        for s in range(200)
    ]
    assert again == draws


@pytest.mark.parametrize("temperature", [0.1, 1.0])
def test_stochastic_frequencies_follow_boltzmann(temperature: float) -> None:
    table = np.array([0.0, 0.1, 0.2, 0.5])
    draws = 40_000
    rewards = np.tile(table, (draws, 1))  # every row is one independent draw
    values = choose_values(rewards, "stochastic", temperature, np.random.default_rng(2024))
    assert values.shape == (draws,)
    assert np.all((values >= 0.0) & (values < 1.0))
    counts = np.bincount(np.floor(values * 4).astype(int), minlength=4)
    weights = np.exp(table / temperature)
    expected = draws * weights / weights.sum()
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < stats.chi2.ppf(0.999, df=3), (counts, expected)
    # the value is uniform inside its bin: mean offset ≈ 1/2 (sd of the mean ≈ 0.0014)
    offset = values * 4 - np.floor(values * 4)
    assert abs(offset.mean() - 0.5) < 0.01


def test_stochastic_low_temperature_concentrates_on_the_best_bin() -> None:
    # T = 0.1 separates rewards in [0, 1]: exp(10·(0.5 − 1.0)) ≈ 0.0067 per worse bin
    rewards = np.tile([0.5, 1.0, 0.5, 0.5], (10_000, 1))
    values = choose_values(rewards, "stochastic", 0.1, np.random.default_rng(7))
    share = np.mean(np.floor(values * 4) == 1)
    p_best = 1.0 / (1.0 + 3.0 * math.exp(-5.0))  # 0.98
    assert abs(share - p_best) < 4 * math.sqrt(p_best * (1 - p_best) / 10_000)


def test_stochastic_draws_are_reproducible_for_a_seed() -> None:
    rewards = np.random.default_rng(1).random((6, 8))
    a = choose_values(rewards, "stochastic", 0.1, np.random.default_rng(5))
    b = choose_values(rewards, "stochastic", 0.1, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_choose_values_rejects_unknown_method() -> None:
    with pytest.raises(ValueError, match="unknown adaptation method"):
        choose_values(np.zeros((4, 8)), "greedy", 0.1, np.random.default_rng(0))


# ------------------------------------------------------------------ explore


def _best_bin_rewards() -> np.ndarray:
    """K = 4, bins = 4, one clear best bin per parameter: centres 0.125, 0.875, 0.375, 0.625."""
    rewards = np.zeros((4, 4))
    rewards[0, 0] = rewards[1, 3] = rewards[2, 1] = rewards[3, 2] = 1.0
    return rewards


def test_explore_mixes_outputs_and_draw_by_rho() -> None:
    outputs = np.array([0.2, 0.4, 0.6, 0.8])
    got = explore(outputs, 0.25, _best_bin_rewards(), "select-best", 0.1, np.random.default_rng(0))
    # 0.75·outputs + 0.25·centres
    expected = [
        0.75 * 0.2 + 0.25 * 0.125,  # 0.18125
        0.75 * 0.4 + 0.25 * 0.875,  # 0.51875
        0.75 * 0.6 + 0.25 * 0.375,  # 0.54375
        0.75 * 0.8 + 0.25 * 0.625,  # 0.75625
    ]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(outputs, [0.2, 0.4, 0.6, 0.8])  # input not modified


@pytest.mark.parametrize("method", ["stochastic", "select-best"])
def test_explore_rho_zero_keeps_outputs(method: str) -> None:
    outputs = np.array([0.2, 0.4, 0.6, 0.8])
    rewards = np.random.default_rng(3).random((4, 8))
    got = explore(outputs, 0.0, rewards, method, 0.1, np.random.default_rng(0))
    np.testing.assert_allclose(got, outputs, rtol=0, atol=1e-15)


def test_explore_rho_one_replaces_outputs_select_best() -> None:
    outputs = np.array([0.2, 0.4, 0.6, 0.8])
    got = explore(outputs, 1.0, _best_bin_rewards(), "select-best", 0.1, np.random.default_rng(0))
    np.testing.assert_array_equal(got, [0.125, 0.875, 0.375, 0.625])


def test_explore_rho_one_replaces_outputs_stochastic() -> None:
    outputs = np.array([0.2, 0.4, 0.6, 0.8])
    # T = 0.01 and a reward gap of 1: every other bin has probability ~e^-100
    got = explore(outputs, 1.0, _best_bin_rewards(), "stochastic", 0.01, np.random.default_rng(0))
    lows = np.array([0.0, 0.75, 0.25, 0.5])
    assert np.all((got >= lows) & (got < lows + 0.25)), got


# ------------------------------------------------------------------ criteria


def test_is_poor_match_needs_two_past_matches() -> None:
    assert not is_poor_match(100.0, used=0, mean=0.0, var=0.0)
    assert not is_poor_match(100.0, used=1, mean=0.0, var=0.0)
    assert is_poor_match(100.0, used=2, mean=0.0, var=0.0)


def test_is_poor_match_threshold_is_mean_plus_one_sd() -> None:
    # mean 0.25, sd 0.5: threshold 0.75, strictly worse is poor
    assert not is_poor_match(0.75, used=5, mean=0.25, var=0.25)
    assert is_poor_match(0.7500001, used=5, mean=0.25, var=0.25)
    assert not is_poor_match(0.3, used=5, mean=0.25, var=0.25)
    # a round-off negative variance counts as 0
    assert is_poor_match(0.2500001, used=5, mean=0.25, var=-1e-18)


def test_is_good_prediction() -> None:
    assert is_good_prediction(1e9, used=0, mean=0.0, var=0.0)  # the first is always good
    assert is_good_prediction(0.75, used=3, mean=0.25, var=0.25)  # at mean + sd
    assert not is_good_prediction(0.76, used=3, mean=0.25, var=0.25)
    assert is_good_prediction(0.0, used=3, mean=0.25, var=0.25)
    assert not is_good_prediction(0.2500001, used=1, mean=0.25, var=-1e-18)


