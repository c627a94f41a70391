"""The few statistics the reproduction needs beyond ``sins analyze``: comparing two
groups of trials (a ratio of medians with a bootstrap interval and a rank test), and a
trend over an ordered sequence. Seeded, so a report is the same every time it is
written from the same trials."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

BOOTSTRAP = 4000
SEED = 20_260_101


@dataclass(frozen=True)
class Comparison:
    """``b`` against ``a``: ``ratio`` = statistic(b) / statistic(a) with a percentile
    bootstrap interval, and the two-sided Mann–Whitney p-value of a difference."""

    a: float
    b: float
    ratio: float
    ci: tuple[float, float]
    p: float
    n_a: int
    n_b: int

    @property
    def log_ratio(self) -> float:
        """log(ratio): the signed effect (negative when ``b`` is lower)."""
        return float(np.log(self.ratio)) if self.ratio > 0 else float("-inf")

    @property
    def log_ci(self) -> tuple[float, float]:
        lo, hi = self.ci
        return (float(np.log(lo)) if lo > 0 else float("-inf"),
                float(np.log(hi)) if hi > 0 else float("-inf"))


def compare(a: ArrayLike, b: ArrayLike, statistic: str = "median",
            alpha: float = 0.05) -> Comparison:
    """Compare two samples (``statistic``: ``median`` or ``mean``)."""
    from scipy import stats

    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0 or not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("compare needs two non-empty samples of finite numbers")
    f = np.median if statistic == "median" else np.mean
    sa, sb = float(f(x)), float(f(y))
    rng = np.random.default_rng(SEED)
    bx = f(rng.choice(x, size=(BOOTSTRAP, x.size)), axis=1)
    by = f(rng.choice(y, size=(BOOTSTRAP, y.size)), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = by / bx
    ratios = ratios[np.isfinite(ratios)]
    if ratios.size:
        lo, hi = np.quantile(ratios, [alpha / 2, 1 - alpha / 2])
    else:
        lo = hi = float("nan")
    ratio = sb / sa if sa != 0 else float("inf")
    if np.ptp(np.concatenate([x, y])) == 0:
        p = 1.0
    else:
        p = float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return Comparison(sa, sb, ratio, (float(lo), float(hi)), p, int(x.size), int(y.size))


@dataclass(frozen=True)
class Trend:
    """Spearman's rank correlation of ``y`` with its order ``x``, and its p-value."""

    rho: float
    p: float
    n: int


def trend(x: ArrayLike, y: ArrayLike) -> Trend:
    from scipy import stats

    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    if xs.size < 3 or np.ptp(ys) == 0 or np.ptp(xs) == 0:
        return Trend(0.0, 1.0, int(xs.size))
    res = stats.spearmanr(xs, ys)
    return Trend(float(res.statistic), float(res.pvalue), int(xs.size))
