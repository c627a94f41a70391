"""``analyze()``: trials.csv in, a report directory out.

Which analyses run depends on which factors vary:

* only experience (a plain ``sins run``): the single-factor curve is the model; best
  subsets, the response surface and the categorical study are skipped;
* a static (fixed-gain) run: experience is only the trial number, so the model is a level
  plus a linear drift check, and the learning curve and case profile are skipped;
* numeric design factors (``max_cases``, ``max_case_size``, …): the full paper study-1
  analysis, with the response surface (and a contour plot when there are two or more);
* categorical design factors (``representation``, ``adaptation``, …): the categorical
  study of paper 5.7.

The report says which analyses were skipped and why. A design that leaves fewer than
``options.min_residual_df`` residual degrees of freedom is fitted (nearly) exactly: the
report warns, and skips the diagnostics and interval bands that would be degenerate.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from rich.console import Console

from sins.analysis import categorical as cat
from sins.analysis.data import (
    EXPERIENCE,
    TRIALS_FILE,
    Study,
    cell_medians,
    censored_share,
    describe_study,
    load_trials,
    lowest_median,
)
from sins.analysis.dependence import dependence_table
from sins.analysis.design import (
    ModelSpec,
    curve_terms,
    main_term,
    second_order_terms,
    standardise,
)
from sins.analysis.diagnostics import residual_summary, run_diagnostics
from sins.analysis.natural import natural_coefficients
from sins.analysis.notes import Notes
from sins.analysis.ols import coefficient_table, fit_ols, regression_anova, term_anova
from sins.analysis.options import AnalysisOptions
from sins.analysis.profiles import best_cell, case_profile, cell_label, learning_curve
from sins.analysis.report import write_report
from sins.analysis.result import Outcome
from sins.analysis.single import compare_all, single_factor_fits
from sins.analysis.subsets import all_subsets, best_subsets
from sins.analysis.surface import SurfacePoint, solve_point, stationary_law, surface_table
from sins.analysis.terminal import show_headline
from sins.errors import InputError

log = logging.getLogger(__name__)

REPORT_DIR = "report"
MAX_CONTEXTS = 8


@dataclass(frozen=True)
class AnalysisResult:
    """What :func:`analyze` wrote and the key tables.

    ``tables`` maps CSV stems (``coefficients``, ``anova_regression``, …) to the tables
    written; ``files`` lists every file written (report.md and report.json included).
    """

    out_dir: Path
    report: Path
    sidecar: Path
    files: tuple[Path, ...]
    tables: dict[str, pd.DataFrame]
    ran: tuple[str, ...]
    skipped: dict[str, str]
    notes: tuple[str, ...]


def analyze(
    results_dir: Path,
    out_dir: Path | None = None,
    *,
    console: Console | None = None,
    options: AnalysisOptions | None = None,
) -> AnalysisResult:
    """Analyse ``results_dir/trials.csv`` and write the report to ``out_dir``.

    ``out_dir`` defaults to ``results_dir/report/``. The headline tables go to ``console``
    when one is given; otherwise nothing is printed. Raises :class:`sins.errors.InputError`
    for input that cannot be analysed, with one line saying what to fix.
    """
    options = options or AnalysisOptions()
    results_dir = Path(results_dir)
    out = Path(out_dir) if out_dir is not None else results_dir / REPORT_DIR
    notes = Notes()
    frame = load_trials(results_dir)
    study = describe_study(frame, results_dir / TRIALS_FILE, options, notes)
    with notes.capture("analysis"):  # any warning not caught by a step becomes a note
        outcome = run_analysis(study, options, notes)
    written = write_report(outcome, out)
    if console is not None:
        show_headline(outcome, console, written.report)
    return AnalysisResult(
        out_dir=out,
        report=written.report,
        sidecar=written.sidecar,
        files=tuple(written.files),
        tables=dict(outcome.tables),
        ran=tuple(outcome.ran),
        skipped=dict(outcome.skipped),
        notes=tuple(outcome.notes.lines()),
    )


def _constant_response(study: Study, medians: pd.DataFrame) -> InputError:
    value = float(medians["median"].iloc[0])
    unit = f" {study.unit}" if study.unit else ""
    why = ""
    if "reached" in study.trials.columns:
        limited = float(study.trials["reached"].astype(str).str.lower().eq("false").mean())
        why = f"; {100 * limited:.0f} % of trials did not reach the goal"
    hint = ("raise the time limit or use a solvable world" if study.response == "time"
            else "choose another response")
    return InputError(
        f"{study.source}: the response '{study.response}' is constant (all {len(medians)} "
        f"medians = {value:g}{unit}{why}): there is nothing to model — {hint}"
    )


def run_analysis(study: Study, options: AnalysisOptions, notes: Notes | None = None) -> Outcome:
    """Compute every applicable analysis of ``study`` (no files written)."""
    notes = notes if notes is not None else Notes()
    medians = cell_medians(study)
    if float(medians["median"].max() - medians["median"].min()) == 0.0:
        raise _constant_response(study, medians)
    std = standardise(medians, study.all_factors)
    factors = {f.name: f for f in study.all_factors}
    if study.factors:
        spec = ModelSpec(second_order_terms(study.all_factors), std, factors)
        kind = "second-order"
    elif study.static:
        # Fixed gains: the trials are replicates; the slope only checks for drift.
        spec = ModelSpec((main_term(study.experience),), std, factors)
        kind = "static"
    else:
        spec = ModelSpec(curve_terms(study.experience), std, factors)
        kind = "single-factor"
    fit = fit_ols(spec, medians, "median", notes, "model")
    outcome = Outcome(study, options, medians, std, fit, kind, notes=notes)
    alpha = options.alpha
    outcome.tables["medians"] = medians
    outcome.tables["standardisation"] = std.table()
    outcome.tables["coefficients"] = coefficient_table(fit, alpha)
    outcome.tables["coefficients_natural"] = natural_coefficients(fit, alpha, study.unit)
    outcome.tables["anova_regression"] = regression_anova(fit)
    outcome.tables["anova_terms"] = term_anova(fit)
    outcome.ran.append("model")
    failed, at_limit = censored_share(study)
    outcome.info.update(
        {
            "n": fit.n,
            "p": fit.p,
            "r2": fit.r2,
            "r2_adj": fit.r2_adj,
            "sigma": fit.sigma,
            "model_kind": kind,
            "n_trials": len(study.trials),
            "n_cells": study.n_cells,
            "n_learners": study.n_learners,
            "failed_share": failed,
            "medians_at_failure": at_limit,
            "response": study.response,
            "static": study.static,
            "residual_df": fit.df_resid,
            "too_small": fit.df_resid < options.min_residual_df,
            "curvature_not_estimable": [
                f.name for f in study.factors if f.numeric and len(f.levels) < 3
            ],
        }
    )
    if outcome.info["too_small"]:
        notes.add("model", f"{fit.n} medians for {fit.p} parameters leave {fit.df_resid} "
                  "residual degree(s) of freedom: the fit is nearly exact, so R² says little, "
                  "tests have almost no power and the residual diagnostics and interval bands "
                  "are skipped — add experience levels, learners' trials or factor levels.")
    if study.static:
        notes.add("model", "a static (fixed-gain) run: nothing is learned, so experience is "
                  "only the trial number; the model is the level of the response with a "
                  "linear drift check, and the learning curve and case profile are skipped.")
    if np.isfinite(failed) and failed > 0 and study.response == "time":
        notes.add("data", f"{failed:.1%} of trials did not reach the goal; their time is the "
                  f"time limit (censored). {at_limit} median(s) are failures (half or more of "
                  "the learners failed), where the median is the limit, not a time to goal.")

    _best_subsets(outcome)
    _diagnostics(outcome)
    _surface(outcome)
    _dependence(outcome)
    _single(outcome)
    _categorical(outcome)
    _profiles(outcome)
    _learners(outcome)
    return outcome


def _learners(o: Outcome) -> None:
    """Several learners in the folder: each against the reference (the league's test)."""
    from sins.analysis.learners import learners_table

    table = learners_table(o.study.trials, o.study.response)
    if table is not None:
        o.tables["learners"] = table
        o.info["learners_late_from"] = table.attrs["late_from"]
        o.info["learners_reference"] = table.attrs["reference"]
        o.ran.append("learners")


def _best_subsets(o: Outcome) -> None:
    m = len(o.fit.spec.terms)
    if o.model_kind == "static":
        o.skipped["best_subsets"] = "a static run: the model is the level and a drift check"
        return
    if o.model_kind == "single-factor":
        o.skipped["best_subsets"] = (
            "only experience varies: the model is the single-factor curve E + E², "
            "there is nothing to select"
        )
        return
    if m > o.options.max_subset_terms:
        o.skipped["best_subsets"] = (
            f"{m} candidate terms ({2**m - 1:,} subsets) exceed max_subset_terms="
            f"{o.options.max_subset_terms}"
        )
        return
    table = all_subsets(o.fit)
    o.tables["best_subsets"] = best_subsets(table)
    o.tables["best_subsets_hierarchical"] = best_subsets(table, hierarchical_only=True)
    o.tables["subsets_all"] = table
    o.ran.append("best_subsets")


def _diagnostics(o: Outcome) -> None:
    if o.info["too_small"]:
        o.skipped["diagnostics"] = (
            f"{o.fit.df_resid} residual degree(s) of freedom ({o.fit.n} medians, {o.fit.p} "
            "parameters): the residuals are all but fixed by the design, so variance, "
            "normality and correlation tests would be degenerate"
        )
        return
    cells = o.medians["cell"].to_numpy()
    exp = o.medians[EXPERIENCE].to_numpy()
    o.tables["diagnostics"] = run_diagnostics(o.fit, cells, exp, o.options.alpha, o.notes)
    o.info["residuals"] = residual_summary(o.fit)
    o.ran.append("diagnostics")


def _middle(levels: tuple[float, ...]) -> float:
    """The observed level nearest the middle of the range (the lower one on a tie)."""
    mid = (levels[0] + levels[-1]) / 2.0
    arr = np.asarray(levels)
    return float(arr[np.argmin(np.abs(arr - mid) + 1e-9 * (arr > mid))])


def surface_experience(study: Study, options: AnalysisOptions) -> list[float]:
    """Experience levels for the surface: the options', else lowest, middle, highest."""
    if options.surface_experience is not None:
        return [float(e) for e in options.surface_experience]
    lv = tuple(float(v) for v in study.experience.levels)
    return list(dict.fromkeys([lv[0], _middle(lv), lv[-1]]))


def _surface(o: Outcome) -> None:
    study, spec = o.study, o.fit.spec
    mains = set(spec.term_names)
    design = [f.name for f in study.factors if f.numeric and f.role == "design" and f.name in mains]
    if not design:
        o.skipped["surface"] = "no numeric design factor (such as max_cases) varies"
        return
    others = [f for f in study.factors if f.name not in design]
    combos: list[dict[str, float | str]] = [{}]
    wheres: list[dict[str, object]] = [{}]
    if others:
        observed = o.medians[[f.name for f in others]].drop_duplicates()
        combos = [
            {f.name: (float(o.std.z(f.name, row[f.name])) if f.numeric else str(row[f.name]))
             for f in others}
            for _, row in observed.iterrows()
        ]
        wheres = [{f.name: row[f.name] for f in others} for _, row in observed.iterrows()]
    if len(combos) > MAX_CONTEXTS:
        o.notes.add("surface", f"{len(combos)} observed combinations of the other factors; the "
                    f"surface is solved for the first {MAX_CONTEXTS} only.")
        combos = combos[:MAX_CONTEXTS]
        wheres = wheres[:MAX_CONTEXTS]
    lower = np.array([o.std.z(f, study.factor(f).levels[0]) for f in design], dtype=float)
    upper = np.array([o.std.z(f, study.factor(f).levels[-1]) for f in design], dtype=float)
    levels = [o.std.z(f, study.factor(f).levels) for f in design]
    points: list[SurfacePoint] = []
    lowest: list[dict[str, object]] = []
    laws = []
    for combo, where in zip(combos, wheres, strict=True):
        label = ", ".join(
            f"{k}={_orig(o, k, v)}" for k, v in combo.items()
        )
        for e in surface_experience(study, o.options):
            ctx: dict[str, float | str] = dict(combo)
            ctx[EXPERIENCE] = float(o.std.z(EXPERIENCE, e))
            points.append(
                solve_point(spec, o.fit.beta, design, ctx, e, label, lower, upper, levels,
                            o.options.ridge_tol)
            )
            lowest.append(_lowest(o, design, where, e))
        law = stationary_law(spec, o.fit.beta, design, combo, o.std, o.options.ridge_tol)
        law.insert(0, "context", label)
        laws.append(law)
    o.surface_points = points
    o.observed_best = lowest
    table = surface_table(points, o.std)
    for col in ("lowest_median_experience", *[f"lowest_median_{f}" for f in design],
                "lowest_median", "lowest_median_predicted"):
        table[col] = np.array([row[col] for row in lowest], dtype=float)
    o.tables["surface"] = table
    o.tables["surface_law"] = pd.concat(laws, ignore_index=True)
    first = points[0].label
    o.contour_points = [p for p in points if p.label == first] if len(design) >= 2 else []
    if len(design) > 2:
        o.notes.add("surface", f"the contour plot shows {design[0]} × {design[1]} with the other "
                    "design factors at their centre.")
    o.info["design_factors"] = design
    o.ran.append("surface")


def _lowest(o: Outcome, design: list[str], where: dict[str, object], e: float) -> dict[str, object]:
    """The observed cell with the lowest median at the observed level nearest ``e``."""
    row = lowest_median(o.medians, where, e)
    x = o.fit.spec.matrix(row.to_frame().T)
    out: dict[str, object] = {"lowest_median_experience": float(row[EXPERIENCE])}
    for f in design:
        out[f"lowest_median_{f}"] = float(row[f])
    out["lowest_median"] = float(row["median"])
    out["lowest_median_predicted"] = float((x @ o.fit.beta)[0])
    out["cell"] = int(row["cell"])
    return out


def _orig(o: Outcome, name: str, value: float | str) -> str:
    if isinstance(value, str):
        return value
    return f"{float(o.std.original(name, value)):g}"


def _dependence(o: Outcome) -> None:
    table, info = dependence_table(
        o.fit, o.medians, o.study.trials, o.options.alpha, o.options.mixed_model, o.notes
    )
    if not np.isfinite(table[["p_cluster_cell", "p_cluster_learner", "p_mixed"]].to_numpy()).any():
        if o.study.n_learners == 1:
            o.skipped["dependence"] = (
                "a single learner: there is no cell or learner structure to model"
            )
        else:
            o.skipped["dependence"] = "; ".join(info.skipped.values())
        o.info["dependence"] = info.to_json()
        return
    o.tables["dependence"] = table
    o.info["dependence"] = info.to_json()
    o.ran.append("dependence")


def _single(o: Outcome) -> None:
    if o.study.static:
        o.skipped["single_factor"] = ("a static run: experience is only the trial number, "
                                      "there is no learning curve to fit")
        return
    fits = single_factor_fits(o.medians, o.study, o.std, o.options.alpha, o.notes)
    if fits.empty:
        o.skipped["single_factor"] = "no cell has enough experience levels for E + E²"
        return
    o.tables["single_factor"] = fits
    if o.study.factors:
        comp = compare_all(o.medians, o.study, o.std, o.options.alpha)
        if not comp.empty:
            o.tables["curve_comparison"] = comp
        else:
            o.notes.add("single-factor", "no two cells differ in one factor only; no curve "
                        "comparison.")
    o.ran.append("single_factor")


def _categorical(o: Outcome) -> None:
    cats = cat.categorical_factors(o.study)
    if not cats:
        o.skipped["categorical"] = "no categorical design factor (representation, adaptation, "\
            "reward, …) varies"
        return
    e = o.options.categorical_experience
    if e is None:
        e = _middle(tuple(float(v) for v in o.study.experience.levels))
    o.tables["categorical_tests"] = cat.categorical_tests(o.fit, o.study, o.options.alpha)
    o.tables["categorical"] = cat.combination_table(o.fit, o.study, o.medians, float(e),
                                                    o.options.alpha)
    o.ran.append("categorical")


def _profiles(o: Outcome) -> None:
    if o.study.static:
        o.skipped["profiles"] = ("a static (fixed-gain) run: nothing is learned and the "
                                 "library holds no cases")
        return
    o.tables["learning_curve"] = learning_curve(o.fit, o.medians, o.study, o.std,
                                                o.options.alpha, o.notes,
                                                intervals=not o.info["too_small"])
    cell = best_cell(o.medians)
    only = o.study.n_cells == 1 and "world" in o.study.constant  # name the one world
    o.labels = {"all": "all configurations",
                "cell": (f"{o.study.constant['world']} (the only configuration)" if only
                         else cell_label(o.study, o.medians, cell))}
    profile = case_profile(o.study, o.medians)
    if profile is not None:
        o.tables["case_profile"] = profile
    else:
        o.notes.add("profiles", "trials.csv has no n_cases / mean_case_length: no case profile.")
    o.ran.append("profiles")


__all__ = ["AnalysisResult", "InputError", "analyze", "run_analysis", "surface_experience"]
