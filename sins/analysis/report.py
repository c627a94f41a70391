"""Writing an :class:`Outcome`: CSVs at full precision, PNGs, ``report.md`` and ``report.json``.

File names and columns are a stable format, documented in ``docs/analysis.md``. Every file
is written atomically; outputs of an earlier run that this run did not produce are
removed, so a report directory never mixes two analyses. Data-derived strings are escaped
in ``report.md`` and guarded against formula injection in the CSVs.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import platform
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import sins
from sins.analysis import markdown as md
from sins.analysis import plots, verdicts
from sins.analysis.result import ANALYSES, Outcome
from sins.analysis.summary import summary_items
from sins.fileio import atomic_write_text

log = logging.getLogger(__name__)

REPORT_FORMAT = "sins-analysis-report"
REPORT_VERSION = 1
#: CSV stems in report order (``<stem>.csv``).
TABLES = (
    "medians", "standardisation", "coefficients", "coefficients_natural", "anova_regression",
    "anova_terms",
    "best_subsets", "best_subsets_hierarchical", "subsets_all", "diagnostics", "surface",
    "surface_law", "dependence", "single_factor", "curve_comparison", "categorical",
    "categorical_tests", "learning_curve", "case_profile", "learners",
)
PLOTS = ("residuals_vs_fitted", "residuals_vs_factors", "normal_probability", "contour",
         "learning_curve", "case_profile")
#: Every file name an analysis may write.
KNOWN_OUTPUTS = (
    *(f"{t}.csv" for t in TABLES), *(f"{p}.png" for p in PLOTS),
    "diagnostics.json", "report.md", "report.json",
)
LIBRARIES = ("numpy", "pandas", "scipy", "statsmodels", "matplotlib")


@dataclass(frozen=True)
class Written:
    """Paths written by :func:`write_report`."""

    report: Path
    sidecar: Path
    files: list[Path]


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.bool_ | bool):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        x = float(v)
        return x if math.isfinite(x) else None
    if isinstance(v, Path):
        return str(v)
    return v


def library_versions() -> dict[str, str]:
    """Versions of Python and the numerical libraries the analysis depends on."""
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_report(o: Outcome, out_dir: Path) -> Written:
    """Write every output of ``o`` into ``out_dir`` (created if needed)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for stem in TABLES:
        if stem in o.tables:
            path = out_dir / f"{stem}.csv"
            atomic_write_text(path, md.csv_safe(o.tables[stem]).to_csv(index=False))
            files.append(path)
    if "diagnostics" in o.tables:
        path = out_dir / "diagnostics.json"
        payload = {"tests": o.tables["diagnostics"].to_dict(orient="records"),
                   "residuals": o.info.get("residuals", {})}
        atomic_write_text(path, json.dumps(_jsonable(payload), indent=2) + "\n")
        files.append(path)
    with o.notes.capture("plots"):
        figures = plots.render_all(o, out_dir)
    files.extend(figures.values())
    report = out_dir / "report.md"
    atomic_write_text(report, render_markdown(o, {k: v.name for k, v in figures.items()}))
    files.append(report)
    sidecar = out_dir / "report.json"
    names = [p.name for p in files] + [sidecar.name]
    atomic_write_text(sidecar, json.dumps(_jsonable(sidecar_payload(o, names)), indent=2) + "\n")
    files.append(sidecar)
    _remove_stale(out_dir, set(names))
    return Written(report, sidecar, files)


def _remove_stale(out_dir: Path, keep: set[str]) -> None:
    for name in KNOWN_OUTPUTS:
        path = out_dir / name
        if name not in keep and path.is_file():
            log.info("removing stale output %s", path)
            path.unlink()


def sidecar_payload(o: Outcome, outputs: list[str]) -> dict[str, Any]:
    """The ``report.json`` content: input hash, options, versions, outputs and key numbers."""
    src = o.study.source
    return {
        "format": REPORT_FORMAT,
        "version": REPORT_VERSION,
        "input": {
            "path": str(src),
            "sha256": sha256_of(src) if src.is_file() else None,
            "rows": len(o.study.trials),
            "factors": [
                {"name": f.name, "kind": f.kind, "role": f.role, "levels": list(f.levels)}
                for f in o.study.all_factors
            ],
            "constant": {k: str(v) for k, v in o.study.constant.items()},
        },
        "options": o.options.to_json(),
        "versions": library_versions(),
        "package_version": sins.__version__,
        "outputs": outputs,
        "ran": list(o.ran),
        "skipped": dict(o.skipped),
        "summary": o.info,
        "notes": o.notes.lines(),
    }


def _level(v: object) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _img(figures: dict[str, str], name: str, alt: str) -> str:
    return f"![{alt}]({figures[name]})" if name in figures else ""


def _coefficients_md(o: Outcome) -> str:
    """The coefficient table with the natural-unit coefficient beside the standardised one."""
    coefs = o.tables["coefficients"].copy()
    natural = o.tables.get("coefficients_natural")
    if natural is None:
        return md.table(coefs)
    by_term = dict(zip(natural["term"], natural["coef"], strict=True))
    units = dict(zip(natural["term"], natural["unit"], strict=True))
    coefs["coef (natural units)"] = [by_term.get(t, float("nan")) for t in coefs["term"]]
    coefs["unit"] = [units.get(t, "") for t in coefs["term"]]
    return md.table(coefs.rename(columns={"coef": "coef (standardised)"}))


def _subsets_md(o: Outcome, stem: str) -> str:
    t = o.tables[stem]
    if t.empty:
        return "*No subset qualifies.*"
    terms = o.fit.spec.term_names
    view = t[["k", "r2", "r2_adj", "sigma", "cp", "bic", "hierarchical"]].copy()
    view["r2"] = 100 * view["r2"]
    view["r2_adj"] = 100 * view["r2_adj"]
    for term in terms:
        view[term] = ["X" if term in row.split(" + ") else "" for row in t["terms"]]
    view = view.rename(columns={"r2": "R² %", "r2_adj": "adj R² %", "sigma": "σ̂"})
    return md.table(view, formatters={term: str for term in terms})


def render_markdown(o: Outcome, figures: dict[str, str]) -> str:
    """The full ``report.md`` text (figures given as ``{name: relative file name}``)."""
    s = o.study
    a = o.options
    out: list[str] = ["# SINS analysis report", ""]
    out.append(
        f"Input: {md.name(s.source)} — {len(s.trials)} trials, {s.n_cells} cell(s), "
        f"{s.n_learners} learner(s), experience {int(s.experience.levels[0])}–"
        f"{int(s.experience.levels[-1])}. Response: the median {md.name(s.response)} over "
        f"learners per cell and experience level ({o.fit.n} medians). Significance level "
        f"{a.alpha:g}."
    )
    out += ["", "## Summary", "", md.bullet(summary_items(o))]
    out += ["", "## Factors", ""]
    ftab = pd.DataFrame(
        [{"factor": f.name, "kind": f.kind, "role": f.role, "levels": len(f.levels),
          "values": ", ".join(_level(v) for v in f.levels[:8])
          + (" …" if len(f.levels) > 8 else "")}
         for f in s.all_factors]
    )
    out.append(md.table(ftab))
    if s.constant:
        out += ["", "Constant (not analysed): " + ", ".join(
            f"{md.name(k)} = {md.text(_level(v))}"
            for k, v in s.constant.items()) + "."]
    out += ["", "## Analyses", ""]
    items = [f"**ran** — {ANALYSES[k]}" for k in ANALYSES if k in o.ran]
    items += [f"**skipped** — {ANALYSES[k]}: {md.text(why)}" for k, why in o.skipped.items()]
    out.append(md.bullet(items))

    out += ["", "## Medians", "", "Per cell and experience level (`medians.csv`).", ""]
    out.append(md.table(o.tables["medians"], max_rows=20))
    out += ["", "## Model", ""]
    kinds = {
        "second-order": "full second-order model (paper Eq. 1: all main effects, two-way "
        "interactions and squares of numeric factors with three or more levels; categorical "
        "factors treatment-coded)",
        "single-factor": "single-factor curve median = α₀ + α_E·E′ + α_EE·E′² (paper Eq. 4)",
        "static": "level-and-drift model median = α₀ + α_E·E′ of a static run (α_E checks that "
        "nothing drifts across trials)",
    }
    kind = kinds[o.model_kind]
    out.append(f"OLS fit of the {kind} on standardised factors, V′ = (V − mean)/sd.")
    out += ["", "### Standardisation", "", md.table(o.tables["standardisation"])]
    paper_table = {"second-order": " (paper Table 2)", "single-factor": " (paper Table 4)"}.get(
        o.model_kind, "")
    out += ["", f"### Coefficients{paper_table}", "",
            "Standardised coefficients (per sd of each factor, at the design centre; as the "
            "paper) beside the same fitted polynomial in natural units (per trial, per case, …; "
            "a lower-order natural coefficient is the effect at 0, not at the centre). "
            "Standard errors and intervals of both are in `coefficients.csv` and "
            "`coefficients_natural.csv`.", "", _coefficients_md(o)]
    out += ["", "### Regression ANOVA (paper Table 3)", "",
            md.table(o.tables["anova_regression"])]
    out += ["", "### Per-term ANOVA", "",
            "Sequential (type I, R `anova`) and partial (drop-one, R `drop1`) sums of squares.",
            "", md.table(o.tables["anova_terms"])]
    out += ["", verdicts.model(o), "", verdicts.fit_reading(o)]

    if "best_subsets" in o.tables:
        out += ["", "## Best subsets (paper Table 1)", "",
                "Best model of each size by R² among all subsets (R `leaps` conventions: "
                "Cp = RSS/σ̂²_full − n + 2p, BIC = n·ln(RSS/TSS) + p·ln(n), p counting the "
                "intercept). *hierarchical*: every interaction or square comes with its "
                "main effects.", "", _subsets_md(o, "best_subsets"), "",
                f"All {len(o.tables['subsets_all'])} subsets are in `subsets_all.csv`.", "",
                "Best hierarchical model of each size:", "",
                _subsets_md(o, "best_subsets_hierarchical"), "", verdicts.best_subsets(o)]

    out += ["", "## Diagnostics (paper Fig. 5)", ""]
    if "diagnostics" in o.tables:
        out += [md.table(o.tables["diagnostics"]), "", verdicts.diagnostics(o), ""]
    else:
        out += [f"*Not computed: {md.text(o.skipped.get('diagnostics', ''))}.*", ""]
    out += [_img(figures, "residuals_vs_fitted", "residuals vs fitted"), " ",
            _img(figures, "normal_probability", "normal probability plot"), "",
            _img(figures, "residuals_vs_factors", "residuals against each factor")]

    if "surface" in o.tables:
        design = o.info.get("design_factors", [])
        has_context = bool(o.tables["surface"]["context"].astype(str).str.len().gt(0).any())
        cols = ["experience", *(["context"] if has_context else []),
                *[f"stationary_{f}" for f in design], "predicted_at_stationary",
                *[c for c in o.tables["surface"].columns if c.startswith("eigen_")],
                "verdict", "inside", *[f"best_{f}" for f in design], "best_predicted",
                *[f"lowest_median_{f}" for f in design], "lowest_median"]
        out += ["", "## Response surface", "",
                "With experience (and any other factor) fixed, the model is "
                "b₀ + gᵀx + xᵀBx in the standardised design factors x; the stationary point "
                "is x* = −½B⁻¹g, classified by the eigenvalues of B (Hessian 2B; `rsm` "
                f"convention, |λ| < {a.ridge_tol:g}·max|λ| counts as zero). The paper's "
                "Eq. 2–3 are not used. *best_* columns are the model's predictions; "
                "*lowest_median* columns are the observed cell with the lowest median.", "",
                md.table(o.tables["surface"], columns=cols), ""]
        out += [verdicts.surface_point(o, pt) + "\n" for pt in o.surface_points]
        out += ["", verdicts.surface_law(o), "", _img(figures, "contour", "contour plots")]

    if "dependence" in o.tables:
        out += ["", "## Dependence", "",
                "OLS on medians beside: CR1 errors clustered by cell on the medians (same "
                "coefficients); OLS on the trials with errors clustered by learner; a mixed "
                "model on the trials with a random intercept per learner (REML).", "",
                md.table(o.tables["dependence"]), "", verdicts.dependence(o)]

    if "single_factor" in o.tables:
        out += ["", "## Single-factor curves (paper Eq. 4)", "",
                "median = α₀ + α_E·E′ + α_EE·E′² per cell, E′ standardised as in the full model.",
                "", md.table(o.tables["single_factor"], max_rows=60)]
        if "curve_comparison" in o.tables:
            out += ["", "### Comparing curves", "",
                    "Nested F-tests on matched cells: *learning_rate* — do the E′ and E′² "
                    "coefficients differ between the factor's levels? *level* — given a shared "
                    "curve, do the intercepts differ?", "",
                    md.table(o.tables["curve_comparison"]), "", verdicts.comparison(o)]

    if "categorical" in o.tables:
        out += ["", "## Categorical study (paper 5.7)", "",
                md.table(o.tables["categorical_tests"]), "", md.table(o.tables["categorical"]),
                "", verdicts.categorical(o)]

    if "learning_curve" in o.tables:
        out += ["", "## Learning profiles (paper Figs. 6–7)", "",
                _img(figures, "learning_curve", "learning curve"), "",
                md.table(o.tables["learning_curve"], max_rows=40)]
    if "case_profile" in o.tables:
        out += ["", _img(figures, "case_profile", "case profile"), "",
                md.table(o.tables["case_profile"], max_rows=40)]

    if "learners" in o.tables:
        table = o.tables["learners"]
        out += ["", "## Learners compared", "",
                f"Each learner's late trials (experience ≥ {o.info['learners_late_from']}, the "
                "last third of the levels, every cell pooled) against "
                f"{md.name(o.info['learners_reference'])}'s: the Hodges–Lehmann ratio of "
                "times with its 95 % interval (below 1: faster), the Mann–Whitney p and p "
                "Holm-corrected across the table; the verdict is *faster* or *slower* when "
                "the corrected p is below 0.05, else *no difference* (as `sins compare`).",
                "", md.table(table)]

    notes = o.notes.lines()
    if notes:
        out += ["", "## Notes", "", md.bullet([md.text(n) for n in notes])]
    out += ["", "## Files", "",
            "Every table above is also a CSV at full precision in this directory; see "
            "`docs/analysis.md` for names and columns. `report.json` records the input's "
            "SHA-256, the options and library versions.", ""]
    return "\n".join(line for line in out if line is not None)
