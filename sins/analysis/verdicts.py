"""Plain-words readings of the analysis tables, for ``report.md`` and the terminal.

Every data-derived string (factor, term and level names) goes through
:func:`sins.analysis.markdown.name` or :func:`~sins.analysis.markdown.text`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from sins.analysis import markdown as md
from sins.analysis.markdown import fmt_level, fmt_measure, fmt_num, fmt_p
from sins.analysis.result import Outcome
from sins.analysis.surface import FLAT, MAXIMUM, MINIMUM, RIDGE, SADDLE, SurfacePoint

_VERDICT_WORDS = {
    MINIMUM: "a minimum (all eigenvalues positive)",
    MAXIMUM: "a maximum (all eigenvalues negative)",
    SADDLE: "a saddle (eigenvalues of both signs): not an optimum",
    RIDGE: "a ridge (an eigenvalue near zero): the optimum is poorly determined along it",
}


def unit(o: Outcome) -> str:
    """The response unit with a leading space (``" s"``), or ``""`` for counts."""
    return f" {o.study.unit}" if o.study.unit else ""


def model(o: Outcome) -> str:
    """R², σ̂, the regression F test and which terms are significant."""
    reg = o.tables["anova_regression"].iloc[0]
    res = o.tables["anova_regression"].iloc[1]
    coefs = o.tables["coefficients"]
    alpha = o.options.alpha
    terms = coefs[coefs["term"] != "Intercept"]
    sig = [md.name(t) for t in terms.loc[terms["p"] < alpha, "term"]]
    non = [md.name(t) for t in terms.loc[terms["p"] >= alpha, "term"]]
    text = (
        f"The model explains R² = {o.fit.r2:.1%} of the variation in the medians "
        f"(adjusted {o.fit.r2_adj:.1%}; σ̂ = {o.fit.sigma:.3f}{unit(o)}; "
        f"F({int(reg['df'])}, {int(res['df'])}) = "
        f"{fmt_num(reg['f'])}, p = {fmt_p(reg['p'])}; "
        f"n = {o.fit.n})."
    )
    if sig:
        text += f" Significant at {alpha:g}: {', '.join(sig)}."
    if non:
        text += f" Not significant: {', '.join(non)}."
    if o.info.get("too_small"):
        text += (f" **Warning:** only {o.fit.df_resid} residual degree(s) of freedom — the fit "
                 "is nearly exact, so R² is high by construction and the tests have almost no "
                 "power.")
    return text


def fit_reading(o: Outcome) -> str:
    """What R² and the variance / normality tests mean for the conclusions."""
    r2, n = o.fit.r2, o.fit.n
    if o.info.get("too_small"):
        return (f"With {o.fit.df_resid} residual degree(s) of freedom, R² = {r2:.1%} is close "
                "to 100 % whatever the truth: it is not evidence that the model is right, and "
                "no residual check is possible. Treat every conclusion here as provisional.")
    band = 2.0 * o.fit.sigma
    if o.study.static:
        head = (f"R² = {r2:.1%} measures only a drift with the trial number; near zero is what "
                f"a static run should show. Trials scatter by about ±{fmt_measure(band)}{unit(o)} "
                "(2σ̂).")
    elif r2 >= 0.8:
        head = (f"R² = {r2:.1%}: the model accounts for most of the variation between the "
                "medians.")
    else:
        head = (f"R² = {r2:.1%}: the factors in the model account for {r2:.0%} of the variation "
                f"between the medians; the other {1 - r2:.0%} is variation the model does not "
                "explain (learner-to-learner and trial-to-trial noise left in the medians, or "
                "effects not in the model). Significant effects are still real average "
                "effects, but a prediction for one configuration is uncertain by about "
                f"±{fmt_measure(band)}{unit(o)} (2σ̂).")
    diag = o.tables.get("diagnostics")
    if diag is None:
        return head
    rows = {str(r["test"]): r for _, r in diag.iterrows()}
    parts = [head]
    sw = rows.get("shapiro_wilk")
    if sw is not None and float(sw["p"]) < o.options.alpha:
        censored = int(o.info.get("medians_at_failure", 0) or 0)
        why = (f" {censored} median(s) at the time limit (censored) are a likely cause."
               if censored else "")
        if n >= 30:
            parts.append(f"Shapiro–Wilk rejects normal residuals (p = {fmt_p(sw['p'])}). With "
                         f"n = {n} medians the coefficient tests and their intervals rest on "
                         "averages and stay approximately right; the prediction intervals, "
                         f"which assume normal errors, are less trustworthy.{why}")
        else:
            parts.append(f"Shapiro–Wilk rejects normal residuals (p = {fmt_p(sw['p'])}); with "
                         f"only n = {n} medians the p-values and intervals depend on normality, "
                         f"so read them as rough.{why}")
    bp = rows.get("breusch_pagan")
    if bp is not None and float(bp["p"]) < o.options.alpha:
        parts.append("Breusch–Pagan finds non-constant variance: OLS standard errors may be "
                     "off; the cluster-robust errors (Dependence) do not assume constant "
                     "variance.")
    return " ".join(parts)


def best_subsets(o: Outcome) -> str:
    """Which size wins by adjusted R², Mallows' Cp and BIC, and whether it is hierarchical."""
    t = o.tables["best_subsets"]
    if t.empty:
        return ""
    by_adj = t.iloc[int(np.argmax(t["r2_adj"].to_numpy()))]
    by_cp = t.iloc[int(np.argmin(t["cp"].to_numpy()))]
    by_bic = t.iloc[int(np.argmin(t["bic"].to_numpy()))]

    def name(row: pd.Series) -> str:
        hier = "hierarchical" if row["hierarchical"] else "not hierarchical"
        return f"{int(row['k'])} term(s) ({md.name(row['terms'])}; {hier})"

    return (
        f"Largest adjusted R²: {name(by_adj)}. Smallest Mallows' Cp: {name(by_cp)} "
        f"(Cp = {fmt_num(by_cp['cp'])} against p = {int(by_cp['p'])} parameters; Cp ≈ p means "
        f"little bias). Smallest BIC: {name(by_bic)}."
    )


def diagnostics(o: Outcome) -> str:
    """One sentence per diagnostic test, and how Durbin–Watson and the lag-1 test relate."""
    t = o.tables.get("diagnostics")
    if t is None:
        return ""
    parts = []
    for _, row in t.iterrows():
        p = f", p = {fmt_p(row['p'])}" if np.isfinite(row["p"]) else ""
        parts.append(f"{row['test'].replace('_', ' ')}: {fmt_num(row['statistic'])}{p} — "
                     f"{row['verdict']}")
    text = "; ".join(parts) + "."
    lag = t[t["test"].isin(["durbin_watson", "lag1_autocorrelation"])]
    if len(lag) == 2:
        sig = (lag["p"] < o.options.alpha).to_numpy()
        agree = ("They agree." if sig[0] == sig[1] else
                 "They disagree at this level: the evidence is borderline.")
        text += (" Durbin–Watson and the lag-1 test measure the same correlation between "
                 "successive experience levels within a cell (DW ≈ 2(1 − r₁) less end "
                 "effects). Both are compared with their exact mean under independence for "
                 "this design — with short cells that is not 2 and 0 — so they read the "
                 f"evidence the same way. {agree}")
    return text


def whole(o: Outcome, name: str) -> bool:
    """Whether every level of factor ``name`` is a whole number (a count such as
    ``max_cases``): its values are then reported as whole numbers (:func:`fmt_level`)."""
    levels = o.study.factor(name).levels
    return all(isinstance(v, int | float) and float(v).is_integer() for v in levels)


def setting(o: Outcome, name: str, value: object) -> str:
    """``max_case_size ≈ 18``: a factor and its value, whole numbers for a count."""
    return f"{md.text(name)} {fmt_level(value, whole(o, name))}"


def _where(o: Outcome, pt: SurfacePoint, x: np.ndarray) -> str:
    return ", ".join(
        setting(o, f, float(o.std.original(f, x[i]))) for i, f in enumerate(pt.form.factors)
    )


def _flat_factors(o: Outcome, pt: SurfacePoint) -> list[str]:
    """Design factors of ``pt`` whose curvature the design cannot estimate (< 3 levels)."""
    missing = set(o.info.get("curvature_not_estimable", []))
    return [f for f in pt.form.factors if f in missing]


def _levels_text(o: Outcome, factors: list[str]) -> str:
    return ", ".join(f"{md.text(f)} ({len(o.study.factor(f).levels)} levels)" for f in factors)


def observed_best(o: Outcome, pt: SurfacePoint) -> str:
    """The observed cell with the lowest median in ``pt``'s context (data, not the model)."""
    index = next((i for i, p in enumerate(o.surface_points) if p is pt), None)
    if index is None or index >= len(o.observed_best):
        return ""
    row = o.observed_best[index]
    where = ", ".join(setting(o, f, row[f"lowest_median_{f}"]) for f in pt.form.factors)
    return (f"Observed: the lowest median at experience "
            f"{fmt_num(row['lowest_median_experience'])} is {where}, "
            f"{fmt_measure(row['lowest_median'])}{unit(o)} (the model predicts "
            f"{fmt_measure(row['lowest_median_predicted'])}{unit(o)} there).")


def surface_point(o: Outcome, pt: SurfacePoint) -> str:
    """The verdict for one experience level: classification, location, the model's best
    configuration, and (separately) the observed cell with the lowest median."""
    ctx = f" ({md.text(pt.label)})" if pt.label else ""
    eig = ", ".join(fmt_num(float(v)) for v in pt.canon.eigenvalues)
    u = unit(o)
    flat = _flat_factors(o, pt)
    seen = observed_best(o, pt)
    if pt.canon.verdict == FLAT:
        if flat:
            why = (f"curvature cannot be estimated for {_levels_text(o, flat)}: with two levels "
                   "there is no square term, so the fitted surface is linear there and has no "
                   "stationary point (this is a limit of the design, not evidence of no "
                   "curvature)")
        else:
            why = "the fitted surface has no curvature in the design factors, so there is no "\
                "stationary point"
        return (f"**Experience {fmt_num(pt.experience)}{ctx}:** {why}. The model's best "
                f"configuration within the region is {_where(o, pt, pt.best)}, predicted "
                f"{fmt_measure(pt.best_value)}{u}. {seen}").strip()
    std = ", ".join(fmt_num(float(v)) for v in pt.canon.stationary)
    region = "inside" if pt.inside else "outside"
    where = (f"at {_where(o, pt, pt.canon.stationary)} (standardised {std}), {region} the "
             f"design region, predicted {fmt_measure(pt.canon.value)}{u}")
    text = (f"**Experience {fmt_num(pt.experience)}{ctx}:** the stationary point is "
            f"{_VERDICT_WORDS[pt.canon.verdict]}; eigenvalues of B {eig}; {where}.")
    if flat:
        text += (f" Curvature cannot be estimated for {_levels_text(o, flat)}; the "
                 "classification assumes none along it.")
    if pt.canon.verdict == MINIMUM and pt.inside:
        text += " By the model it is the optimum configuration."
    else:
        edge = " (on the region's boundary)" if pt.best_on_boundary else ""
        text += (f" The model's best configuration within the region is "
                 f"{_where(o, pt, pt.best)}{edge}, predicted {fmt_measure(pt.best_value)}{u}; "
                 f"of the design points, the model predicts the lowest at "
                 f"{_where(o, pt, pt.best_observed)} ({fmt_measure(pt.best_observed_value)}{u}, "
                 "predicted).")
    return f"{text} {seen}".strip()


def surface_law(o: Outcome) -> str:
    """The stationary point as a line in E' (the corrected paper Eq. 2–3)."""
    law = o.tables.get("surface_law")
    if law is None or law.empty:
        return ""
    values = law[["intercept_std", "slope_std"]].to_numpy(dtype=float)
    if not np.isfinite(values).all():
        missing = [f for f in o.info.get("design_factors", [])
                   if f in set(o.info.get("curvature_not_estimable", []))]
        if missing:
            why = (f"curvature cannot be estimated for {_levels_text(o, missing)} (no square "
                   "term), so the fitted surface has no stationary point")
        else:
            why = "the fitted surface has no curvature in the design factors"
        return ("Stationary point as a function of experience: cannot be computed — "
                f"{why}. Sweep each design factor over three or more levels to estimate it.")
    lines = []
    for ctx, rows in law.groupby("context", sort=False):
        eqs = [
            f"{md.text(r['factor'])}′ = {fmt_num(r['intercept_std'])} "
            f"{'+' if r['slope_std'] >= 0 else '−'} "
            f"{fmt_num(abs(r['slope_std']))}·E′"
            for _, r in rows.iterrows()
        ]
        lines.append(("" if not ctx else f"{md.text(ctx)}: ") + "; ".join(eqs))
    return "Stationary point as a function of experience (standardised units): " + \
        " | ".join(lines) + "."


def dependence(o: Outcome) -> str:
    """Which terms change significance once dependence is allowed for; learner ICC."""
    t = o.tables["dependence"]
    changed = t[t["changes"]]
    info = o.info.get("dependence", {})
    icc = info.get("mixed_icc")
    head = ""
    if icc is not None:
        head = (f"Between-learner share of per-trial variance (mixed model ICC): {icc:.1%}. ")
    missing = info.get("skipped", {})
    if missing:
        head += "Not available: " + "; ".join(
            f"{md.text(k)} ({md.text(v)})" for k, v in missing.items()) + ". "
    if changed.empty:
        return head + (f"No term's conclusion at {o.options.alpha:g} changes between OLS and the "
                       "dependence-aware fits.")
    items = [f"{md.name(r['term'])} ({md.text(r['changed_in'])})" for _, r in changed.iterrows()]
    return head + (f"The conclusion at {o.options.alpha:g} changes for: {', '.join(items)} — "
                   "treat these terms' OLS p-values with caution.")


def comparison(o: Outcome) -> str:
    """One sentence per factor from the curve-comparison tests."""
    t = o.tables.get("curve_comparison")
    if t is None or t.empty:
        return ""
    parts = [
        f"{md.text(r['verdict'])} (F({int(r['df_num'])}, {int(r['df_den'])}) = {fmt_num(r['f'])}, "
        f"p = {fmt_p(r['p'])})"
        for _, r in t.iterrows()
    ]
    return "; ".join(parts) + "."


def categorical(o: Outcome) -> str:
    """The best combination and the interaction verdicts."""
    combos = o.tables["categorical"]
    tests = o.tables["categorical_tests"]
    cats = [c for c in combos.columns if c not in {
        "experience", "predicted", "se", "ci_low", "ci_high", "observed_median", "rank", "best"}]
    best = combos[combos["best"]].iloc[0]
    what = ", ".join(f"{md.text(c)}={md.text(best[c])}" for c in cats)
    u = unit(o)
    level = f"{1 - o.options.alpha:.0%}"
    text = (f"Best combination at experience {fmt_num(best['experience'])}: {what}, predicted "
            f"{fmt_measure(best['predicted'])}{u} ({level} CI {fmt_measure(best['ci_low'])}–"
            f"{fmt_measure(best['ci_high'])}).")
    if len(combos) > 1:
        second = combos.sort_values("predicted").iloc[1]
        text += (f" Next: {', '.join(f'{md.text(c)}={md.text(second[c])}' for c in cats)} at "
                 f"{fmt_measure(second['predicted'])}{u}.")
    if not tests.empty:
        text += " " + "; ".join(
            f"{md.text(r['verdict'])} (p = {fmt_p(r['p'])})" for _, r in tests.iterrows()
        ) + "."
    return text
