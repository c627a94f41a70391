"""The compiled forms of the learning rules the cycle calls (``reinforce_case``,
``match_case``, the statistics) give the bits of the Python expressions they replaced.

The references here are those expressions, written out in Python: ``x ** 2`` on a float
is libm's ``pow``, which is not always ``x * x``, so the compiled statistics must square
as Python does, not as the compiler would like to.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sins.agent.perception import J
from sins.cbr.learning import (
    is_good_prediction,
    is_poor_match,
    match_case,
    reinforce,
    reinforce_case,
    update_stats,
)
from sins.cbr.retrieve import retrieve


def _python_stats(used: int, mean: float, var: float, value: float) -> tuple[int, float, float]:
    """The update as it was written in Python before it was compiled."""
    new_mean = (used * mean + value) / (used + 1)
    if used == 0:
        return 1, new_mean, 0.0
    new_var = (used - 1) / used * var + (new_mean - mean) ** 2 + (value - new_mean) ** 2 / used
    return used + 1, new_mean, new_var


def test_the_statistics_square_as_python_does() -> None:
    rng = np.random.default_rng(7)
    values = (rng.random(20_000) * 3.0 - 1.0).tolist()
    differ = [x for x in values if x**2 != x * x]
    assert differ  # Python's square and a product differ on some inputs
    for x in differ:
        # from one value of 0, a value of 2x: the mean is x and the variance x² + x²,
        # each term one square of x, so a square rounded otherwise shows
        assert update_stats(1, 0.0, 0.0, 2.0 * x) == _python_stats(1, 0.0, 0.0, 2.0 * x)
    used, mean, var = 0, 0.0, 0.0
    ref = (0, 0.0, 0.0)
    for value in values:
        used, mean, var = update_stats(used, mean, var, value)
        ref = _python_stats(*ref, value)
        assert (used, mean, var) == ref


@pytest.mark.parametrize("var", [0.04, 0.0, -0.0, -1e-18, math.nan])
def test_the_spread_rules_take_python_max(var: float) -> None:
    spread = 0.3 + math.sqrt(max(var, 0.0))
    for value in (0.29, 0.3, 0.5, 0.51):
        assert is_good_prediction(value, 3, 0.3, var) == (value <= spread)
        assert is_poor_match(value, 3, 0.3, var) == (value > spread)
    assert is_good_prediction(9.0, 0, 0.3, var)  # the first prediction is always good
    assert not is_poor_match(9.0, 1, 0.3, var)  # no spread yet


def _library(rng: np.random.Generator, n: int, size: int) -> tuple[np.ndarray, np.ndarray]:
    cases = rng.random((n + 2, size, 2 * J))
    lengths = rng.integers(1, size + 1, n + 2)
    return cases, lengths


@pytest.mark.parametrize("seed", range(40))
def test_reinforce_case_is_the_rules_in_turn(seed: int) -> None:
    rng = np.random.default_rng(seed)
    size = 5
    cases, lengths = _library(rng, 4, size)
    n = int(rng.integers(0, 4))
    q = int(rng.integers(0, lengths[n]))
    if seed % 3 == 0:
        q = int(lengths[n]) - 1  # at its end: a candidate for extension
    env = rng.random((6, 2 * J))
    env_len = int(rng.integers(1, 7))
    weights = np.ones(2 * J)
    used = rng.integers(0, 4, 6)
    mean, var = rng.random(6) * 0.2, rng.random(6) * 0.01
    # the reference, on copies, as the learner did it before
    c, ln = cases.copy(), lengths.copy()
    u, m, v = used.copy(), mean.copy(), var.copy()
    diff = c[n, q, :J] - env[0, :J]
    error = float(np.dot(weights[:J], diff * diff))
    predicted = is_good_prediction(error, int(u[n]), float(m[n]), float(v[n]))
    u[n], m[n], v[n] = _python_stats(int(u[n]), float(m[n]), float(v[n]), error)
    reinforce(c[n], env, env_len, q, 0.3)
    last = int(ln[n]) - 1
    extended = bool(predicted and q == last and last + 1 < size)
    if extended:
        c[n, last + 1] = c[n, last]
        ln[n] = last + 2
    got = reinforce_case(cases, lengths, (used, mean, var), n, q, env, env_len, weights, 0.3,
                         size)
    assert got == extended
    for a, b in ((cases, c), (lengths, ln), (used, u), (mean, m), (var, v)):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("learning", [True, False])
def test_match_case_is_the_scan_and_the_criterion(seed: int, learning: bool) -> None:
    rng = np.random.default_rng(seed)
    n_cases = int(rng.integers(1, 5))
    cases, lengths = _library(rng, n_cases, 5)
    env = rng.random((6, 2 * J))
    env_len = int(rng.integers(1, 7))
    weights = np.ones(2 * J)
    used = rng.integers(0, 4, n_cases + 2)
    mean, var = rng.random(n_cases + 2) * 0.5, rng.random(n_cases + 2) * 0.01
    full = seed % 4 == 0
    stats = (used.copy(), mean.copy(), var.copy())
    status, n, p, q, sm = match_case(cases, lengths, n_cases, stats, env, env_len, weights,
                                     learning, full)
    want = retrieve(cases[:n_cases], lengths[:n_cases], env, env_len, weights)
    assert (status, n, p, sm) == (0, want[0], want[1], want[2])
    poor = learning and not full and is_poor_match(sm, int(used[n]), float(mean[n]),
                                                   float(var[n]))
    assert q == (-1 if poor else min(p + 1, int(lengths[n]) - 1))
    u, m, v = used.copy(), mean.copy(), var.copy()
    if learning and not poor:
        u[n], m[n], v[n] = _python_stats(int(u[n]), float(m[n]), float(v[n]), sm)
    for a, b in zip(stats, (u, m, v), strict=True):
        assert np.array_equal(a, b)


def test_match_case_reports_a_bad_history() -> None:
    cases, lengths = _library(np.random.default_rng(0), 2, 5)
    env = np.full((3, 2 * J), np.nan)
    stats = (np.zeros(4, dtype=np.int64), np.zeros(4), np.zeros(4))
    status, *_ = match_case(cases, lengths, 2, stats, env, 3, np.ones(2 * J), True, False)
    assert status != 0
