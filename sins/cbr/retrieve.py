"""Exhaustive case retrieval (paper 4.2): ``retrieve`` and the ``similarity_matrix`` kernel.

Shapes and index conventions
----------------------------
* ``cases``: float array ``(N, L, D)``. Case ``n`` holds ``lengths[n]`` associations in
  *forward* time: ``cases[n, 0]`` is its oldest association ``C(0)``, ``cases[n, l_C]`` its
  newest, with ``l_C = lengths[n] - 1``. Rows ``cases[n, lengths[n]:]`` are garbage (any
  value, NaN and inf included) and never influence a result.
* ``lengths``: int array ``(N,)``, each in ``1..L``.
* ``env``: float array ``(H, D)`` in *backward* time: ``env[0]`` is the newest association
  ``E(0)``, ``env[i]`` the one ``i`` control intervals back; ``env_length`` rows (``1..H``)
  are valid and ``l_E = env_length - 1``. Rows beyond are garbage.
* ``weights``: ``(D,)``, finite and non-negative (the paper uses 1.0 for every value).

The similarity of case ``C`` at position ``p`` (``0 <= p <= l_C``; ``C(p)`` is aligned with
``E(0)``) is, literally as printed in the paper (lower is better, 0 is a perfect match)::

    SM(p) = sum_d w_d * sum_{i=0}^{min(p, l_E)} (E[i, d] - C[p - i, d])**2 / (p + 1)

The divisor stays ``p + 1`` even when ``l_E < p`` and fewer than ``p + 1`` terms are summed.

How ``retrieve`` computes it
----------------------------
One compiled loop (numba) evaluates the formula literally at every case ``n`` and position
``p <= l_C``, always in the same order: for each lag ``i = 0, 1, ..., min(p, l_E)`` the term
``t_i = sum_d w_d * (E[i, d] - C[p - i, d])**2`` (``d`` ascending, ``w_d`` times the
square), then ``t_0 + t_1 + ...`` in increasing ``i``, then one division by ``p + 1``. It
uses only IEEE additions, subtractions, multiplications and that division, with no fused
multiply-add and no reassociation (no ``fastmath``), so ``sm_best`` is the same bits on
every CPU and equals a plain-Python loop doing the same operations. The scan keeps the first
strict minimum: ties go to the lowest ``n``, then the lowest ``p``. Every ``t_i >= 0``, so
the partial sums never decrease: a position is abandoned as soon as its partial sum exceeds
the best so far times ``p + 1`` (both rounded: see ``_scan`` for why that is exact), as it
could then only tie (and lose the tie) or lose. That early exit changes the work, never the
answer; it saves little where many positions score within round-off of the best (a library
of identical cases) or where the scores keep falling in scan order.

Errors: NaN/inf in a valid ``env`` row or bad ``lengths``/``weights`` raise ``ValueError``,
as does a valid case row that is not finite: the lag-0 term pairs ``E(0)`` with every valid
case row, over every ``d`` (``0 * inf`` is NaN, so zero weights are no hiding place), and a
term that is not finite names its case (which also catches finite values whose squared
difference with ``E(0)`` overflows). ``SM(0)`` is that term alone, so ``sm_best`` is always
finite; a position whose later terms overflow scores inf (or NaN, which never wins).

How ``similarity_matrix`` computes it
-------------------------------------
The whole ``(N, L)`` matrix, for analysis and tests, by BLAS. Expanding the square,
``(p + 1) * SM = A[p] + B[n, p] - 2 X[n, p]`` with

* ``A[p] = sum_{i <= min(p, l_E)} sum_d w_d E[i, d]**2`` (one row per call),
* ``B[n, p] = sum_{i <= min(p, l_E)} c2[n, p - i]`` with ``c2[n, q] = sum_d w_d C[n, q, d]**2``
  (a banded ``(L, L)`` matrix product on ``c2``),
* ``X[n, p] = sum_{q, d} C[n, q, d] * T[q*D + d, p]`` where ``T[q*D + d, p] = w_d E[p - q, d]``
  for ``0 <= p - q <= min(l_E, L - 1)`` and 0 otherwise: one BLAS matrix product of the
  library viewed as ``(N, L*D)`` with a block-Toeplitz ``(L*D, L)`` matrix built from ``env``.

The ``1/(p+1)`` and the ``-2`` are folded into those small matrices. ``T`` is lower
triangular in ``(q, p)``; the product is split into position chunks so that the all-zero
upper part is not multiplied. Cases are processed in blocks so every temporary is at most
``block_size * L * D`` floats (never ``N * L * H``). Tiny negative round-off is clipped to 0.

A garbage row ``q > l_C`` only ever meets positions ``p >= q > l_C``, which are masked to
``+inf``; finite garbage times the zeros of ``T`` and ``band`` adds exactly 0 elsewhere. A
non-finite garbage value times a zero is NaN, though, and would leak into valid positions,
so a block whose ``c2`` (or a zero-weight column) is not finite is recomputed from a copy
with its garbage rows zeroed: NaN/inf padding is correct but slower than zero (or any
finite) padding. NaN/inf in *valid* rows raise ``ValueError``.

Its values are each within ``kappa * (A + B) / (p + 1)`` of the literal formula,
``kappa = 4 eps (L*D + K + D + 8)`` (about ``2e-13`` times the largest
``w . E(i)**2 + w . C(q)**2`` for ``L = 20, D = 8``), and their rounding depends on the
BLAS and the CPU: ``retrieve`` does not use them.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Final, NamedTuple, TypeVar, cast

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

__all__ = ["DEFAULT_BLOCK_CASES", "retrieve", "similarity_matrix"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
_S = TypeVar("_S", bound=np.generic)

DEFAULT_BLOCK_CASES: Final = 256
"""Cases per block: a block of ``L=20, D=8`` cases (~330 kB) and its square stay in L2."""

_POSITION_CHUNK: Final = 10
"""Positions per matrix-product chunk; smaller skips more zeros of ``T`` but costs calls."""

# Status codes of the compiled checks and scan (0: fine), turned into messages by _message.
_OK: Final = 0
_BAD_LENGTH: Final = 1
_BAD_ENV: Final = 2
_BAD_WEIGHT: Final = 3
_BAD_CASE: Final = 4


def _shapes(
    cases: ArrayLike,
    lengths: ArrayLike,
    env: ArrayLike,
    env_length: int,
    weights: ArrayLike,
) -> tuple[NDArray[np.floating], IntArray, FloatArray, FloatArray]:
    """Check shapes and dtypes (not values); return ``(cases, lengths, E, w)``.

    ``E`` is ``env[:K]`` with ``K = min(env_length, L)``: older environment rows can never
    be paired (``i <= p <= L - 1``). ``lengths``, ``E`` and ``w`` come back in the compiled
    kernels' one layout (see ``_kernel_layout``); ``cases`` as any floating array.
    """
    c = np.asarray(cases)
    if c.ndim != 3:
        raise ValueError(f"cases must have shape (N, L, D), got {c.shape}")
    if c.dtype.kind != "f":
        c = c.astype(np.float64)
    n_cases, max_len, n_dims = c.shape
    if n_cases == 0:
        raise ValueError("cannot retrieve from an empty case library (N == 0)")
    if max_len == 0 or n_dims == 0:
        raise ValueError(f"cases must have L >= 1 and D >= 1, got {c.shape}")

    lens = np.asarray(lengths)
    if lens.shape != (n_cases,):
        raise ValueError(f"lengths must have shape ({n_cases},), got {lens.shape}")
    if lens.dtype.kind not in "iu":
        raise ValueError(f"lengths must be integers, got dtype {lens.dtype}")

    e = np.asarray(env, dtype=np.float64)
    if e.ndim != 2 or e.shape[1] != n_dims:
        raise ValueError(f"env must have shape (H, {n_dims}), got {e.shape}")
    h = int(env_length)
    if h != env_length or not 1 <= h <= e.shape[0]:
        raise ValueError(f"env_length must be an integer in 1..{e.shape[0]}, got {env_length}")

    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n_dims,):
        raise ValueError(f"weights must have shape ({n_dims},), got {w.shape}")
    return (
        c,
        _kernel_layout(lens, np.intp),
        _kernel_layout(e[: min(h, max_len)], np.float64),
        _kernel_layout(w, np.float64),
    )


def _kernel_layout(a: NDArray[Any], dtype: type[_S]) -> NDArray[_S]:
    """``a`` as ``dtype``, C-contiguous, aligned and writeable: copied only if it is not.

    numba compiles one machine-code version per argument type, and layout, alignment and
    read-only-ness are part of the type: one layout means one compilation per process.
    """
    f = a.flags
    if a.dtype == dtype and f.c_contiguous and f.aligned and f.writeable:
        return cast("NDArray[_S]", a)
    return np.array(a, dtype=dtype, order="C")


@njit(cache=True)
def _check_values(
    lengths: IntArray, max_len: int, env_used: FloatArray, w: FloatArray
) -> tuple[int, int]:
    """``(status, index)``: the first length outside ``1..max_len`` (a huge unsigned length
    arrives wrapped to a negative ``intp``), then the first non-finite ``env_used`` row,
    then the first weight not finite and ``>= 0``; ``(_OK, -1)`` if none."""
    for n in range(lengths.shape[0]):
        if lengths[n] < 1 or lengths[n] > max_len:
            return _BAD_LENGTH, n
    for i in range(env_used.shape[0]):
        for d in range(env_used.shape[1]):
            if not abs(env_used[i, d]) < math.inf:  # written so that NaN fails too
                return _BAD_ENV, i
    for d in range(w.shape[0]):
        if not (w[d] >= 0.0 and w[d] < math.inf):
            return _BAD_WEIGHT, d
    return _OK, -1


def _message(status: int, index: int, max_len: int) -> str:
    """The ``ValueError`` text for a status of ``_check_values`` or ``_scan``."""
    if status == _BAD_LENGTH:
        return f"every length must lie in 1..{max_len} (lengths[{index}] does not)"
    if status == _BAD_ENV:
        return f"env has non-finite values in its valid rows (row {index})"
    if status == _BAD_WEIGHT:
        return f"weights must be finite and non-negative (weights[{index}] is not)"
    return (
        "non-finite or overflowing values in the valid rows of case "
        f"{index}: every C[n, :lengths[n]] must be finite"
    )


def _validate(
    cases: ArrayLike,
    lengths: ArrayLike,
    env: ArrayLike,
    env_length: int,
    weights: ArrayLike,
) -> tuple[NDArray[np.floating], IntArray, FloatArray, FloatArray]:
    """``_shapes`` and the value checks of lengths, env and weights (``ValueError``);
    case values are checked by the kernel that reads them."""
    c, lens, env_used, w = _shapes(cases, lengths, env, env_length, weights)
    status, index = _check_values(lens, c.shape[1], env_used, w)
    if status != _OK:
        raise ValueError(_message(status, index, c.shape[1]))
    return c, lens, env_used, w


class _Operators:
    """The small env-dependent matrices of one call (all already divided by ``p + 1``).

    ``x_chunks``: ``(p0, p1, r0, T_chunk)`` with ``T_chunk`` of shape
    ``((p1 - r0) * D, p1 - p0)``; positions ``p0..p1-1`` only see case rows ``r0..p1-1``.
    ``band``: ``(L, L)``, ``band[q, p] = 1/(p+1)`` for ``0 <= p - q <= K - 1``.
    ``a_masked``: ``(L + 1, L)``; row ``l`` is ``A[p] / (p + 1)`` for ``p < l`` and ``+inf``
    beyond, so adding row ``lengths[n]`` both completes ``SM`` and masks invalid positions.
    ``a_max``: ``max_p A[p] / (p + 1)``.
    """

    def __init__(self, env_used: FloatArray, w: FloatArray, max_len: int) -> None:
        k, n_dims = env_used.shape
        s = _structure(max_len, k)
        w_env = env_used * w
        e2 = np.einsum("id,id->i", env_used, w_env)

        t = np.zeros((max_len, max_len, n_dims))  # [q, p, d]
        t[s.in_band] = w_env[s.lag_in_band]
        t *= s.scale
        t_flat = t.transpose(0, 2, 1).reshape(max_len * n_dims, max_len)

        self.x_chunks: list[tuple[int, int, int, FloatArray]] = [
            (p0, p1, r0, np.ascontiguousarray(t_flat[r0 * n_dims : p1 * n_dims, p0:p1]))
            for p0, p1, r0 in s.chunks
        ]
        self.band: FloatArray = s.band
        a = np.cumsum(e2)[s.a_index] * s.inv
        self.a_masked: FloatArray = np.where(s.valid_rows, a, np.inf)
        self.a_max = float(a.max())


class _Structure(NamedTuple):
    """The env-independent parts of ``_Operators`` for one ``(L, K)`` (read-only)."""

    inv: FloatArray
    in_band: NDArray[np.bool_]
    lag_in_band: IntArray
    scale: FloatArray
    chunks: tuple[tuple[int, int, int], ...]
    band: FloatArray
    a_index: IntArray
    valid_rows: NDArray[np.bool_]


@functools.lru_cache(maxsize=64)
def _structure(max_len: int, k: int) -> _Structure:
    """Computed once per ``(L, K)``: an agent calls ``retrieve`` every control interval
    with the same shapes, and these index arrays dominate a small library's cost."""
    pos = np.arange(max_len)
    inv = np.asarray(1.0 / (pos + 1.0), dtype=np.float64)
    lag = pos[None, :] - pos[:, None]  # lag[q, p] = p - q = i
    in_band = (lag >= 0) & (lag < k)
    chunks = tuple(
        (p0, min(max_len, p0 + _POSITION_CHUNK), max(0, p0 - k + 1))
        for p0 in range(0, max_len, _POSITION_CHUNK)
    )
    out = _Structure(
        inv=inv,
        in_band=in_band,
        lag_in_band=lag[in_band],
        scale=np.asarray(-2.0 * inv[None, :, None], dtype=np.float64),
        chunks=chunks,
        band=in_band * inv[None, :],
        a_index=np.minimum(pos, k - 1),
        valid_rows=pos[None, :] < np.arange(max_len + 1)[:, None],
    )
    for value in out:
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return out


def _kernel(
    cases: NDArray[np.floating],
    lengths: IntArray,
    w: FloatArray,
    ops: _Operators,
    block_size: int,
) -> FloatArray:
    """``SM`` ``(N, L)``, clipped at 0, ``+inf`` at invalid positions.

    Processes ``block_size`` cases at a time. A block with non-finite values is recomputed
    from a copy with its garbage rows zeroed; if its valid rows are non-finite (or their
    squares overflow) this raises ``ValueError``.
    """
    n_cases, max_len, n_dims = cases.shape
    width = max_len * n_dims
    # A BLAS may skip multiplications by a zero weight, so c2 alone need not reveal NaN/inf
    # in a zero-weight dimension: those columns are checked separately.
    zero_dims = np.flatnonzero(w == 0.0)
    sm = np.empty((n_cases, max_len))
    nb_max = min(block_size, n_cases)
    sq_buf = np.empty((nb_max, width))
    c2_buf = np.empty((nb_max, max_len))
    tmp_buf = np.empty((nb_max, max_len))
    # NaN/overflow from garbage rows is expected and handled: keep numpy quiet about it.
    with np.errstate(invalid="ignore", over="ignore"):
        for start in range(0, n_cases, block_size):
            stop = min(n_cases, start + block_size)
            nb = stop - start
            blk = np.ascontiguousarray(cases[start:stop], dtype=np.float64).reshape(nb, width)
            sq = np.multiply(blk, blk, out=sq_buf[:nb])
            c2 = c2_buf[:nb]
            np.matmul(sq.reshape(nb * max_len, n_dims), w, out=c2.reshape(nb * max_len))
            if not _block_finite(blk, c2, zero_dims, n_dims):
                valid = np.arange(max_len) < lengths[start:stop, None]
                rows = blk.reshape(nb, max_len, n_dims)
                blk = np.where(valid[:, :, None], rows, 0.0).reshape(nb, width)
                c2[~valid] = 0.0  # c2 is per row: the valid rows' values stand
                if not _block_finite(blk, c2, zero_dims, n_dims):
                    ok = np.isfinite(blk).all(axis=1) & np.isfinite(c2).all(axis=1)
                    bad = start + int(np.flatnonzero(~ok)[0])
                    raise ValueError(
                        "non-finite or overflowing values in the valid rows of case "
                        f"{bad}: every C[n, :lengths[n]] must be finite"
                    )
            out = sm[start:stop]
            for p0, p1, r0, chunk in ops.x_chunks:
                np.matmul(blk[:, r0 * n_dims : p1 * n_dims], chunk, out=out[:, p0:p1])
            tmp = tmp_buf[:nb]
            out += np.matmul(c2, ops.band, out=tmp)
            # mode="clip" skips numpy's buffered bounds check; lengths are validated already.
            out += np.take(ops.a_masked, lengths[start:stop], axis=0, out=tmp, mode="clip")
            np.maximum(out, 0.0, out=out)
    return sm


def _block_finite(blk: FloatArray, c2: FloatArray, zero_dims: IntArray, n_dims: int) -> bool:
    """Whether a block ``(nb, L*D)`` and its ``c2`` ``(nb, L)`` are free of NaN/inf.

    ``sum(c2)`` is NaN/inf iff some weighted square is (or the sum overflows, which then
    takes the careful path harmlessly): one cheap reduction per block in the common case.
    """
    if not np.isfinite(c2.sum()):
        return False
    if zero_dims.size:
        rows = blk.reshape(blk.shape[0], -1, n_dims)
        return bool(np.isfinite(rows[:, :, zero_dims]).all())
    return True


def _similarities(
    cases: NDArray[np.floating],
    lengths: IntArray,
    w: FloatArray,
    ops: _Operators,
    block_size: int,
) -> tuple[FloatArray, int]:
    """Checked ``SM`` matrix and the flat index of its (first) minimum."""
    if block_size < 1:
        raise ValueError(f"block_size must be >= 1, got {block_size}")
    sm = _kernel(cases, lengths, w, ops, block_size)
    flat = sm.reshape(-1)
    k = int(np.argmin(flat))  # argmin stops at the first NaN, so any NaN is seen here
    if np.isnan(flat[k]):  # only products of finite but enormous values get here
        raise ValueError(
            f"non-finite similarity for case {k // cases.shape[1]}: values overflow float64"
        )
    return sm, k


def similarity_matrix(
    cases: ArrayLike,
    lengths: ArrayLike,
    env: ArrayLike,
    env_length: int,
    weights: ArrayLike,
    *,
    block_size: int = DEFAULT_BLOCK_CASES,
) -> FloatArray:
    """``SM`` of every case at every position, shape ``(N, L)``, ``+inf`` where ``p > l_C``.

    Arguments are as in the module docstring. Values are the fast kernel's (see there for
    accuracy), non-negative. ``block_size`` (cases per block) trades call overhead for
    temporary memory; results do not depend on it beyond round-off.

    Raises ``ValueError`` on bad shapes/ranges, ``N == 0`` or NaN/inf in valid data.
    """
    c, lens, env_used, w = _validate(cases, lengths, env, env_length, weights)
    ops = _Operators(env_used, w, c.shape[1])
    sm, _ = _similarities(c, lens, w, ops, block_size)
    return sm


# The scan is compiled without fastmath (which would let LLVM fuse a*b + c into one FMA and
# reorder sums: CPU-dependent bits) and without parallel=True (each machine runs two worker
# processes, one core each, and a thread pool per learner would only contend). cache=True
# keeps the compiled code on disk next to this file; nothing is compiled at import time,
# and _kernel_layout keeps the argument types to one signature, so a process compiles (or
# loads) the scan once, at its first retrieval.


# inline="always": as a called function the scan runs ~2-3x slower (numba's call wrapper).
@njit(cache=True, inline="always")
def _lag_term(
    cases: FloatArray, n: int, q: int, env_used: FloatArray, i: int, w: FloatArray
) -> float:
    """``sum_d w_d * (E[i, d] - C[n, q, d])**2``, ``d`` ascending."""
    t = 0.0
    for d in range(w.shape[0]):
        diff = env_used[i, d] - cases[n, q, d]
        t += w[d] * (diff * diff)
    return t


@njit(cache=True)
def _scan(
    cases: FloatArray, lengths: IntArray, env_used: FloatArray, w: FloatArray
) -> tuple[int, int, int, float]:
    """``(status, n_best, p_best, sm_best)`` over every case and position (module docstring).

    ``status`` is ``_OK`` or the first failed check: ``_check_values``'s (``n_best`` then
    holds its index) or ``_BAD_CASE`` (``n_best``: the case whose lag-0 term at ``p_best``
    is not finite). ``sm_best`` is finite: ``SM(0)`` of every case is its finite lag-0 term.
    """
    max_len = cases.shape[1]
    status, index = _check_values(lengths, max_len, env_used, w)
    if status != _OK:
        return status, index, -1, math.nan
    k = env_used.shape[0]
    best = math.inf
    best_n = -1
    best_p = -1
    for n in range(cases.shape[0]):
        for p in range(lengths[n]):
            acc = _lag_term(cases, n, p, env_used, 0, w)
            if not acc < math.inf:  # NaN fails too
                return _BAD_CASE, n, p, acc
            divisor = p + 1.0
            # acc > bar = fl(best * divisor) means acc > best * divisor exactly (the double
            # after a rounded value lies beyond the exact one), so acc / divisor > best and,
            # rounding being monotone, fl(acc / divisor) >= best; later terms only add. The
            # position can then at best tie, and ties keep the earlier one: abandon it.
            bar = best * divisor
            abandoned = False
            for i in range(1, min(p, k - 1) + 1):
                if acc > bar:
                    abandoned = True
                    break
                acc += _lag_term(cases, n, p - i, env_used, i, w)
            if not abandoned:
                sm = acc / divisor
                if sm < best:
                    best = sm
                    best_n = n
                    best_p = p
    return _OK, best_n, best_p, best


def retrieve(
    cases: ArrayLike,
    lengths: ArrayLike,
    env: ArrayLike,
    env_length: int,
    weights: ArrayLike,
) -> tuple[int, int, float]:
    """Best-matching case and position: ``(n_best, p_best, sm_best)``.

    Exhaustive over every case ``n`` and every position ``0 <= p <= l_C``; lowest ``SM``
    wins, ties go to the lowest ``n`` and then the lowest ``p``. ``sm_best`` is the literal
    formula's value at ``(n_best, p_best)``, evaluated in the fixed order of the module
    docstring, so the same bits on any CPU (dimensionless, in the squared units of the
    normalised associations). Arguments are as in the module docstring; ``cases`` that are
    not C-contiguous float64 (a slice ``cases[:n]`` of one is) are copied first.

    Raises ``ValueError`` on bad shapes/ranges, ``N == 0``, NaN/inf in valid data or values
    whose squares overflow (module docstring).
    """
    c, lens, env_used, w = _shapes(cases, lengths, env, env_length, weights)
    c64 = _kernel_layout(c, np.float64)
    status, n, p, sm = _scan(c64, lens, env_used, w)
    if status != _OK:
        raise ValueError(_message(status, n, c.shape[1]))
    return int(n), int(p), float(sm)
