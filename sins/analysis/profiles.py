"""Learning profiles (paper 5.6): the learning curve (Fig. 7) and the case profile (Fig. 6).

Two panels when the study has more than one cell:

* ``all`` — at each experience level, the median and quartiles of the cell medians (over
  configurations), beside the full model's prediction averaged over the observed cells,
  with its confidence interval (mean) and prediction interval (one new median);
* ``cell`` — the best observed cell (lowest mean median): the median and quartiles over
  its learners, the full model's prediction for it, and its own single-factor curve
  (paper Fig. 7, right).

A single-cell study has the ``cell`` panel only. The case profile's ``all`` panel never
pools configurations whose libraries are bounded differently: it has one group per cell
(up to :data:`MAX_GROUPS` cells), else one per ``max_cases`` level.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sins.analysis.data import EXPERIENCE, Study
from sins.analysis.design import ModelSpec, Standardisation, curve_terms
from sins.analysis.notes import Notes
from sins.analysis.ols import OLSFit, fit_ols, predict

CASE_COLUMNS = ("n_cases", "mean_case_length")
#: Up to this many cells, the case profile has one group per cell.
MAX_GROUPS = 8


def best_cell(medians: pd.DataFrame) -> int:
    """The cell with the lowest mean of its medians over experience."""
    means = medians.groupby("cell")["median"].mean()
    return int(means.index.to_numpy()[int(np.argmin(means.to_numpy()))])


def cell_label(study: Study, medians: pd.DataFrame, cell: int) -> str:
    """``"cell 3: max_cases=40, max_case_size=10"`` (or ``"cell 0"`` without factors)."""
    row = medians[medians["cell"] == cell].iloc[0]
    parts = [f"{f}={_fmt(row[f])}" for f in study.factor_names]
    return f"cell {cell}" + (": " + ", ".join(parts) if parts else "")


def _fmt(v: object) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def _success(study: Study, cell: int | None) -> pd.Series | None:
    trials = study.trials
    if "reached" not in trials.columns:
        return None
    if cell is not None:
        trials = trials[trials["cell"] == cell]
    ok = trials["reached"].map(lambda v: str(v).strip().lower() in {"true", "1", "1.0", "yes"})
    return ok.astype(float).groupby(trials[EXPERIENCE]).mean()


def learning_curve(
    fit: OLSFit,
    medians: pd.DataFrame,
    study: Study,
    std: Standardisation,
    alpha: float = 0.05,
    notes: Notes | None = None,
    *,
    intervals: bool = True,
) -> pd.DataFrame:
    """``learning_curve.csv``: per panel and experience level.

    With ``intervals=False`` (a fit with too few residual degrees of freedom) the
    confidence and prediction bounds are NaN rather than degenerate.

    Columns: ``panel, cell, experience, median, q1, q3, n, success_rate, fitted, ci_low,
    ci_high, pi_low, pi_high, fitted_single, single_ci_low, single_ci_high`` (``cell`` is
    −1 for the ``all`` panel; the ``single`` columns are NaN there).
    """
    notes = notes if notes is not None else Notes()
    frames = []
    if study.n_cells > 1:
        grouped = medians.groupby(EXPERIENCE, sort=True)["median"]
        table = pd.DataFrame(
            {
                "median": grouped.median(),
                "q1": grouped.quantile(0.25),
                "q3": grouped.quantile(0.75),
                "n": grouped.size(),
            }
        ).reset_index()
        # The design-average prediction is the mean of the rows' predictions: x̄ᵀβ.
        xbar = np.stack(
            [fit.spec.matrix(rows).mean(axis=0) for _, rows in medians.groupby(EXPERIENCE)]
        )
        pred = predict(fit, xbar, alpha)
        table.insert(0, "cell", -1)
        table.insert(0, "panel", "all")
        success = _success(study, None)
        table["success_rate"] = (
            table[EXPERIENCE].map(success).to_numpy() if success is not None else np.nan
        )
        _put(table, pred.mean, pred.ci_low, pred.ci_high, pred.pi_low, pred.pi_high)
        table["fitted_single"] = np.nan
        table["single_ci_low"] = np.nan
        table["single_ci_high"] = np.nan
        frames.append(table)

    cell = best_cell(medians)
    rows = medians[medians["cell"] == cell].sort_values(EXPERIENCE)
    table = rows[[EXPERIENCE, "median", "q1", "q3", "n"]].reset_index(drop=True)
    table.insert(0, "cell", cell)
    table.insert(0, "panel", "cell")
    success = _success(study, cell)
    table["success_rate"] = (
        table[EXPERIENCE].map(success).to_numpy() if success is not None else np.nan
    )
    pred = predict(fit, fit.spec.matrix(rows), alpha)
    _put(table, pred.mean, pred.ci_low, pred.ci_high, pred.pi_low, pred.pi_high)
    spec = ModelSpec(curve_terms(study.experience), std, {EXPERIENCE: study.experience})
    if len(rows) > len(spec.columns):
        single = fit_ols(spec, rows, "median", notes, "profiles")
        sp = predict(single, single.x, alpha)
        table["fitted_single"] = sp.mean
        table["single_ci_low"] = sp.ci_low
        table["single_ci_high"] = sp.ci_high
    else:
        table["fitted_single"] = np.nan
        table["single_ci_low"] = np.nan
        table["single_ci_high"] = np.nan
    frames.append(table)
    out = pd.concat(frames, ignore_index=True)
    if not intervals:
        bounds = ["ci_low", "ci_high", "pi_low", "pi_high", "single_ci_low", "single_ci_high"]
        out[bounds] = np.nan
    return out


def _put(table: pd.DataFrame, *cols: np.ndarray) -> None:
    for name, values in zip(("fitted", "ci_low", "ci_high", "pi_low", "pi_high"), cols,
                            strict=True):
        table[name] = values


def _groups(study: Study, medians: pd.DataFrame) -> list[tuple[str, int, pd.DataFrame]]:
    trials = study.trials
    if study.n_cells <= MAX_GROUPS or "max_cases" not in study.factor_names:
        if study.n_cells > MAX_GROUPS:
            return [("all configurations", -1, trials)]
        cells = sorted(int(c) for c in trials["cell"].unique())
        return [(cell_label(study, medians, c), c, trials[trials["cell"] == c]) for c in cells]
    return [(f"max_cases={_fmt(level)}", -1, rows)
            for level, rows in trials.groupby("max_cases", sort=True)]


def case_profile(study: Study, medians: pd.DataFrame) -> pd.DataFrame | None:
    """``case_profile.csv``: library size and mean case length per panel, group and experience.

    Columns: ``panel, cell, group, experience, n``, then ``median``, ``q1``, ``q3`` of each of
    ``n_cases`` and ``mean_case_length`` over trials (``n_cases_median`` …). Panel ``all``
    (several cells) has one group per cell, or per ``max_cases`` level with more than
    :data:`MAX_GROUPS` cells, since the library size is bounded by ``max_cases``; panel
    ``cell`` is the best cell. ``None`` when trials.csv has neither column.
    """
    present = [c for c in CASE_COLUMNS if c in study.trials.columns]
    if not present:
        return None
    panels: list[tuple[str, str, int, pd.DataFrame]] = []
    if study.n_cells > 1:
        panels += [("all", group, cell_id, rows) for group, cell_id, rows in _groups(study,
                                                                                  medians)]
    cell = best_cell(medians)
    panels.append(("cell", cell_label(study, medians, cell), cell,
                   study.trials[study.trials["cell"] == cell]))
    frames = []
    for panel, group, cell_id, trials in panels:
        grouped = trials.groupby(EXPERIENCE, sort=True)
        table = pd.DataFrame({"n": grouped.size()})
        for col in present:
            values = pd.to_numeric(trials[col], errors="coerce").groupby(trials[EXPERIENCE])
            table[f"{col}_median"] = values.median()
            table[f"{col}_q1"] = values.quantile(0.25)
            table[f"{col}_q3"] = values.quantile(0.75)
        table = table.reset_index()
        table.insert(0, "group", group)
        table.insert(0, "cell", cell_id)
        table.insert(0, "panel", panel)
        frames.append(table)
    return pd.concat(frames, ignore_index=True)
