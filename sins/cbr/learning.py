"""The learning rules of paper 4.2–4.4 as small pure functions.

Every function works on normalised values in [0, 1] and on views of the library's
arrays; none allocates more than a few ``(L, D)`` rows.

The cycle runs these once per control interval on a handful of numbers, where a numpy
call costs more than its arithmetic; the per-interval ones are therefore written on
Python floats or as small compiled kernels (no fastmath) doing *the same IEEE
operations in the same order* as the numpy expressions they replaced:
``x < 0 → 0, x > 1 → 1, else x`` is ``np.clip(x, 0, 1)`` (NaN and -0.0 kept), and a
left-to-right sum of fewer than 8 terms is numpy's (its pairwise summation only splits
from 8 on). ``tests/cbr/test_cycle_identity.py`` holds every number of many runs to
the bits they had before. One exception, numerics revision 5
(:data:`sins.agent.trials.NUMERICS`): the exploration's Boltzmann weights take libm's
``exp`` and a left-to-right sum, where they took numpy's (its own SIMD ``exp`` on
AVX-512 machines, libm's elsewhere): the same bits on any CPU now, and a draw changes
only where a uniform falls within a last bit of a bin's edge.

Timeline (docs/design.md, *Timeline and alignment*): at interval ``t`` the match
``(n, p)`` aligned ``C(p)`` with ``E^t(0)`` and installed the outputs of ``C(q)``,
``q = p + 1`` (or ``q = p`` when ``p`` is the case's last position and there is no
next association). At ``t + 1`` the newest association ``E^{t+1}(0)`` holds what those
outputs produced, so the case now aligns as ``C(q - i) ↔ E^{t+1}(i)``. Reinforcement,
prediction and extension all index with ``q``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import J
from sins.cbr.retrieve import _scan

SQUARE = 2.0
"""The exponent the compiled rules square with, passed to them as an argument:
Python's ``x ** 2`` on a float is libm's ``pow(x, 2.0)``, which is not always ``x * x``
(it differs in about 1 value in 1,000 here), and LLVM rewrites a ``pow`` whose exponent
it can see is 2.0 into ``x * x``; an exponent that arrives at run time keeps libm's."""


def update_stats(used: int, mean: float, var: float, value: float) -> tuple[int, float, float]:
    """Running mean and sample variance (paper 4.2): the statistics after ``value``.

    ``var' = (used-1)/used · var + (mean'-mean)² + (value-mean')²/used`` (0 when
    ``used`` is 0), which is Welford's sample-variance update.
    """
    new_used, new_mean, new_var = _update_stats(used, mean, var, value, SQUARE)
    return int(new_used), float(new_mean), float(new_var)


@numba.njit(cache=True)
def _square(x: float, two: float) -> float:  # pragma: no cover - compiled
    """Python's ``x ** 2`` (``two`` is :data:`SQUARE`): libm's ``pow(|x|, 2.0)``."""
    return math.pow(abs(x), two)


@numba.njit(cache=True)
def _update_stats(
    used: int, mean: float, var: float, value: float, two: float
) -> tuple[int, float, float]:  # pragma: no cover - compiled
    """:func:`update_stats`, the IEEE operations of its Python original in order."""
    new_mean = (used * mean + value) / (used + 1)
    if used == 0:
        return 1, new_mean, 0.0
    new_var = (
        (used - 1) / used * var + _square(new_mean - mean, two)
        + _square(value - new_mean, two) / used
    )
    return used + 1, new_mean, new_var


@numba.njit(cache=True)
def _spread(mean: float, var: float) -> float:  # pragma: no cover - compiled
    """``mean + math.sqrt(max(var, 0.0))`` (Python's ``max`` keeps ``var`` unless 0 is
    larger: NaN and -0.0 stay)."""
    return mean + math.sqrt(0.0 if 0.0 > var else var)


@numba.njit(cache=True, inline="always")
def outcome(
    collisions: int, velocity: float, v_max: float, alpha: float = 0.5, beta: float = 1.0
) -> float:  # pragma: no cover - compiled
    """The reject value ρ = min(1, α·collisions + β·(v_max − v)/v_max), clipped to [0, 1].

    ``velocity`` is the interval's mean speed towards the goal (or its raw speed, by
    configuration); moving away from the goal gives ρ = 1. Inlined into the outcome
    rules' kernels (:mod:`sins.cbr.outcome`); the clip is Python's
    ``min(1.0, max(0.0, rho))``, NaN giving 0.
    """
    rho = alpha * collisions + beta * (v_max - velocity) / v_max
    low = rho if rho > 0.0 else 0.0
    return low if low < 1.0 else 1.0


def reinforce(
    case: NDArray[np.float64],
    env: NDArray[np.float64],
    env_length: int,
    q: int,
    rate: float,
) -> None:
    """Move the case towards the environment, in place (paper 4.4, incremental form).

    ``C(i) ← C(i) + λ/(i+1) · (E(q − i) − C(i))`` for ``i = 0 … q`` with ``q − i`` a
    valid history row (``q − i < env_length``).

    Args:
        case: ``(L, D)`` view of one case (forward time).
        env: ``(H, D)`` history, newest first.
        env_length: valid rows of ``env``.
        q: the case position aligned with ``E(0)``.
        rate: λ.
    """
    _reinforce(case, env, env_length, q, rate)


@numba.njit(cache=True, boundscheck=True)
def _reinforce(
    case: NDArray[np.float64], env: NDArray[np.float64], env_length: int, q: int, rate: float
) -> None:  # pragma: no cover - compiled
    """:func:`reinforce`'s loop: per element ``c + rate / (i + 1.0) * (e - c)``, the
    operations of the numpy expression it replaced (compiled without fastmath: no fused
    multiply-add, the same bits on any CPU)."""
    first = max(0, q - (env_length - 1))
    for i in range(first, q + 1):
        step = rate / (i + 1.0)
        for d in range(case.shape[1]):
            c = case[i, d]
            case[i, d] = c + step * (env[q - i, d] - c)


def prediction_error(
    case_inputs: NDArray[np.float64], env_inputs: NDArray[np.float64], weights: NDArray[np.float64]
) -> float:
    """Predictive similarity: weighted squared distance of the case's predicted inputs
    ``C_in(q)`` from the inputs that followed, ``E_in(0)`` (lower is better)."""
    return float(_prediction_error(case_inputs, env_inputs, weights))


@numba.njit(cache=True, boundscheck=True)
def _prediction_error(
    case_inputs: NDArray[np.float64], env_inputs: NDArray[np.float64], weights: NDArray[np.float64]
) -> float:  # pragma: no cover - compiled
    """``sum_d w_d · (c_d − e_d)²``, ``d`` ascending from 0.0 — what ``np.dot(weights,
    diff * diff)`` summed (BLAS adds fewer than 16 terms in order; with the learner's
    unit weights the products are exact either way)."""
    error = 0.0
    for d in range(case_inputs.shape[0]):
        diff = case_inputs[d] - env_inputs[d]
        error += weights[d] * (diff * diff)
    return error


def reinforce_case(
    cases: NDArray[np.float64],
    lengths: NDArray[np.int64],
    stats: tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]],
    n: int,
    q: int,
    env: NDArray[np.float64],
    env_length: int,
    weights: NDArray[np.float64],
    rate: float,
    max_case_size: int,
) -> bool:
    """A good interval of case ``n`` at position ``q`` (paper 4.3–4.4), in place: its
    prediction error (inputs ``C_in(q)`` against ``E_in(0)``, ``weights``) updates its
    prediction statistics ``stats`` (``used``, ``mean``, ``var`` per case); the case is
    reinforced towards ``env`` at ``rate`` (:func:`reinforce`); and when it predicted
    well (:func:`is_good_prediction`, the statistics before this error) at its last
    position, with room for one more, that association is repeated at its end. Returns
    whether the case was extended."""
    used, mean, var = stats
    return bool(_reinforce_case(cases, lengths, used, mean, var, n, q, env, env_length,
                                weights, rate, max_case_size, _NO_REWARDS, 0.0, 0.0, SQUARE))


_NO_REWARDS = np.zeros((0, 1, 1, 1))
"""No expected-reward tables to update (:func:`_reinforce_case`)."""


@numba.njit(cache=True, boundscheck=True)
def _reinforce_case(
    cases: NDArray[np.float64],
    lengths: NDArray[np.int64],
    used: NDArray[np.int64],
    mean: NDArray[np.float64],
    var: NDArray[np.float64],
    n: int,
    q: int,
    env: NDArray[np.float64],
    env_length: int,
    weights: NDArray[np.float64],
    rate: float,
    max_case_size: int,
    rewards: NDArray[np.float64],
    reward: float,
    reward_rate: float,
    two: float,
) -> bool:  # pragma: no cover - compiled
    """:func:`reinforce_case`; first, when ``rewards`` ``(C, P, K, bins)`` holds tables
    (``C > 0``), case ``n``'s first table is updated with ``reward`` at ``reward_rate``
    for the outputs of ``E(0)`` (:func:`update_rewards`)."""
    if rewards.shape[0] > 0:
        _update_rewards(rewards[n, 0], env[0, J:], reward, reward_rate)
    case = cases[n]
    error = _prediction_error(case[q, :J], env[0, :J], weights[:J])
    u, m, v = used[n], mean[n], var[n]
    predicted = u == 0 or error <= _spread(m, v)
    used[n], mean[n], var[n] = _update_stats(u, m, v, error, two)
    _reinforce(case, env, env_length, q, rate)
    last = lengths[n] - 1
    if not (predicted and q == last and last + 1 < max_case_size):
        return False
    for d in range(case.shape[1]):
        case[last + 1, d] = case[last, d]
    lengths[n] = last + 2
    return True


def value_bins(values: NDArray[np.float64], bins: int) -> NDArray[np.int64]:
    """Bin index of each normalised value in ``bins`` equal bins over [0, 1]."""
    return np.minimum((np.clip(values, 0.0, 1.0) * bins).astype(np.int64), bins - 1)


def table_value(rewards: NDArray[np.float64], values: NDArray[np.float64]) -> float:
    """Mean over the parameters of ``rewards`` ``(K, bins)`` at the bin of each of the
    finite ``values`` ``(K,)``, K < 8: ``rewards[arange(K), value_bins(values)].mean()``
    bit for bit (numpy sums fewer than 8 terms left to right)."""
    if not 0 < values.shape[0] < 8:
        raise ValueError(f"table_value takes 1 to 7 values, got {values.shape[0]}")
    return float(_table_value(rewards, values))


@numba.njit(cache=True, boundscheck=True)
def _bin(value: float, bins: int) -> int:  # pragma: no cover - compiled
    """:func:`value_bins` of one value (``int`` truncates as ``astype(int64)`` does)."""
    x = 0.0 if value < 0.0 else 1.0 if value > 1.0 else value
    return min(int(x * bins), bins - 1)


@numba.njit(cache=True, boundscheck=True)
def _table_value(
    rewards: NDArray[np.float64], values: NDArray[np.float64]
) -> float:  # pragma: no cover - compiled
    bins = rewards.shape[1]
    total = rewards[0, _bin(values[0], bins)]
    for k in range(1, values.shape[0]):
        total += rewards[k, _bin(values[k], bins)]
    return total / values.shape[0]


def update_rewards(
    rewards: NDArray[np.float64], values: NDArray[np.float64], reward: float, rate: float
) -> None:
    """Expected-reward update ``R ← R + rate·(r − R)`` of the bin each parameter value
    ``values`` ``(K,)`` fell in; ``rewards`` is ``(K, bins)``, updated in place."""
    _update_rewards(rewards, values, reward, rate)


@numba.njit(cache=True, boundscheck=True)
def _update_rewards(
    rewards: NDArray[np.float64], values: NDArray[np.float64], reward: float, rate: float
) -> None:  # pragma: no cover - compiled
    bins = rewards.shape[1]
    for k in range(values.shape[0]):
        b = _bin(values[k], bins)
        r = rewards[k, b]
        rewards[k, b] = r + rate * (reward - r)


METHODS = ("stochastic", "select-best")
"""The exploration's ways of choosing values; a method's code is its index here."""


def draws(method: str, shape: tuple[int, int]) -> int:
    """How many uniform draws :func:`choose_values` takes for ``rewards`` of ``shape``."""
    if method == "stochastic":
        return 2 * shape[0]
    if method == "select-best":
        return shape[0] * shape[1]
    raise ValueError(f"unknown adaptation method {method!r}")


def choose_values(
    rewards: NDArray[np.float64], method: str, temperature: float, rng: np.random.Generator
) -> NDArray[np.float64]:
    """The exploration's "random" value of each parameter, ``(K,)`` in [0, 1].

    ``stochastic``: a bin drawn with Boltzmann probability ``∝ exp(R / temperature)``, a
    value uniform inside it. ``select-best``: the bin with the highest expected reward
    (ties broken at random), its centre. The draws are :func:`draws` uniforms of ``rng``,
    taken at once (the same stream as any split of them).
    """
    uniforms = rng.random(draws(method, rewards.shape))
    out = np.empty(rewards.shape[0])
    _choose(rewards, METHODS.index(method), temperature, uniforms, 0, out)
    return out


@numba.njit(cache=True, boundscheck=True)
def _choose(
    rewards: NDArray[np.float64],
    method: int,
    temperature: float,
    uniforms: NDArray[np.float64],
    at: int,
    out: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """:func:`choose_values` into ``out`` with method ``method`` (its :data:`METHODS`
    index), its draws ``uniforms[at:]`` in order; returns the index after the last one
    taken. Stochastic: row ``k`` takes ``u = uniforms[at + k]`` and ``offset =
    uniforms[at + n + k]`` (n rows); ``exp`` is libm's and a row's sum runs left to right,
    so the same bits on any CPU. Select-best: row ``k``'s jitter is ``uniforms[at + k ·
    bins:]``; the first highest jitter among the bins within 1e-12 of the best wins."""
    n_params, bins = rewards.shape
    if method == 0:
        for k in range(n_params):
            top = rewards[k, 0] / temperature
            for j in range(1, bins):
                top = max(top, rewards[k, j] / temperature)
            total = 0.0
            for j in range(bins):
                total += math.exp(rewards[k, j] / temperature - top)
            u = uniforms[at + k]
            below = 0
            cum = 0.0
            for j in range(bins):
                p = math.exp(rewards[k, j] / temperature - top) / total
                cum = p if j == 0 else cum + p
                if cum < u:
                    below += 1
            out[k] = (min(below, bins - 1) + uniforms[at + n_params + k]) / bins
        return at + 2 * n_params
    for k in range(n_params):
        best = rewards[k, 0]
        for j in range(1, bins):
            best = max(best, rewards[k, j])
        chosen, top = 0, -2.0
        for j in range(bins):
            jitter = uniforms[at + k * bins + j] if rewards[k, j] >= best - 1e-12 else -1.0
            if jitter > top:
                chosen, top = j, jitter
        out[k] = (chosen + 0.5) / bins
    return at + n_params * bins


def explore(
    outputs: NDArray[np.float64],
    rho: float,
    rewards: NDArray[np.float64],
    method: str,
    temperature: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """New outputs ``(1 − ρ)·C_k + ρ·random_k`` (paper 4.4) for ``outputs`` ``(K,)``."""
    return _mix(outputs, rho, choose_values(rewards, method, temperature, rng))


@numba.njit(cache=True, boundscheck=True)
def _mix(
    outputs: NDArray[np.float64], rho: float, chosen: NDArray[np.float64]
) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``np.clip((1.0 - rho) * outputs + rho * chosen, 0.0, 1.0)`` per element."""
    out = np.empty(outputs.shape[0])
    for k in range(outputs.shape[0]):
        x = (1.0 - rho) * outputs[k] + rho * chosen[k]
        out[k] = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x
    return out


def is_poor_match(sm: float, used: int, mean: float, var: float) -> bool:
    """Relative-similarity criterion: worse than the case's mean past match by more than
    one standard deviation. Needs two past matches (before that there is no spread)."""
    return bool(_poor_match(sm, used, mean, var))


@numba.njit(cache=True)
def _poor_match(sm: float, used: int, mean: float, var: float) -> bool:  # pragma: no cover
    return used >= 2 and sm > _spread(mean, var)


def is_good_prediction(error: float, used: int, mean: float, var: float) -> bool:
    """The case predicted within one standard deviation of its mean predictive
    similarity (the first prediction always counts as good: nothing to compare with)."""
    return used == 0 or error <= float(_spread(mean, var))


def match_case(
    cases: NDArray[np.float64],
    lengths: NDArray[np.int64],
    n_cases: int,
    stats: tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]],
    env: NDArray[np.float64],
    env_length: int,
    weights: NDArray[np.float64],
    learning: bool,
    full: bool,
) -> tuple[int, int, int, int, float]:
    """The best case and position for ``env`` among the library's first ``n_cases``
    (:func:`sins.cbr.retrieve.retrieve`'s scan, paper 4.2), judged by the relative
    similarity criterion and counted in the retrieval statistics ``stats`` (``used``,
    ``mean``, ``var`` per case), in place.

    Returns ``(status, n, p, q, sm)``: ``status`` 0, or the scan's error code (call
    ``retrieve`` for its message); the match ``(n, p)`` with similarity ``sm`` and the
    position ``q`` whose outputs it installs, ``min(p + 1, l_C)`` — or ``q = -1`` when
    ``learning``, the library is not ``full`` and the match is poor (:func:`is_poor_match`):
    a case is to be created, and the statistics are left as they were. Without
    ``learning`` the statistics are not updated."""
    used, mean, var = stats
    status, n, p, q, sm = _match_case(cases, lengths, n_cases, used, mean, var, env,
                                      env_length, weights, learning, full, SQUARE)
    return int(status), int(n), int(p), int(q), float(sm)


@numba.njit(cache=True, boundscheck=True)
def _match_case(
    cases: NDArray[np.float64],
    lengths: NDArray[np.int64],
    n_cases: int,
    used: NDArray[np.int64],
    mean: NDArray[np.float64],
    var: NDArray[np.float64],
    env: NDArray[np.float64],
    env_length: int,
    weights: NDArray[np.float64],
    learning: bool,
    full: bool,
    two: float,
) -> tuple[int, int, int, int, float]:  # pragma: no cover - compiled
    k = min(env_length, cases.shape[1])
    status, n, p, sm = _scan(cases[:n_cases], lengths[:n_cases], env[:k], weights)
    if status != 0:
        return status, n, p, -1, sm
    q = min(p + 1, lengths[n] - 1)
    if not learning:
        return 0, n, p, q, sm
    u, m, v = used[n], mean[n], var[n]
    if not full and _poor_match(sm, u, m, v):
        return 0, n, p, -1, sm
    used[n], mean[n], var[n] = _update_stats(u, m, v, sm, two)
    return 0, n, p, q, sm
