"""Tests for ``sins.cbr.retrieve`` against a literal, slow reference of paper 4.2."""

from __future__ import annotations

import math
import os
import platform
import re
import subprocess
import sys

import numba
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from sins.cbr.retrieve import _block_finite, _scan, retrieve, similarity_matrix

GARBAGE_VALUES = (np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, 7.0)


# --------------------------------------------------------------------------------------
# The reference: the paper's formula, term by term, in plain Python floats.
# --------------------------------------------------------------------------------------


def sm_reference(case_rows, env, env_length, weights, p):
    """SM(E, C, p) = sum_d w_d * sum_{i=0}^{min(p, l_E)} (E_d(i) - C_d(p - i))^2 / (p + 1)."""
    l_e = env_length - 1
    total = 0.0
    for d in range(len(weights)):
        inner = 0.0
        for i in range(min(p, l_e) + 1):
            inner += (float(env[i][d]) - float(case_rows[p - i][d])) ** 2 / (p + 1)
        total += float(weights[d]) * inner
    return total


def sm_literal(case_rows, env, env_length, weights, p):
    """SM(p) in ``retrieve``'s fixed order: per lag i ascending the sum over d ascending of
    w_d * diff**2, those lag sums added in increasing i, then one division by p + 1."""
    total = 0.0
    for i in range(min(p, env_length - 1) + 1):
        lag = 0.0
        for d in range(len(weights)):
            diff = float(env[i][d]) - float(case_rows[p - i][d])
            lag += float(weights[d]) * (diff * diff)
        total += lag
    return total / (p + 1)


def retrieve_literal(cases, lengths, env, env_length, weights):
    """Every (n, p) scored in full by ``sm_literal``; strict '<' keeps the lowest n, then p."""
    best = (-1, -1, math.inf)
    for n in range(len(cases)):
        for p in range(int(lengths[n])):
            sm = sm_literal(cases[n], env, env_length, weights, p)
            if sm < best[2]:
                best = (n, p, sm)
    return best


def sm_main(cases, lengths, env, env_length, weights):
    """SM (N, L) as main's retrieve rescored its candidates before the compiled scan (numpy,
    a BLAS product per lag); its answer was the first minimum of these values."""
    n_cases, max_len, _ = np.shape(cases)
    k = min(env_length, max_len)
    out = np.full((n_cases, max_len), np.inf)
    for n in range(n_cases):
        for p in range(int(lengths[n])):
            q = p - np.arange(k)  # case row paired with E(i); only q >= 0 counts
            diff = env[:k] - cases[n, np.maximum(q, 0)]
            per_lag = np.where(q >= 0, (diff * diff) @ weights, 0.0)
            out[n, p] = per_lag.sum() / (p + 1.0)
    return out


def similarity_reference(cases, lengths, env, env_length, weights):
    n_cases, max_len, _ = np.shape(cases)
    out = np.full((n_cases, max_len), np.inf)
    for n in range(n_cases):
        for p in range(int(lengths[n])):
            out[n, p] = sm_reference(cases[n], env, env_length, weights, p)
    return out


def retrieve_reference(cases, lengths, env, env_length, weights):
    """Exhaustive search; strict '<' keeps the lowest n, then the lowest p, on ties."""
    if len(cases) == 0:
        raise ValueError("empty library")
    best = (-1, -1, math.inf)
    for n in range(len(cases)):
        for p in range(int(lengths[n])):
            sm = sm_reference(cases[n], env, env_length, weights, p)
            if sm < best[2]:
                best = (n, p, sm)
    return best


# --------------------------------------------------------------------------------------
# Random libraries
# --------------------------------------------------------------------------------------


def make_library(rng, n_cases, max_len, n_dims, hist, env_length, *, garbage=np.nan):
    """Random library with valid values in [0, 1] and ``garbage`` beyond every length."""
    cases = rng.random((n_cases, max_len, n_dims))
    lengths = rng.integers(1, max_len + 1, n_cases)
    for n, length in enumerate(lengths):
        cases[n, length:] = garbage
    env = rng.random((hist, n_dims))
    env[env_length:] = garbage
    return cases, lengths, env


@st.composite
def libraries(draw):
    n_cases = draw(st.integers(1, 9))
    max_len = draw(st.integers(1, 13))  # > 10 spans two position chunks
    n_dims = draw(st.integers(1, 4))
    hist = draw(st.integers(1, 16))  # both shorter and longer than max_len
    env_length = draw(st.integers(1, hist))
    seed = draw(st.integers(0, 2**32 - 1))
    garbage = draw(st.sampled_from(GARBAGE_VALUES))
    rng = np.random.default_rng(seed)
    cases, lengths, env = make_library(
        rng, n_cases, max_len, n_dims, hist, env_length, garbage=garbage
    )
    if draw(st.booleans()):
        lengths[:] = 1
        cases[:, 1:] = garbage
    weights = rng.random(n_dims) * 2.0
    weights[rng.random(n_dims) < 0.25] = 0.0  # some zero weights, never all on purpose
    block_size = draw(st.sampled_from([1, 2, 3, 256]))
    return cases, lengths, env, env_length, weights, block_size


@settings(max_examples=300, deadline=None)
@given(libraries())
def test_matches_reference_on_random_libraries(lib):
    cases, lengths, env, env_length, weights, block_size = lib
    expected = similarity_reference(cases, lengths, env, env_length, weights)
    got = similarity_matrix(cases, lengths, env, env_length, weights, block_size=block_size)

    assert got.shape == expected.shape
    assert np.array_equal(np.isinf(got), np.isinf(expected))
    finite = np.isfinite(expected)
    assert np.all(got[finite] >= 0.0)
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-11, atol=1e-12)

    n, p, sm = retrieve(cases, lengths, env, env_length, weights)
    assert (n, p, sm) == retrieve_literal(cases, lengths, env, env_length, weights)
    n_ref, p_ref, sm_ref = retrieve_reference(cases, lengths, env, env_length, weights)
    if weights.any():
        # Continuous random data: no near-ties, so the paper's order agrees on the argmin.
        assert (n, p) == (n_ref, p_ref)
    else:
        assert (n, p, sm) == (0, 0, 0.0)  # everything ties at 0: first case, first position
    assert sm == pytest.approx(sm_ref, rel=1e-12, abs=1e-15)
    assert isinstance(n, int) and isinstance(p, int) and isinstance(sm, float)


@st.composite
def tie_prone_libraries(draw):
    """Libraries for bitwise checks: continuous values, small integers (many exact ties
    between cases and positions) or a large common offset; duplicated cases; garbage
    beyond every length; environments shorter and longer than the cases."""
    n_cases = draw(st.integers(1, 8))
    max_len = draw(st.integers(1, 12))
    n_dims = draw(st.integers(1, 4))
    hist = draw(st.integers(1, 14))
    env_length = draw(st.integers(1, hist))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["uniform", "integers", "offset"]))
    if kind == "uniform":
        cases = rng.random((n_cases, max_len, n_dims))
        env = rng.random((hist, n_dims))
    elif kind == "integers":
        cases = rng.integers(0, 3, (n_cases, max_len, n_dims)).astype(np.float64)
        env = rng.integers(0, 3, (hist, n_dims)).astype(np.float64)
    else:
        cases = 1e4 + rng.random((n_cases, max_len, n_dims)) * 1e-6
        env = 1e4 + rng.random((hist, n_dims)) * 1e-6
    lengths = rng.integers(1, max_len + 1, n_cases)
    for _ in range(draw(st.integers(0, 3))):  # duplicates: exact ties between cases
        src, dst = rng.integers(0, n_cases, 2)
        cases[dst], lengths[dst] = cases[src], lengths[src]
    garbage = draw(st.sampled_from(GARBAGE_VALUES))
    for n, length in enumerate(lengths):
        cases[n, length:] = garbage
    env[env_length:] = garbage
    if draw(st.booleans()):
        weights = rng.choice([0.0, 0.5, 1.0, 2.0], n_dims)
    else:
        weights = rng.random(n_dims) * 2.0
        weights[rng.random(n_dims) < 0.25] = 0.0
    return cases, lengths, env, env_length, weights


@settings(max_examples=400, deadline=None)
@given(tie_prone_libraries())
def test_equals_the_literal_python_loop_bitwise(lib):
    cases, lengths, env, env_length, weights = lib
    got = retrieve(cases, lengths, env, env_length, weights)
    assert got == retrieve_literal(cases, lengths, env, env_length, weights)
    assert math.isfinite(got[2]) and got[2] >= 0.0


@settings(max_examples=300, deadline=None)
@given(libraries())
def test_agrees_with_mains_implementation_where_its_best_is_clear(lib):
    cases, lengths, env, env_length, weights, _ = lib
    old = sm_main(cases, lengths, env, env_length, weights)
    ranked = np.sort(old, axis=None)
    # Only where main's best is unique by a margin: ties and near-ties may legitimately
    # go another way once the rounding changes.
    assume(ranked.size == 1 or ranked[1] - ranked[0] > 1e-9 * max(1.0, ranked[0]))
    first = int(np.argmin(old))
    n, p, sm = retrieve(cases, lengths, env, env_length, weights)
    assert (n, p) == divmod(first, cases.shape[1])
    assert abs(sm - float(old.flat[first])) <= 1e-12


@pytest.mark.parametrize(
    ("n_cases", "max_len", "n_dims", "hist", "env_length"),
    [
        (40, 20, 8, 20, 20),  # the production shape
        (40, 20, 8, 20, 7),  # environment history still filling up
        (30, 6, 8, 25, 25),  # env_length > L: old history never used
        (25, 12, 3, 1, 1),  # single-association environment
        (700, 4, 2, 3, 3),  # several default-size blocks
    ],
)
def test_matches_reference_on_larger_libraries(n_cases, max_len, n_dims, hist, env_length):
    rng = np.random.default_rng(n_cases * 1000 + max_len)
    cases, lengths, env = make_library(rng, n_cases, max_len, n_dims, hist, env_length)
    weights = np.ones(n_dims)
    expected = similarity_reference(cases, lengths, env, env_length, weights)
    got = similarity_matrix(cases, lengths, env, env_length, weights)
    finite = np.isfinite(expected)
    assert np.array_equal(finite, np.isfinite(got))
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-11, atol=1e-12)
    n, p, sm = retrieve(cases, lengths, env, env_length, weights)
    assert (n, p, sm) == retrieve_literal(cases, lengths, env, env_length, weights)
    n_ref, p_ref, sm_ref = retrieve_reference(cases, lengths, env, env_length, weights)
    assert (n, p) == (n_ref, p_ref)
    assert sm == pytest.approx(sm_ref, rel=1e-12)


# --------------------------------------------------------------------------------------
# Ties
# --------------------------------------------------------------------------------------


def test_identical_cases_tie_goes_to_lowest_n():
    rng = np.random.default_rng(3)
    cases, lengths, env = make_library(rng, 8, 6, 3, 6, 6)
    lengths[:] = 6
    cases = rng.random((8, 6, 3))
    best = cases[2].copy()
    best[:4] = env[:4][::-1]  # best[q] = env[3 - q]: SM(p=3) = 0
    cases[5] = cases[2] = best
    weights = np.ones(3)
    assert retrieve(cases, lengths, env, 6, weights) == (2, 3, 0.0)
    cases[:] = best  # every case identical
    assert retrieve(cases, lengths, env, 6, weights) == (0, 3, 0.0)


def test_tie_on_position_goes_to_lowest_p():
    # D = 1, env_length = 1, E(0) = 0, so SM(p) = C(p)**2 / (p + 1), exactly representable:
    # C = [3, 1, 3, 3, 3, 3, 3, 2] gives 9, 0.5, 3, 2.25, 1.8, 1.5, 1.29, 0.5.
    row = np.array([3.0, 1.0, 3.0, 3.0, 3.0, 3.0, 3.0, 2.0])
    env = np.array([[0.0], [np.nan], [np.nan]])  # rows beyond env_length are garbage
    cases = row[None, :, None]
    assert retrieve(cases, [8], env, 1, [1.0]) == (0, 1, 0.5)
    assert retrieve(cases, [7], env, 1, [1.0]) == (0, 1, 0.5)
    # The tie at 0.5 sits at p = 7 in case 0 and p = 1 in case 1: lowest n wins first.
    swapped = row.copy()
    swapped[1], swapped[7] = 3.0, 2.0
    lib = np.stack([swapped, row])[:, :, None]
    assert retrieve(lib, [8, 8], env, 1, [1.0]) == (0, 7, 0.5)


def test_exact_tie_is_not_broken_by_kernel_round_off():
    # C0 = E + delta and C1 = E - delta have bit-identical squared differences, so the
    # literal SM ties exactly; the expanded-square kernel rounds these two differently
    # (for this data it ranks case 1 first). The tie must still go to case 0.
    env = np.array([[10.20345524067615, 10.26231334044185]])
    delta = np.array([[0.09131853981595157, 0.15070538258517416]])
    c0, c1 = env + delta, env - delta
    assert np.array_equal((env - c0) ** 2, (env - c1) ** 2)
    cases = np.stack([c0, c1])
    n_ref, p_ref, sm_ref = retrieve_reference(cases, [1, 1], env, 1, [1.0, 1.0])
    assert (n_ref, p_ref) == (0, 0)
    n, p, sm = retrieve(cases, [1, 1], env, 1, [1.0, 1.0])
    assert (n, p) == (0, 0)
    assert sm == pytest.approx(sm_ref, rel=1e-15)


# --------------------------------------------------------------------------------------
# Garbage beyond lengths / env_length
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("garbage", GARBAGE_VALUES)
def test_garbage_rows_do_not_influence(garbage):
    rng = np.random.default_rng(11)
    clean, lengths, env = make_library(rng, 300, 10, 5, 12, 9, garbage=0.0)
    dirty = clean.copy()
    dirty_env = env.copy()
    for n, length in enumerate(lengths):
        dirty[n, length:] = garbage
    dirty_env[9:] = garbage
    weights = np.array([1.0, 0.0, 2.0, 1.0, 0.5])
    for block_size in (1, 64, 256):
        ref = similarity_matrix(clean, lengths, env, 9, weights, block_size=block_size)
        got = similarity_matrix(dirty, lengths, dirty_env, 9, weights, block_size=block_size)
        np.testing.assert_array_equal(got, ref)
    assert retrieve(dirty, lengths, dirty_env, 9, weights) == (
        retrieve(clean, lengths, env, 9, weights)
    )


def test_partly_nan_garbage_in_a_few_cases():
    rng = np.random.default_rng(12)
    cases, lengths, env = make_library(rng, 50, 8, 4, 8, 8, garbage=0.0)
    weights = np.ones(4)
    expected = similarity_reference(cases, lengths, env, 8, weights)
    short = np.flatnonzero(lengths < 8)[:3]
    cases[short, -1, 0] = np.nan
    got = similarity_matrix(cases, lengths, env, 8, weights)
    np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-12)


# --------------------------------------------------------------------------------------
# Properties of SM
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(("env_length", "p_star"), [(20, 19), (20, 7), (5, 12), (1, 0), (3, 2)])
def test_case_equal_to_reversed_history_matches_exactly(env_length, p_star):
    rng = np.random.default_rng(env_length * 100 + p_star)
    cases, lengths, env = make_library(rng, 200, 20, 8, 20, env_length)
    target = 137
    lengths[target] = 20
    cases[target] = rng.random((20, 8))
    for i in range(min(p_star, env_length - 1) + 1):
        cases[target, p_star - i] = env[i]  # C(p* - i) = E(i)
    weights = np.ones(8)
    assert retrieve(cases, lengths, env, env_length, weights) == (target, p_star, 0.0)
    sm = similarity_matrix(cases, lengths, env, env_length, weights)
    assert 0.0 <= sm[target, p_star] < 1e-12


def test_sm_is_non_negative_under_heavy_cancellation():
    # Large common offset: A + B - 2X cancels almost completely; round-off must be clipped.
    rng = np.random.default_rng(5)
    env = 1e4 + rng.random((10, 6)) * 1e-6
    cases = np.repeat(env[::-1][None], 50, axis=0) + rng.random((50, 10, 6)) * 1e-9
    lengths = np.full(50, 10)
    sm = similarity_matrix(cases, lengths, env, 10, np.ones(6))
    assert np.all(sm >= 0.0)
    n, p, best = retrieve(cases, lengths, env, 10, np.ones(6))
    n_ref, p_ref, sm_ref = retrieve_reference(cases, lengths, env, 10, np.ones(6))
    # The kernel's own values are swamped by round-off here (SM ~ 1e-18 against terms
    # ~ 1e8), yet the literal re-evaluation in retrieve still finds the reference's answer.
    assert (n, p) == (n_ref, p_ref)
    assert best == pytest.approx(sm_ref, rel=1e-9)


def test_zero_weights_ignore_their_dimension():
    rng = np.random.default_rng(8)
    cases, lengths, env = make_library(rng, 60, 9, 4, 9, 9, garbage=0.0)
    weights = np.array([1.0, 0.0, 1.0, 0.0])
    scrambled = cases.copy()
    scrambled[:, :, [1, 3]] = rng.random((60, 9, 2)) * 100.0
    env2 = env.copy()
    env2[:, 1] = -50.0
    a = similarity_matrix(cases, lengths, env, 9, weights)
    b = similarity_matrix(scrambled, lengths, env2, 9, weights)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert (
        retrieve(cases, lengths, env, 9, weights)[:2]
        == retrieve_reference(scrambled, lengths, env2, 9, weights)[:2]
    )
    zero = np.zeros(4)
    assert np.all(
        similarity_matrix(cases, lengths, env, 9, zero)[lengths[:, None] > np.arange(9)] == 0
    )
    assert retrieve(cases, lengths, env, 9, zero) == (0, 0, 0.0)


def test_divisor_is_p_plus_one_even_with_short_history():
    # One-association environment, a 3-long case: SM(p) = (E(0) - C(p))^2 / (p + 1).
    env = np.array([[1.0]])
    case = np.array([[[0.0], [0.0], [0.0]]])
    sm = similarity_matrix(case, [3], env, 1, [1.0])
    np.testing.assert_allclose(sm, [[1.0, 0.5, 1.0 / 3.0]], rtol=1e-14)
    assert retrieve(case, [3], env, 1, [1.0]) == (0, 2, pytest.approx(1.0 / 3.0, rel=1e-15))


def test_block_size_and_input_layout_do_not_matter():
    rng = np.random.default_rng(21)
    cases, lengths, env = make_library(rng, 257, 11, 5, 11, 11, garbage=0.0)
    weights = rng.random(5)
    ref = similarity_matrix(cases, lengths, env, 11, weights)
    for block_size in (1, 7, 256, 1000):
        got = similarity_matrix(cases, lengths, env, 11, weights, block_size=block_size)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)
    wide = np.zeros((257, 14, 5))
    wide[:, :11] = cases
    view = wide[:, :11]  # not C-contiguous
    np.testing.assert_allclose(similarity_matrix(view, lengths, env, 11, weights), ref, rtol=1e-12)
    fortran = np.asfortranarray(cases)
    assert retrieve(fortran, lengths, env, 11, weights) == retrieve(
        cases, lengths, env, 11, weights
    )
    single = cases.astype(np.float32)
    ref32 = similarity_reference(single.astype(np.float64), lengths, env, 11, weights)
    np.testing.assert_allclose(
        similarity_matrix(single, lengths, env, 11, weights), ref32, rtol=1e-11, atol=1e-12
    )


# --------------------------------------------------------------------------------------
# The compiled scan: one signature, nothing compiled at import, no fused multiply-add
# --------------------------------------------------------------------------------------


def test_one_compiled_signature_whatever_the_input_layout():
    rng = np.random.default_rng(31)
    cases, lengths, env = make_library(rng, 30, 9, 4, 12, 10, garbage=0.0)
    weights = rng.random(4)
    expected = retrieve_literal(cases, lengths, env, 10, weights)
    wide = np.zeros((30, 12, 4))
    wide[:, :9] = cases
    frozen, frozen_w = cases.copy(), weights.copy()
    frozen.setflags(write=False)
    frozen_w.setflags(write=False)
    variants = [
        (cases, lengths, env, weights),
        (np.asfortranarray(cases), lengths.astype(np.int32), env, weights),
        (wide[:, :9], lengths.astype(np.uint8), np.asfortranarray(env), list(weights)),
        (frozen, tuple(lengths), env[::-1][::-1], frozen_w),
        (cases.tolist(), lengths.tolist(), env.tolist(), weights.tolist()),
    ]
    for c, lens, e, w in variants:
        assert retrieve(c, lens, e, 10, w) == expected
    library = np.zeros((50, 9, 4))
    library[:30] = cases
    sub = library[:30]  # how the learner passes its library: a leading slice, no copy
    assert retrieve(sub, lengths, env, 10, weights) == expected
    single = cases.astype(np.float32)
    assert retrieve(single, lengths, env, 10, weights) == retrieve_literal(
        single, lengths, env, 10, weights
    )
    assert len(_scan.signatures) == 1


@pytest.mark.slow
def test_importing_the_module_compiles_nothing():
    code = (
        "import importlib; m = importlib.import_module('sins.cbr.retrieve'); "
        "print(len(m._scan.signatures), len(m._check_values.signatures))"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == ["0", "0"]


# x86-64 FMA3/FMA4 (vfmadd231sd, vfnmsub..., vfmaddsd) and AArch64 (fmadd, fmla) mnemonics.
FMA_MNEMONIC = re.compile(r"\b(v?fn?m(add|sub)\w*|fml[as]\w*)\b", re.IGNORECASE)


def test_fma_pattern_recognises_fused_instructions():
    for asm in ("vfmadd231sd %xmm1, %xmm2, %xmm0", "\tvfnmsub213pd", "fmadd d0, d1, d2, d3"):
        assert FMA_MNEMONIC.search(asm)
    for asm in ("vmulsd %xmm1, %xmm2, %xmm0", "vaddsd", "vsubsd", "fmul d0, d1, d2"):
        assert not FMA_MNEMONIC.search(asm)


@pytest.mark.skipif(
    platform.machine().lower() not in {"x86_64", "amd64", "aarch64", "arm64"},
    reason="FMA mnemonics listed for x86-64 and AArch64 only",
)
def test_scan_machine_code_has_no_fused_multiply_add():
    # A fused a*b + c rounds once instead of twice: where the CPU has FMA (this machine's
    # does) contracted code would give other bits than a CPU without it.
    # Cached code cannot be inspected: compile the same function with the same options
    # (and the same inlined _lag_term) afresh, for the one signature retrieve uses.
    retrieve(np.ones((2, 3, 2)), [3, 2], np.zeros((4, 2)), 4, np.ones(2))
    fresh = numba.njit(_scan.py_func)
    fresh.compile(_scan.signatures[0])
    asm = "\n".join(fresh.inspect_asm().values())
    ir = "\n".join(fresh.inspect_llvm().values())
    assert "mul" in asm.lower() and "fmul" in ir  # real listings, not empty placeholders
    assert not FMA_MNEMONIC.search(asm)
    assert not re.search(r"\bf(mul|add|sub|div) (fast|contract|reassoc)\b", ir)


def test_identical_cases_score_every_term_and_keep_the_first():
    # Worst case for the early exit: every case ties with the best, so nothing is abandoned
    # before its last term, and the strict '<' keeps case 0.
    rng = np.random.default_rng(32)
    env = rng.random((12, 3))
    cases = np.repeat(rng.random((1, 12, 3)), 40, axis=0)
    lengths = np.full(40, 12)
    n, p, sm = retrieve(cases, lengths, env, 12, np.ones(3))
    assert n == 0
    assert (n, p, sm) == retrieve_literal(cases, lengths, env, 12, np.ones(3))


def test_early_exit_keeps_a_position_whose_partial_sum_equals_the_rounded_bar():
    # best = b at case 0; case 1 at p = 2 has partial sum a = fl(3 b) after lag 0 and zero
    # terms after it, and fl(a / 3) < b: it wins. An exit on "partial >= fl(best (p+1))"
    # would abandon it; the scan's strict "partial > fl(best (p+1))" must not.
    b = 0.7963731233100722
    a = b * 3.0
    assert a / 3.0 < b
    env = np.array([[0.0, 0.0], [5.0, 5.0], [9.0, 9.0]])
    cases = np.array(
        [
            [[1.0, 0.0], [np.nan, np.nan], [np.nan, np.nan]],  # SM(0) = b
            [[9.0, 9.0], [5.0, 5.0], [0.0, 1.0]],  # SM(2) = (a + 0 + 0) / 3
        ]
    )
    weights = np.array([b, a])
    expected = (1, 2, a / 3.0)
    assert retrieve_literal(cases, [1, 3], env, 3, weights) == expected
    assert retrieve(cases, [1, 3], env, 3, weights) == expected


def test_overflow_beyond_lag_zero_only_loses():
    # E(1) is huge: every position p >= 1 overflows to inf (a zero weight would make it
    # NaN); both only lose, and p = 0 (the lag-0 term alone) wins.
    env = np.array([[0.5, 0.5], [1e200, 1e200]])
    cases = np.full((2, 3, 2), 0.25)
    for weights in ([1.0, 1.0], [1.0, 0.0]):
        assert retrieve(cases, [3, 3], env, 2, weights) == retrieve_literal(
            cases, [3, 3], env, 2, weights
        )
        assert retrieve(cases, [3, 3], env, 2, weights)[:2] == (0, 0)


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


def test_empty_library_raises():
    env = np.zeros((4, 3))
    with pytest.raises(ValueError, match="empty"):
        retrieve(np.zeros((0, 5, 3)), np.zeros(0, dtype=int), env, 4, np.ones(3))
    with pytest.raises(ValueError, match="empty"):
        similarity_matrix(np.zeros((0, 5, 3)), np.zeros(0, dtype=int), env, 4, np.ones(3))


@pytest.mark.parametrize(
    "change",
    [
        {"lengths": np.array([0, 3])},
        {"lengths": np.array([4, 3])},
        {"lengths": np.array([1.0, 2.0])},
        {"lengths": np.array([1, 2, 3])},
        {"env_length": 0},
        {"env_length": 6},
        {"weights": np.array([1.0, -1.0])},
        {"weights": np.array([1.0, np.nan])},
        {"weights": np.ones(3)},
        {"env": np.zeros((5, 3))},
        {"cases": np.zeros((2, 3))},
    ],
)
def test_bad_arguments_raise(change):
    args = {
        "cases": np.zeros((2, 3, 2)),
        "lengths": np.array([2, 3]),
        "env": np.zeros((5, 2)),
        "env_length": 4,
        "weights": np.ones(2),
    }
    args.update(change)
    with pytest.raises(ValueError):
        retrieve(**args)
    with pytest.raises(ValueError):
        similarity_matrix(**args)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_valid_data_raises(bad):
    rng = np.random.default_rng(2)
    cases, lengths, env = make_library(rng, 20, 5, 3, 5, 5, garbage=0.0)
    lengths[4] = 3
    cases[4, 2, 1] = bad  # the last valid row of case 4
    with pytest.raises(ValueError, match="non-finite"):
        retrieve(cases, lengths, env, 5, np.ones(3))
    cases[4, 2, 1] = 0.5
    env[3, 0] = bad  # valid env row
    with pytest.raises(ValueError, match="non-finite"):
        similarity_matrix(cases, lengths, env, 5, np.ones(3))
    assert retrieve(cases, lengths, env, 3, np.ones(3))[2] >= 0.0  # env[3] now garbage


def test_non_finite_in_zero_weight_dimension():
    rng = np.random.default_rng(4)
    cases, lengths, env = make_library(rng, 30, 6, 3, 6, 6, garbage=0.0)
    weights = np.array([1.0, 0.0, 1.0])
    expected = retrieve(cases, lengths, env, 6, weights)
    short = int(np.flatnonzero(lengths < 6)[0])
    cases[short, lengths[short] :, 1] = np.nan  # garbage, only where the weight is 0
    assert retrieve(cases, lengths, env, 6, weights) == expected
    cases[short, 0, 1] = np.inf  # valid row: NaN/inf is an error even with weight 0
    with pytest.raises(ValueError, match=f"case {short}"):
        retrieve(cases, lengths, env, 6, weights)


def test_overflowing_valid_values_raise():
    cases = np.full((3, 2, 2), 0.5)
    cases[1, 0, 0] = 1e200  # finite, but its square is not
    with pytest.raises(ValueError, match="case 1"):
        retrieve(cases, [2, 2, 2], np.zeros((2, 2)), 2, np.ones(2))


def test_block_check_does_not_rely_on_blas_propagating_nan_times_zero():
    # A BLAS may skip the zero weight and report a finite c2 for a row with NaN in that
    # dimension (OpenBLAS happens not to); the block check must still flag the block.
    blk = np.zeros((2, 3 * 2))
    blk[1, 3] = np.nan  # case 1, row 1, dimension 1 (weight 0)
    finite_c2 = np.zeros((2, 3))
    assert not _block_finite(blk, finite_c2, np.array([1]), 2)
    assert _block_finite(np.zeros((2, 6)), finite_c2, np.array([1]), 2)
    assert not _block_finite(np.zeros((2, 6)), np.full((2, 3), np.inf), np.array([], int), 2)
