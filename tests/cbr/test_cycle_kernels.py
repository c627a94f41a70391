"""The cycle's float and compiled helpers give the bits of the numpy expressions they
replaced (each written out here as it was), on many random and edge-case inputs.

``test_cycle_identity.py`` checks whole runs; this checks each helper alone, over
inputs the runs may never reach (values outside [0, 1], -0.0, many reward bins).
"""

from __future__ import annotations

import numpy as np
import pytest

from sins.agent.params import Scale, SchemaParams, clip_unit, denormalise
from sins.agent.perception import Perceiver, PerceptionBatch
from sins.cbr import learning
from sins.cbr.outcome import STUCK_PROGRESS, Stuck, TowardsGoal

EDGES = np.array([0.0, -0.0, 1.0, 0.5, -1e-300, 1.0 + 2**-52, 1.0 - 2**-53, 2.0, -3.0, 0.125])


def same(a: object, b: object) -> bool:
    """Equal bits (arrays: dtype, shape and bytes; floats: their float64 bytes)."""
    x, y = np.asarray(a), np.asarray(b)
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


def _values(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random (n, 4) values, a quarter outside [0, 1], some exact edges."""
    v = rng.random((n, 4)) * 1.5 - 0.25
    v.flat[rng.integers(0, v.size, n)] = rng.choice(EDGES, n)
    return v


def test_clip_unit_is_np_clip_with_nan_and_signed_zero() -> None:
    values = [*EDGES.tolist(), float("nan"), float("inf"), -float("inf")]
    got = clip_unit(values)
    want = np.clip(np.array(values), 0.0, 1.0)
    assert same(np.array(got), want)
    assert np.signbit(got[1])  # -0.0 stays -0.0, as in numpy


def test_scale_params_is_denormalise_then_from_array() -> None:
    rng = np.random.default_rng(1)
    ranges = np.array([[0.0, 1.0], [0.5, 2.0], [0.0, 1.0], [1.0, 20.0]])
    odd = np.array([[-0.3, 0.7], [1e-3, 1e3], [0.1, 0.2], [-5.0, 5.0]])
    for r in (ranges, odd):
        scale = Scale(r)
        for unit in _values(rng, 2000):
            got = scale.params(unit.tolist())
            want = SchemaParams.from_array(denormalise(np.clip(unit, 0.0, 1.0), r))
            assert same(got.as_array(), want.as_array())


@pytest.mark.parametrize("bins", [2, 3, 8, 13])
def test_table_value_and_update_rewards_are_the_numpy_expressions(bins: int) -> None:
    rng = np.random.default_rng(bins)
    for values in _values(rng, 1000):
        table = rng.random((4, bins))
        b = np.minimum((np.clip(values, 0.0, 1.0) * bins).astype(np.int64), bins - 1)
        want = float(table[np.arange(4), b].mean())
        assert same(learning.table_value(table, values), want)
        reward, rate = float(rng.random()), float(rng.random())
        expected = table.copy()
        expected[np.arange(4), b] += rate * (reward - expected[np.arange(4), b])
        learning.update_rewards(table, values, reward, rate)
        assert same(table, expected)


def test_table_value_refuses_eight_values() -> None:
    with pytest.raises(ValueError, match="1 to 7"):
        learning.table_value(np.zeros((8, 4)), np.zeros(8))


def _old_reinforce(case: np.ndarray, env: np.ndarray, env_length: int, q: int, rate: float) -> None:
    first = max(0, q - (env_length - 1))
    i = np.arange(first, q + 1)
    step = (rate / (i + 1.0))[:, None]
    case[first : q + 1] += step * (env[q - i] - case[first : q + 1])


def test_reinforce_is_the_numpy_expression() -> None:
    rng = np.random.default_rng(2)
    for _ in range(500):
        length, depth = int(rng.integers(2, 12)), int(rng.integers(2, 12))
        case, env = rng.random((length, 8)), rng.random((depth, 8))
        env_length = int(rng.integers(1, depth + 1))
        q, rate = int(rng.integers(0, length)), float(rng.random())
        want = case.copy()
        _old_reinforce(want, env, env_length, q, rate)
        learning.reinforce(case, env, env_length, q, rate)
        assert same(case, want)


def _old_choose_stochastic(
    rewards: np.ndarray, temperature: float, rng: np.random.Generator
) -> np.ndarray:
    n_params, bins = rewards.shape
    logits = rewards / temperature
    logits = logits - logits.max(axis=1, keepdims=True)
    prob = np.exp(logits)
    prob /= prob.sum(axis=1, keepdims=True)
    cum = np.cumsum(prob, axis=1)
    u = np.asarray(rng.random(n_params))
    chosen = np.minimum((cum < u[:, None]).sum(axis=1), bins - 1)
    return (chosen + rng.random(n_params)) / bins


@pytest.mark.parametrize("bins", [2, 5, 8, 9, 20, 100])
def test_explore_is_the_numpy_expression(bins: int) -> None:
    rng = np.random.default_rng(bins)
    for _ in range(300):
        rewards = rng.random((4, bins))
        if rng.random() < 0.3:
            rewards[:, : bins // 2] = rewards[:, :1]  # ties
        temperature = float(rng.choice([0.01, 0.1, 1.0, 10.0]))
        outputs, rho = _values(rng, 1)[0], float(rng.random())
        seed = int(rng.integers(2**32))
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        chosen = _old_choose_stochastic(rewards, temperature, a)
        want = np.clip((1.0 - rho) * outputs + rho * chosen, 0.0, 1.0)
        got = learning.explore(outputs, rho, rewards, "stochastic", temperature, b)
        assert same(got, want)
        assert a.random() == b.random()  # the same draws were taken


def test_high_inputs_and_goal_progress_are_the_numpy_expressions() -> None:
    rng = np.random.default_rng(3)
    for _ in range(2000):
        v_max, dt = float(rng.uniform(0.1, 2.0)), float(rng.choice([0.1, 0.05, 0.25]))
        p = Perceiver("high", v_max, dt, 2.0)
        b, i = p.batch, p.row
        b.goal[i], b.start[i], b.last[i] = rng.normal(0, 10, (3, 2))
        b.sums[i] = rng.random(4) * rng.integers(1, 20)
        b.steps[i] = int(rng.integers(0, 20))
        n = max(1, p.steps)
        span = v_max * dt * n
        progress = float(np.hypot(*(p.goal - p.start))) - float(np.hypot(*(p.goal - p.last)))
        net = float(np.hypot(*(p.last - p.start)))
        want = np.clip(
            np.array(
                [p.sums[0] / n, p.sums[1] / n, net / span, 0.5 + 0.5 * progress / span]
            ),
            0.0,
            1.0,
        )
        assert same(p.goal_progress(), progress)
        assert same(p.inputs(), want)


def test_low_inputs_are_the_numpy_expression() -> None:
    rng = np.random.default_rng(5)
    for _ in range(500):
        p = Perceiver("low", 0.5, 0.1, 2.0)
        p.sums[:] = rng.random(4) * rng.integers(1, 20) * rng.choice([1.0, -1.0, 3.0])
        p.batch.steps[p.row] = int(rng.integers(0, 20))
        assert same(p.inputs(), np.clip(p.sums / max(1, p.steps), 0.0, 1.0))


def _old_outcome(
    collisions: int, velocity: float, v_max: float, alpha: float, beta: float
) -> float:
    """``learning.outcome`` as it was, on Python floats."""
    rho = alpha * collisions + beta * (v_max - velocity) / v_max
    return float(min(1.0, max(0.0, rho)))


def _old_towards_goal(p: Perceiver, v_max: float, alpha: float, beta: float) -> float:
    return _old_outcome(p.contacts, p.goal_progress() / (p.steps * p.dt), v_max, alpha, beta)


class _OldStuck:
    """``outcome.Stuck`` around ``TowardsGoal`` as it was, on Python lists and floats."""

    def __init__(self, window: int, alpha: float, beta: float) -> None:
        self.window, self.alpha, self.beta = window, alpha, beta
        self.best: list[float] = []
        self.anchor: np.ndarray | None = None

    def begin_trial(self, start: np.ndarray, goal: np.ndarray) -> None:
        self.best = [float(np.hypot(*(goal - start)))]
        self.anchor = None

    def rho(self, p: Perceiver, v_max: float) -> float:
        now = float(np.hypot(*(p.goal - p.last)))
        best_before = self.best[-1]
        self.best.append(min(best_before, now))
        if len(self.best) > self.window + 1:
            del self.best[0]
        span = p.steps * p.dt
        inner = _old_towards_goal(p, v_max, self.alpha, self.beta)
        if len(self.best) == self.window + 1:
            stuck = self.best[0] - self.best[-1] < STUCK_PROGRESS * v_max * span * self.window
            if not stuck:
                self.anchor = None
            elif self.anchor is None:
                self.anchor = p.last.copy()
                return inner
        if self.anchor is None:
            return inner
        away = float(np.hypot(*(p.last - self.anchor)) - np.hypot(*(p.start - self.anchor)))
        moved = max(away, best_before - self.best[-1])
        return _old_outcome(p.contacts, moved / span, v_max, self.alpha, self.beta)


def test_outcome_rules_alone_and_in_a_batch_are_the_python_they_replaced() -> None:
    """Random walks of 16 robots, some crawling (stuck), judged by the Python rules as
    they were, by one rule per robot, and by one batched rule over a random subset of
    the robots at a time in a random order: the same bits."""
    rng = np.random.default_rng(6)
    n, window, v_max, dt, alpha, beta = 16, 3, 0.5, 0.1, 0.5, 1.0
    batch = PerceptionBatch(n)
    perceivers = [Perceiver("high", v_max, dt, 2.0) for _ in range(n)]
    for i, p in enumerate(perceivers):
        batch.adopt(i, p)
    goal = np.array([10.0, 3.0])
    old = [_OldStuck(window, alpha, beta) for _ in range(n)]
    alone = [Stuck(TowardsGoal(alpha, beta), window, alpha, beta) for _ in range(n)]
    together = Stuck(TowardsGoal(alpha, beta, n), window, alpha, beta)
    at = rng.normal(0.0, 1.0, (n, 2))
    for i, p in enumerate(perceivers):
        p.reset(at[i], goal)
        old[i].begin_trial(at[i].copy(), goal)
        alone[i].begin_trial(at[i].copy(), goal)
        together.begin_trial(at[i].copy(), goal, i)
    crawl = rng.random(n) < 0.5
    out = np.zeros(n)
    for _ in range(60):
        rows = rng.permutation(n)[: int(rng.integers(1, n + 1))].astype(np.intp)
        for i in rows.tolist():
            p = perceivers[i]
            p.reset(at[i], goal)
            at[i] = at[i] + rng.normal(0.0, 0.02 if crawl[i] else 0.3, 2)
            batch.last[i], batch.steps[i] = at[i], int(rng.integers(1, 15))
            batch.contacts[i] = int(rng.integers(0, 2))
        want = [old[i].rho(perceivers[i], v_max) for i in rows.tolist()]
        got = [alone[i].rho(perceivers[i], v_max) for i in rows.tolist()]
        together.judge(batch, rows, rows, v_max, dt, out[: rows.size])
        assert same(np.array(got), np.array(want)) and same(out[: rows.size], np.array(want))
        stuck = np.array([o.anchor is not None for o in old])
        assert (together.stuck == stuck).all()
        assert ([a.stuck[0] for a in alone] == stuck).all()
    assert together.stuck.any() and not together.stuck.all()


def test_match_and_prediction_criteria_use_a_correctly_rounded_sqrt() -> None:
    rng = np.random.default_rng(4)
    for var in [*rng.random(1000).tolist(), 0.0, 2.0, 1e-300, 3.0]:
        mean = float(rng.random())
        edge = mean + float(np.sqrt(var))  # the old criterion's bound
        assert learning.is_poor_match(np.nextafter(edge, 9.0), 2, mean, var)
        assert not learning.is_poor_match(edge, 2, mean, var)
        assert learning.is_good_prediction(edge, 1, mean, var)
        assert not learning.is_good_prediction(np.nextafter(edge, 9.0), 1, mean, var)



def test_bad_indices_raise_instead_of_reaching_outside_the_arrays() -> None:
    """The kernels check their bounds: what numpy refused, they refuse too."""
    table = np.zeros((4, 8))
    with pytest.raises(IndexError):
        learning.update_rewards(table, np.array([0.5, np.nan, 0.5, 0.5]), 1.0, 0.3)
    with pytest.raises(IndexError):
        learning.table_value(table, np.array([0.5, 0.5, 0.5, 0.5, 0.5]))
    with pytest.raises(IndexError):
        learning.reinforce(np.zeros((3, 8)), np.zeros((4, 8)), 4, q=5, rate=0.5)
    with pytest.raises(IndexError):
        learning.explore(np.zeros(5), 0.5, table, "stochastic", 0.1, np.random.default_rng(0))
