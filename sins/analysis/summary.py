"""The plain-language summary at the top of ``report.md`` (and of the terminal output).

A handful of sentences a reader can trust without the tables: what was analysed, the
warnings that limit every conclusion, what experience does, which effects are
significant, the best configuration *observed* beside the best *predicted*, and how far
to trust the fit. Data-derived strings are escaped for Markdown.
"""

from __future__ import annotations

import numpy as np

from sins.analysis import markdown as md
from sins.analysis import verdicts
from sins.analysis.data import EXPERIENCE
from sins.analysis.markdown import fmt_measure, fmt_num, fmt_p
from sins.analysis.result import Outcome

_WORDS = {
    "time": "time to goal",
    "path_length": "path length",
    "collisions": "collisions",
    "virtual_collisions": "virtual collisions",
}


def response_words(o: Outcome) -> str:
    """The response in words (``"time to goal"``)."""
    return _WORDS.get(o.study.response, o.study.response)


def _p_of(o: Outcome, term: str) -> float | None:
    coefs = o.tables["coefficients"]
    hit = coefs.loc[coefs["term"] == term, "p"]
    return float(hit.iloc[0]) if len(hit) else None


def _what(o: Outcome) -> str:
    s = o.study
    factors = ", ".join(md.name(f) for f in s.factor_names) or "none besides experience"
    return (f"{len(s.trials)} trials of {s.n_cells} configuration(s) and {s.n_learners} "
            f"learner(s), experience {int(s.experience.levels[0])}–"
            f"{int(s.experience.levels[-1])}; factors varied: {factors}. Response: the median "
            f"{response_words(o)} ({md.name(s.response)}) per configuration and experience "
            f"level, {o.fit.n} medians.")


def _static(o: Outcome) -> str:
    m = o.medians["median"].to_numpy(dtype=float)
    q1, med, q3 = np.quantile(m, [0.25, 0.5, 0.75])
    u = verdicts.unit(o)
    p = _p_of(o, EXPERIENCE)
    alpha = o.options.alpha
    drift = ""
    if p is not None and np.isfinite(p):
        drift = (f" It drifts across trials (slope p = {fmt_p(p)}) — unexpected for fixed "
                 "gains; check the world and seeds." if p < alpha else
                 f" No evidence that it drifts across trials (slope p = {fmt_p(p)}).")
    return (f"**A static (fixed-gain) run:** nothing is learned, so experience is only the "
            f"trial number and there is no learning curve or case profile. Median "
            f"{response_words(o)} {fmt_measure(med)}{u} (quartiles {fmt_measure(q1)}–"
            f"{fmt_measure(q3)}"
            f"{u}).{drift}")


def _learning(o: Outcome) -> str:
    u = verdicts.unit(o)
    table = o.medians.assign(fitted=o.fit.fitted).groupby(EXPERIENCE)
    fitted = table["fitted"].mean()
    observed = table["median"].median()
    e0, e1 = fitted.index[0], fitted.index[-1]
    p = _p_of(o, EXPERIENCE)
    sig = (f"the experience effect is significant (p = {fmt_p(p)})"
           if p is not None and p < o.options.alpha
           else f"the experience effect is not significant (p = {fmt_p(p)})")
    direction = "falls" if fitted.iloc[-1] < fitted.iloc[0] else "rises"
    over = "averaged over the configurations" if o.study.n_cells > 1 else "one configuration"
    return (f"With experience the {response_words(o)} {direction} from "
            f"{fmt_measure(float(fitted.iloc[0]))}{u} at E = {fmt_num(float(e0))} to "
            f"{fmt_measure(float(fitted.iloc[-1]))}{u} at E = {fmt_num(float(e1))} (model, "
            f"{over}; observed medians {fmt_measure(float(observed.iloc[0]))} → "
            f"{fmt_measure(float(observed.iloc[-1]))}{u}); {sig}.")


def _effects(o: Outcome) -> str:
    coefs = o.tables["coefficients"]
    terms = coefs[coefs["term"] != "Intercept"]
    sig = terms[terms["p"] < o.options.alpha]
    if sig.empty:
        return f"No term is significant at {o.options.alpha:g}."
    return (f"Significant at {o.options.alpha:g}: "
            + ", ".join(md.name(t) for t in sig["term"]) + " (see Coefficients).")


def _best(o: Outcome) -> str:
    if not o.surface_points or not o.observed_best:
        return ""
    u = verdicts.unit(o)
    # The first context's highest solved experience level: where learning has got to.
    first_label = o.surface_points[0].label
    last = [k for k, p in enumerate(o.surface_points) if p.label == first_label]
    i = last[-1]
    pt, row = o.surface_points[i], o.observed_best[i]
    factors = pt.form.factors
    seen = ", ".join(verdicts.setting(o, f, row[f"lowest_median_{f}"]) for f in factors)
    best = ", ".join(verdicts.setting(o, f, float(o.std.original(f, pt.best[j])))
                     for j, f in enumerate(factors))
    ctx = f" ({md.text(pt.label)})" if pt.label else ""
    return (f"Best configuration at experience {fmt_num(pt.experience)}{ctx} — observed: "
            f"{seen}, median {fmt_measure(row['lowest_median'])}{u} at E = "
            f"{fmt_num(row['lowest_median_experience'])} (a single median: noisy, σ̂ = "
            f"{fmt_measure(o.fit.sigma)}{u}); predicted by the model: {best}, "
            f"{fmt_measure(pt.best_value)}{u}.")


def summary_items(o: Outcome) -> list[str]:
    """The summary as a list of Markdown sentences (one bullet each)."""
    items = [_what(o)]
    if o.info.get("too_small"):
        items.append(f"**Warning: the design is too small for this model.** {o.fit.n} medians "
                     f"for {o.fit.p} parameters leave {o.fit.df_resid} residual degree(s) of "
                     "freedom; the diagnostics and interval bands are skipped and the tests "
                     "have almost no power.")
    if o.study.static:
        items.append(_static(o))
    else:
        items.append(_learning(o))
    items.append(_effects(o))
    best = _best(o)
    if best:
        items.append(best)
    items.append(verdicts.fit_reading(o))
    return items
