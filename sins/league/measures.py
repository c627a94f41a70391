"""The league's statistics: summaries of trial times with intervals bootstrapped over
worlds, each arm against the reference (Mann–Whitney, Holm-corrected across the table;
the Hodges–Lehmann ratio with its interval), the verdict those numbers give, and the
share of a family's headroom an arm captures. Deterministic: the same trials give the
same table every time.

Worlds are the unit of resampling: a family's judging worlds are a sample of the worlds
the generator makes, and the learners within one world share it, so an interval over
trials alone would be too narrow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sins.reproduce.stats import Comparison, compare

BOOTSTRAP = 2000
"""Bootstrap resamples of the worlds per interval."""
ALPHA = 0.05
"""The level of every test and interval (95 %)."""

Verdict = Literal["faster", "no difference", "slower"]


@dataclass(frozen=True)
class Summary:
    """Trials of one block (early or late) of one arm in one family: the median time and
    the success rate, pooled over worlds and learners, each with its 95 % interval from
    resampling the worlds."""

    median: float
    median_ci: tuple[float, float]
    success: float
    success_ci: tuple[float, float]
    trials: int
    worlds: int


def summarise(
    times: Sequence[ArrayLike], reached: Sequence[ArrayLike], seed: int = 0
) -> Summary:
    """:class:`Summary` of the trials of each world (``times[w]``, s, a failure counting
    the time limit; ``reached[w]``, booleans). The interval is the percentile bootstrap
    over worlds: :data:`BOOTSTRAP` resamples of the worlds with replacement, each
    pooling the chosen worlds' trials; one world gives a point."""
    t = [np.asarray(x, dtype=np.float64).ravel() for x in times]
    r = [np.asarray(x, dtype=bool).ravel() for x in reached]
    if not t or any(x.size == 0 for x in t) or [x.size for x in t] != [x.size for x in r]:
        raise ValueError("summarise needs, per world, as many outcomes as times (at least one)")
    pooled, hits = np.concatenate(t), np.concatenate(r)
    median, success = float(np.median(pooled)), float(np.mean(hits))
    if len(t) == 1:
        return Summary(median, (median, median), success, (success, success), pooled.size, 1)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(t), size=(BOOTSTRAP, len(t)))
    if len({x.size for x in t}) == 1:  # as many trials in every world: one array operation
        medians = np.median(np.stack(t)[picks].reshape(BOOTSTRAP, -1), axis=1)
        rates = np.mean(np.stack(r)[picks].reshape(BOOTSTRAP, -1), axis=1)
    else:
        medians = np.array([np.median(np.concatenate([t[w] for w in c])) for c in picks])
        rates = np.array([np.mean(np.concatenate([r[w] for w in c])) for c in picks])
    q = [100 * ALPHA / 2, 100 * (1 - ALPHA / 2)]
    m_lo, m_hi = (float(v) for v in np.percentile(medians, q))
    s_lo, s_hi = (float(v) for v in np.percentile(rates, q))
    return Summary(median, (m_lo, m_hi), success, (s_lo, s_hi), pooled.size, len(t))


@dataclass(frozen=True)
class Pairwise:
    """One arm's late trials against the reference's, in one family."""

    comparison: Comparison
    """``b`` (the arm) against ``a`` (the reference): the Hodges–Lehmann ratio of times
    with its 95 % interval, and the Mann–Whitney p."""
    p_holm: float
    """``p`` Holm-corrected across the league's table."""
    verdict: Verdict


def holm(p: Sequence[float]) -> NDArray[np.float64]:
    """Holm's step-down adjustment of ``p`` (statsmodels' ``multipletests``)."""
    if not len(p):
        return np.empty(0)
    from statsmodels.stats.multitest import multipletests

    return np.asarray(multipletests(np.asarray(p, dtype=np.float64), method="holm")[1])


def verdict(p_holm: float, ratio: float, alpha: float = ALPHA) -> Verdict:
    """The word the numbers give: ``faster`` (``slower``) when the Holm-corrected p is
    below ``alpha`` and the arm's times are lower (higher), else ``no difference``."""
    if not (p_holm < alpha) or not math.isfinite(ratio) or ratio == 1.0:
        return "no difference"
    return "faster" if ratio < 1.0 else "slower"


def pairwise(
    pairs: Sequence[tuple[ArrayLike, ArrayLike]], alpha: float = ALPHA
) -> list[Pairwise]:
    """Each ``(reference, arm)`` pair of samples of late trial times compared, the p-values
    Holm-corrected together (one family of tests: the league's table)."""
    comparisons = [compare(ref, arm, "median", alpha) for ref, arm in pairs]
    adjusted = holm([c.p for c in comparisons])
    return [
        Pairwise(c, float(p), verdict(float(p), c.ratio, alpha))
        for c, p in zip(comparisons, adjusted, strict=True)
    ]


def headroom_share(start: float, arm: float, best: float) -> float:
    """The share of the gap between the starting gains' time ``start`` and the best
    policy's ``best`` that an arm's time ``arm`` closes: 1 at the policy, 0 at the start,
    negative when slower than the start, above 1 when faster than the policy. NaN when
    there is no gap (the policy is no faster than the start)."""
    gap = start - best
    if not (math.isfinite(gap) and gap > 0.0 and math.isfinite(arm)):
        return float("nan")
    return (start - arm) / gap
