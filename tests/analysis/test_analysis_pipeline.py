"""End to end: ``analyze()`` writes every documented file with the documented columns."""

from __future__ import annotations

import hashlib
import io
import json
import warnings
from pathlib import Path

import pandas as pd
import pytest
from rich.console import Console

import sins
from sins.analysis import AnalysisOptions, AnalysisResult, analyze
from sins.analysis.synthetic import make_single_run, make_study1, make_study2

STUDY1_FILES = {
    "medians.csv", "standardisation.csv", "coefficients.csv", "coefficients_natural.csv",
    "anova_regression.csv",
    "anova_terms.csv", "best_subsets.csv", "best_subsets_hierarchical.csv", "subsets_all.csv",
    "diagnostics.csv", "diagnostics.json", "surface.csv", "surface_law.csv", "dependence.csv",
    "single_factor.csv", "curve_comparison.csv", "learning_curve.csv", "case_profile.csv",
    "residuals_vs_fitted.png", "residuals_vs_factors.png", "normal_probability.png",
    "contour.png", "learning_curve.png",
    "case_profile.png", "report.md", "report.json",
}
COLUMNS = {
    "medians.csv": ["cell", "max_cases", "max_case_size", "experience", "median", "mean", "q1",
                    "q3", "iqr", "n"],
    "coefficients.csv": ["term", "coef", "se", "t", "p", "ci_low", "ci_high"],
    "anova_regression.csv": ["source", "df", "ss", "ms", "f", "p"],
    "anova_terms.csv": ["term", "df", "ss_seq", "ms_seq", "f_seq", "p_seq", "ss_partial",
                        "f_partial", "p_partial"],
    "best_subsets.csv": ["k", "terms", "r2", "r2_adj", "sigma", "cp", "bic", "hierarchical",
                         "p", "rss"],
    "standardisation.csv": ["factor", "mean", "sd"],
    "diagnostics.csv": ["test", "statistic", "df", "p", "verdict"],
    "surface.csv": [
        "experience", "experience_std", "context", "stationary_max_cases_std",
        "stationary_max_cases", "stationary_max_case_size_std", "stationary_max_case_size",
        "predicted_at_stationary", "eigen_1", "eigen_2", "verdict", "inside",
        "best_max_cases_std", "best_max_cases", "best_max_case_size_std", "best_max_case_size",
        "best_predicted", "best_on_boundary", "best_observed_max_cases",
        "best_observed_max_case_size", "best_observed_predicted", "lowest_median_experience",
        "lowest_median_max_cases", "lowest_median_max_case_size", "lowest_median",
        "lowest_median_predicted",
    ],
    "coefficients_natural.csv": ["term", "coef", "se", "ci_low", "ci_high", "unit"],
    "surface_law.csv": ["context", "factor", "intercept_std", "slope_std", "intercept", "slope"],
    "dependence.csv": ["term", "coef_ols", "se_ols", "p_ols", "se_cluster_cell",
                       "p_cluster_cell", "coef_trial", "se_cluster_learner",
                       "p_cluster_learner", "coef_mixed", "se_mixed", "p_mixed", "changes",
                       "changed_in"],
    "single_factor.csv": ["cell", "max_cases", "max_case_size", "term", "coef", "se", "t", "p",
                          "ci_low", "ci_high", "r2", "sigma", "n"],
    "curve_comparison.csv": ["factor", "levels", "strata", "cells", "test", "f", "df_num",
                             "df_den", "p", "verdict"],
    "learning_curve.csv": ["panel", "cell", "experience", "median", "q1", "q3", "n",
                           "success_rate", "fitted", "ci_low", "ci_high", "pi_low", "pi_high",
                           "fitted_single", "single_ci_low", "single_ci_high"],
    "case_profile.csv": ["panel", "cell", "group", "experience", "n", "n_cases_median",
                         "n_cases_q1", "n_cases_q3", "mean_case_length_median",
                         "mean_case_length_q1", "mean_case_length_q3"],
}


@pytest.fixture(scope="module")
def study1(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, AnalysisResult, str]:
    root = tmp_path_factory.mktemp("study1")
    make_study1(7, learner_sd=4.0).to_csv(root / "trials.csv", index=False)
    buf = io.StringIO()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = analyze(root, console=Console(file=buf, width=120))
    assert [str(w.message) for w in caught] == []  # the library is quiet
    return root, result, buf.getvalue()


def test_every_documented_file_is_written(study1: tuple[Path, AnalysisResult, str]) -> None:
    root, result, _ = study1
    out = root / "report"
    assert result.out_dir == out
    assert {p.name for p in out.iterdir()} == STUDY1_FILES
    assert {p.name for p in result.files} == STUDY1_FILES
    assert result.report == out / "report.md"
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_csv_columns_are_the_documented_ones(study1: tuple[Path, AnalysisResult, str]) -> None:
    out = study1[0] / "report"
    for name, cols in COLUMNS.items():
        assert list(pd.read_csv(out / name).columns) == cols, name


def test_csvs_keep_full_precision(study1: tuple[Path, AnalysisResult, str]) -> None:
    _, result, _ = study1
    back = pd.read_csv(study1[0] / "report" / "coefficients.csv")
    pd.testing.assert_series_equal(back["coef"], result.tables["coefficients"]["coef"],
                                   check_exact=True)


def test_the_sidecar(study1: tuple[Path, AnalysisResult, str]) -> None:
    root, result, _ = study1
    meta = json.loads((root / "report" / "report.json").read_text())
    assert meta["input"]["sha256"] == hashlib.sha256((root / "trials.csv").read_bytes()).hexdigest()
    assert meta["package_version"] == sins.__version__
    assert set(meta["versions"]) >= {"numpy", "pandas", "statsmodels", "scipy", "matplotlib"}
    assert set(meta["outputs"]) == STUDY1_FILES
    assert meta["options"]["alpha"] == 0.05
    assert meta["skipped"] == {"categorical": result.skipped["categorical"]}
    assert meta["summary"]["n"] == 480


def test_the_report_has_every_table_and_plot(study1: tuple[Path, AnalysisResult, str]) -> None:
    text = (study1[0] / "report" / "report.md").read_text()
    for heading in ("## Model", "### Coefficients", "### Regression ANOVA", "### Per-term ANOVA",
                    "## Best subsets", "## Diagnostics", "## Response surface", "## Dependence",
                    "## Single-factor curves", "### Comparing curves", "## Learning profiles"):
        assert heading in text
    for png in ("residuals_vs_fitted.png", "normal_probability.png", "contour.png",
                "learning_curve.png", "case_profile.png"):
        assert f"]({png})" in text
    assert "saddle" in text or "minimum" in text or "ridge" in text
    assert "**skipped** — categorical study" in text


def test_console_gets_the_headline(study1: tuple[Path, AnalysisResult, str]) -> None:
    printed = study1[2]
    assert "Coefficients" in printed and "Regression ANOVA" in printed
    assert "max_cases:experience" in printed


def test_the_surface_finds_the_table2_saddle(study1: tuple[Path, AnalysisResult, str]) -> None:
    surface = study1[1].tables["surface"]
    assert list(surface["experience"]) == [1.0, 15.0, 30.0]
    assert set(surface["verdict"]) == {"saddle"}


def test_quiet_without_a_console(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    make_study2(1, experiences=6).to_csv(tmp_path / "trials.csv", index=False)
    result = analyze(tmp_path, tmp_path / "out", options=AnalysisOptions(plots=False))
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert (tmp_path / "out" / "categorical.csv").is_file()
    assert (tmp_path / "out" / "categorical_tests.csv").is_file()
    assert not list((tmp_path / "out").glob("*.png"))
    assert "surface" in result.skipped


def test_a_plain_run_gets_curve_profiles_and_diagnostics(tmp_path: Path) -> None:
    make_single_run(3).to_csv(tmp_path / "trials.csv", index=False)
    result = analyze(tmp_path)
    assert set(result.ran) == {"model", "diagnostics", "single_factor", "profiles"}
    assert set(result.skipped) == {"best_subsets", "surface", "dependence", "categorical"}
    names = {p.name for p in result.files}
    assert {"single_factor.csv", "learning_curve.png", "case_profile.png",
            "diagnostics.csv"} <= names
    assert list(result.tables["coefficients"]["term"]) == ["Intercept", "experience",
                                                           "experience^2"]
    text = result.report.read_text()
    assert "only experience varies" in text


def test_stale_outputs_are_removed(tmp_path: Path) -> None:
    make_study1(2, experiences=6).to_csv(tmp_path / "trials.csv", index=False)
    out = tmp_path / "r"
    analyze(tmp_path, out, options=AnalysisOptions(mixed_model=False))
    assert (out / "contour.png").is_file()
    make_single_run(2).to_csv(tmp_path / "trials.csv", index=False)
    analyze(tmp_path, out)
    assert not (out / "contour.png").exists()
    assert not (out / "best_subsets.csv").exists()
    meta = json.loads((out / "report.json").read_text())
    assert {p.name for p in out.iterdir()} == set(meta["outputs"])
