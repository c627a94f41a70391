"""Residual diagnostics (paper 5.4, Fig. 5): variance, normality, dependence across experience.

* Breusch–Pagan, studentised (Koenker) on the model's regressors — R ``lmtest::bptest``'s
  default;
* Shapiro–Wilk on the residuals — R ``shapiro.test`` (scipy implements the same AS R94);
* Durbin–Watson and lag-1 autocorrelation of the residuals ordered by experience *within
  each cell*, pooled over cells (pairs never straddle two cells). Both statistics are ratios
  of quadratic forms ``eᵀQe / eᵀe`` of the OLS residuals ``e = Mz``; under independent
  normal errors their exact mean and variance given the design are known (Durbin & Watson
  1950: with ``L = MQM`` and ``ν = n − p``, ``E = tr L / ν`` and
  ``Var = 2(ν tr L² − (tr L)²) / (ν²(ν + 2))``). Each is tested two-sided against a normal
  with those moments, so the two tests read the same evidence the same way; the
  large-sample rule ``DW ≈ 2`` ignores the within-cell end effects, which matter for
  short cells.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import sparse, stats
from statsmodels.stats.diagnostic import het_breuschpagan

from sins.analysis.notes import Notes
from sins.analysis.ols import OLSFit

DIAGNOSTIC_COLUMNS = ["test", "statistic", "df", "p", "verdict"]


def lag1_within(
    resid: np.ndarray, groups: np.ndarray, order: np.ndarray
) -> tuple[float, float, int]:
    """Pooled within-group Durbin–Watson and lag-1 autocorrelation of ``resid``.

    Residuals are sorted by ``order`` inside each group of ``groups``. Returns
    ``(dw, r1, pairs)`` with ``dw = Σ(e_t − e_{t−1})² / Σe²`` and ``r1 = Σe_t e_{t−1} / Σe²``,
    sums over consecutive pairs within groups.
    """
    frame = pd.DataFrame({"g": groups, "o": order, "e": resid}).sort_values(["g", "o"])
    e = frame["e"].to_numpy()
    g = frame["g"].to_numpy()
    same = g[1:] == g[:-1]
    diff = (e[1:] - e[:-1])[same]
    prod = (e[1:] * e[:-1])[same]
    denom = float(e @ e)
    if denom == 0 or not same.any():
        return float("nan"), float("nan"), 0
    return float(diff @ diff / denom), float(prod.sum() / denom), int(same.sum())


def _pairs(groups: np.ndarray, order: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)`` of consecutive rows (by ``order``) within each group."""
    frame = pd.DataFrame({"g": groups, "o": order})
    idx = frame.sort_values(["g", "o"], kind="stable").index.to_numpy()
    g = np.asarray(groups)[idx]
    same = g[1:] == g[:-1]
    return idx[:-1][same], idx[1:][same]


def _quadratic(n: int, i: np.ndarray, j: np.ndarray, kind: str) -> sparse.csr_matrix:
    """``Q`` with ``eᵀQe`` = ``Σ(e_j − e_i)²`` (``dw``) or ``Σ e_i e_j`` (``r1``) over pairs."""
    if kind == "dw":
        rows = np.concatenate([i, j, i, j])
        cols = np.concatenate([i, j, j, i])
        vals = np.concatenate([np.ones(i.size * 2), -np.ones(i.size * 2)])
    else:
        rows = np.concatenate([i, j])
        cols = np.concatenate([j, i])
        vals = np.full(i.size * 2, 0.5)
    return sparse.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()


def ratio_moments(x: np.ndarray, q: sparse.spmatrix) -> tuple[float, float]:
    """Exact mean and sd of ``eᵀQe / eᵀe`` for OLS residuals ``e`` of ``x`` under iid errors.

    ``x`` is the ``(n, p)`` design (full column rank), ``q`` a symmetric ``(n, n)`` matrix.
    Uses ``tr(MQ)`` and ``tr(MQMQ)`` with ``M = I − QxQxᵀ`` (thin QR of ``x``), never
    forming an ``n × n`` dense matrix.
    """
    n, p = x.shape
    nu = n - p
    qx, _ = np.linalg.qr(x)
    w = np.asarray(q @ qx)
    g = qx.T @ w
    tr_l = float(q.diagonal().sum()) - float(np.trace(g))
    tr_l2 = (float(q.multiply(q).sum()) - 2.0 * float(np.sum(w * w))
             + float(np.sum(g * g.T)))
    mean = tr_l / nu
    var = 2.0 * (nu * tr_l2 - tr_l**2) / (nu**2 * (nu + 2.0))
    return mean, float(np.sqrt(max(var, 0.0)))


def lag1_tests(
    fit: OLSFit, cells: np.ndarray, experience: np.ndarray, alpha: float = 0.05
) -> list[dict[str, object]]:
    """Durbin–Watson and lag-1 autocorrelation rows, each with an exact-moment p-value.

    The verdict of both reads the same direction: a DW below its null mean (or ``r₁`` above
    its null mean) is positive correlation. Empty when no two residuals share a cell.
    """
    i, j = _pairs(cells, experience)
    e = fit.resid
    denom = float(e @ e)
    if i.size == 0 or denom == 0.0 or fit.df_resid < 1:
        return []
    rows: list[dict[str, object]] = []
    for test, kind, positive in (("durbin_watson", "dw", -1.0), ("lag1_autocorrelation",
                                                                  "r1", 1.0)):
        q = _quadratic(e.size, i, j, kind)
        stat = float(e @ (q @ e)) / denom
        mean, sd = ratio_moments(fit.x, q)
        p = float(2 * stats.norm.sf(abs(stat - mean) / sd)) if sd > 0 else float("nan")
        if np.isfinite(p) and p < alpha:
            sign = "positive" if positive * (stat - mean) > 0 else "negative"
            verdict = f"{sign} lag-1 correlation across experience within cells"
        else:
            verdict = "no evidence of lag-1 correlation across experience"
        rows.append({"test": test, "statistic": stat, "df": int(i.size), "p": p,
                     "verdict": f"{verdict} (expected {mean:.3f} under independence)"})
    return rows


def run_diagnostics(
    fit: OLSFit,
    cells: np.ndarray,
    experience: np.ndarray,
    alpha: float = 0.05,
    notes: Notes | None = None,
) -> pd.DataFrame:
    """Breusch–Pagan, Shapiro–Wilk, Durbin–Watson and lag-1 tests on ``fit``'s residuals.

    Returns ``test, statistic, df, p, verdict`` rows; ``verdict`` is a plain-words reading
    at level ``alpha``. ``df`` of the two lag-1 tests is the number of within-cell pairs.
    """
    notes = notes if notes is not None else Notes()
    e = fit.resid
    rows: list[dict[str, object]] = []
    with notes.capture("diagnostics"):
        if fit.p > 1:
            lm, lm_p, _, _ = het_breuschpagan(e, fit.x, robust=True)
            rows.append(
                {
                    "test": "breusch_pagan",
                    "statistic": float(lm),
                    "df": fit.p - 1,
                    "p": float(lm_p),
                    "verdict": "non-constant variance"
                    if lm_p < alpha
                    else "no evidence against constant variance",
                }
            )
        if 3 <= e.size <= 5000:
            w, w_p = stats.shapiro(e)
            rows.append(
                {
                    "test": "shapiro_wilk",
                    "statistic": float(w),
                    "df": float("nan"),
                    "p": float(w_p),
                    "verdict": "residuals not normal"
                    if w_p < alpha
                    else "no evidence against normality",
                }
            )
    rows.extend(lag1_tests(fit, cells, experience, alpha))
    return pd.DataFrame(rows, columns=DIAGNOSTIC_COLUMNS)


def residual_summary(fit: OLSFit) -> dict[str, float]:
    """Mean, sd, largest |studentised residual| and largest Cook's distance of ``fit``."""
    x = fit.x
    xtx_inv = np.linalg.pinv(x.T @ x)
    h = np.einsum("ij,jk,ik->i", x, xtx_inv, x)
    s2 = fit.rss / fit.df_resid
    with np.errstate(divide="ignore", invalid="ignore"):
        student = fit.resid / np.sqrt(s2 * (1 - h))
        cook = student**2 * h / ((1 - h) * fit.p)
    return {
        "mean": float(fit.resid.mean()),
        "sd": float(fit.resid.std(ddof=1)),
        "max_abs_studentised": float(np.nanmax(np.abs(student))),
        "max_cooks_distance": float(np.nanmax(cook)),
        "n_abs_studentised_over_3": int(np.sum(np.abs(student) > 3)),
    }
