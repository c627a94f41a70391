"""The verdict rule: how a finding of ours is judged against the paper's.

Every row of the reproduction report is one claim of the paper, judged by one of four
rules at significance level ``alpha`` (default 0.05):

* **an effect with a sign** (a coefficient, a difference): *reversed* if ours is
  significant with the opposite sign; *not reproduced* if ours is not significant;
  *reproduced* if it is significant, of the same sign, and the paper's value lies inside
  our confidence interval; *partly* if significant and of the same sign but of another
  size. Where absolute times cannot be compared (another robot, arena and world) the
  values compared are relative: the effect as a share of the model's intercept.
* **no effect** (the paper found none): *reproduced* if ours is not significant either,
  *not reproduced* if it is.
* **a choice or a shape** (which combination is best, whether a point is a minimum):
  *reproduced* if ours is the same, *partly* if some of its parts are, else *not
  reproduced*.
* a row with no counterpart in the paper is *new*; one that only states what we computed
  from the paper's own numbers is a *fact*.

:data:`RULE` is the same text for the top of the report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import StrEnum


class Verdict(StrEnum):
    REPRODUCED = "reproduced"
    PARTLY = "partly"
    NOT_REPRODUCED = "not reproduced"
    REVERSED = "reversed"
    NEW = "new"
    FACT = "fact"


RULE = (
    "**Verdict rule** (significance level α = {alpha}). *An effect with a sign* (a "
    "coefficient, a difference): **reversed** if ours is significant with the opposite "
    "sign; **not reproduced** if ours is not significant; **reproduced** if it is "
    "significant, of the same sign, and the paper's value lies inside our {level} % "
    "interval; **partly** if significant and of the same sign but of another size. "
    "Absolute times are not comparable (another robot, arena and world), so effects in "
    "seconds are compared *relative to the model's intercept* (the share of the typical "
    "time a one-standard-deviation change buys). *No effect* (the paper found none): "
    "**reproduced** if ours is not significant either, else **not reproduced**. *A choice "
    "or a shape* (the best combination, a kind of stationary point): **reproduced** if "
    "ours is the same, **partly** if some of its parts are, else **not reproduced**. "
    "**new**: not measured in the paper; **fact**: computed from the paper's own numbers."
)


def rule_text(alpha: float) -> str:
    """:data:`RULE` for significance level ``alpha``."""
    return RULE.format(alpha=f"{alpha:g}", level=f"{100 * (1 - alpha):g}")


def _check(alpha: float, *values: float) -> None:
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"verdicts need finite numbers, got {values}")


def signed_effect(
    paper: float,
    estimate: float,
    ci: tuple[float, float],
    p: float,
    alpha: float = 0.05,
) -> Verdict:
    """Judge an effect with a sign: ours is ``estimate`` with interval ``ci`` and
    p-value ``p``; the paper's value is ``paper`` (on the same scale)."""
    _check(alpha, paper, estimate, *ci)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p must be in [0, 1], got {p}")
    if p >= alpha:
        return Verdict.NOT_REPRODUCED
    if math.copysign(1.0, estimate) != math.copysign(1.0, paper):
        return Verdict.REVERSED
    low, high = sorted(ci)
    return Verdict.REPRODUCED if low <= paper <= high else Verdict.PARTLY


def no_effect(p: float, alpha: float = 0.05) -> Verdict:
    """Judge the paper's claim that there is no effect, given our test's ``p``."""
    _check(alpha)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p must be in [0, 1], got {p}")
    return Verdict.REPRODUCED if p >= alpha else Verdict.NOT_REPRODUCED


def choice(paper: Sequence[str], ours: Sequence[str]) -> Verdict:
    """Judge a choice made of parts (``("high", "stochastic")``): all parts equal,
    some, or none."""
    if len(paper) != len(ours) or not paper:
        raise ValueError("a choice is compared part by part: give as many parts as the paper")
    same = sum(a == b for a, b in zip(paper, ours, strict=True))
    if same == len(paper):
        return Verdict.REPRODUCED
    return Verdict.PARTLY if same else Verdict.NOT_REPRODUCED


def relative(value: float, intercept: float) -> float:
    """``value`` as a share of ``intercept`` (a coefficient against the typical time)."""
    if not (math.isfinite(value) and math.isfinite(intercept)) or intercept == 0.0:
        raise ValueError(f"cannot take {value} relative to {intercept}")
    return value / intercept


def r2_interval(r2: float, n: int, k: int, alpha: float = 0.05) -> tuple[float, float]:
    """An approximate interval for R² of a model with ``k`` regressors on ``n``
    observations (Olkin & Finn's large-sample variance), clipped to [0, 1]."""
    from scipy import stats

    if not 0.0 <= r2 <= 1.0 or n <= k + 1:
        raise ValueError(f"need 0 <= R² <= 1 and n > k + 1, got R² = {r2}, n = {n}, k = {k}")
    var = 4.0 * r2 * (1.0 - r2) ** 2 * (n - k - 1) ** 2 / ((n * n - 1.0) * (n + 3.0))
    z = float(stats.norm.ppf(1.0 - alpha / 2.0))
    half = z * math.sqrt(var)
    return max(0.0, r2 - half), min(1.0, r2 + half)
