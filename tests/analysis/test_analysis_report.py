"""What ``report.md`` claims: observed vs predicted, too-small designs, static runs, escaping."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sins.analysis import AnalysisOptions, AnalysisResult, analyze
from sins.analysis.data import describe_study
from sins.analysis.pipeline import run_analysis
from sins.analysis.synthetic import make_single_run, make_study1, make_trials

FAST = AnalysisOptions(mixed_model=False)


def _run(tmp_path: Path, frame: pd.DataFrame, options: AnalysisOptions = FAST
         ) -> tuple[AnalysisResult, str]:
    frame.to_csv(tmp_path / "trials.csv", index=False)
    result = analyze(tmp_path, tmp_path / "report", options=options)
    return result, result.report.read_text()


# ---------------------------------------------------------------- observed vs predicted


def test_the_observed_best_cell_is_data_and_the_model_best_is_labelled_a_prediction(
    tmp_path: Path,
) -> None:
    result, text = _run(tmp_path, make_study1(3, experiences=6, learners=3))
    medians = result.tables["medians"]
    surface = result.tables["surface"]
    for _, row in surface.iterrows():
        at = medians[medians["experience"] == row["experience"]]
        best = at.loc[at["median"].idxmin()]
        assert row["lowest_median"] == best["median"]  # an observed median, not a prediction
        assert row["lowest_median_max_cases"] == best["max_cases"]
        assert row["lowest_median_max_case_size"] == best["max_case_size"]
        assert row["lowest_median_predicted"] != pytest.approx(row["lowest_median"], abs=1e-9)
    last = surface.iloc[-1]
    assert (f"Observed: the lowest median at experience {last['experience']:g} is max_cases = "
            f"{last['lowest_median_max_cases']:g}") in text
    assert "the best observed design point" not in text
    assert "(predicted)" in text or "predicted)." in text
    summary = text.split("## Summary", 1)[1].split("## Factors", 1)[0]
    assert "observed:" in summary and "predicted by the model:" in summary


# ---------------------------------------------------------------- too small a design


@pytest.fixture(scope="module")
def smoke_like(tmp_path_factory: pytest.TempPathFactory) -> tuple[AnalysisResult, str]:
    """The smoke sweep's shape: 2 max_cases levels × 3 experience levels = 6 medians."""
    root = tmp_path_factory.mktemp("smoke")
    frame = make_trials(5, {"max_cases": [10, 40]},
                        {"Intercept": 115.0, "experience": -13.0, "max_cases": -6.0,
                         "experience^2": 3.0}, experiences=3, learners=2)
    return _run(root, frame)


def test_a_too_small_design_warns_and_skips_degenerate_parts(
    smoke_like: tuple[AnalysisResult, str],
) -> None:
    result, text = smoke_like
    assert "diagnostics" in result.skipped and "diagnostics" not in result.tables
    names = {p.name for p in result.files}
    assert "diagnostics.csv" not in names and "residuals_vs_fitted.png" not in names
    assert "**Warning: the design is too small for this model.**" in text
    assert "1 residual degree(s) of freedom" in text
    curve = result.tables["learning_curve"]
    assert curve[["ci_low", "ci_high", "pi_low", "pi_high"]].isna().all().all()
    assert "breusch" not in text.lower()


def test_curvature_from_two_levels_is_not_estimable_rather_than_absent(
    smoke_like: tuple[AnalysisResult, str],
) -> None:
    _, text = smoke_like
    assert "curvature cannot be estimated for max_cases (2 levels)" in text
    assert "surface has no curvature" not in text
    # The stationary law had empty coefficients ("max_cases′ =  − ·E′").
    assert "′ =  −" not in text and "·E′." not in text
    assert "Stationary point as a function of experience: cannot be computed" in text


# ---------------------------------------------------------------- a static run


@pytest.mark.parametrize("mode", ["fixed", "static"])  # static: trials.csv before the contract
def test_a_static_run_is_said_to_be_static_and_skips_the_learning_parts(
    tmp_path: Path, mode: str
) -> None:
    frame = make_single_run(4, experiences=8)
    frame["mode"] = mode
    frame["n_cases"] = 0
    frame["mean_case_length"] = 0.0
    result, text = _run(tmp_path, frame)
    assert {"profiles", "single_factor"} <= set(result.skipped)
    assert "learning_curve" not in result.tables and "case_profile" not in result.tables
    names = {p.name for p in result.files}
    assert not names & {"learning_curve.png", "case_profile.png", "learning_curve.csv",
                        "case_profile.csv", "single_factor.csv"}
    assert list(result.tables["coefficients"]["term"]) == ["Intercept", "experience"]
    assert "**A static (fixed-gain) run:**" in text
    assert "## Learning profiles" not in text
    assert "drift" in text


def test_static_is_detected_without_a_mode_column_from_an_empty_library() -> None:
    frame = make_single_run(4, experiences=5).drop(columns=["mode"])
    frame["n_cases"] = 0
    assert describe_study(frame, Path("t.csv")).static
    frame["n_cases"] = 3
    assert not describe_study(frame, Path("t.csv")).static


# ---------------------------------------------------------------- escaping


HOSTILE = "<script>alert(1)</script>"


def _table_widths(text: str) -> list[int]:
    """Cell count of each table line (unescaped pipes), grouped per table."""
    widths = []
    for line in text.splitlines():
        if line.startswith("|"):
            widths.append(len(re.findall(r"(?<!\\)\|", line)))
        elif widths and widths[-1] != -1:
            widths.append(-1)
    return widths


def test_hostile_names_are_escaped_in_the_report_and_guarded_in_the_csvs(
    tmp_path: Path,
) -> None:
    frame = make_trials(
        2, {HOSTILE: ["=HYPERLINK(\"http://x\")", "a|b"], "max_cases": [10, 20, 40]},
        {"Intercept": 90.0, "experience": -8.0, "max_cases": -3.0},
        experiences=4, learners=2,
        constants={"world": "<img src=x onerror=alert(1)>", "reward": "x|y"},
    )
    result, text = _run(tmp_path, frame)
    assert "<script>" not in text and "<img" not in text
    assert "&lt;script&gt;" in text
    # Every row of a table has as many cells as its header: no name split a table.
    groups: list[list[int]] = [[]]
    for w in _table_widths(text):
        if w == -1:
            groups.append([])
        else:
            groups[-1].append(w)
    assert all(len(set(g)) <= 1 for g in groups)
    medians = (tmp_path / "report" / "medians.csv").read_text()
    assert "'=HYPERLINK" in medians
    assert not re.search(r"(^|,)=HYPERLINK", medians, flags=re.M)
    assert result.tables["medians"][HOSTILE].str.startswith("=").any()  # tables keep data


def test_csv_guard_leaves_numbers_alone() -> None:
    from sins.analysis.markdown import csv_safe

    frame = pd.DataFrame({"term": ["-x", "+y", "@z", "ok"], "coef": [-1.5, 2.0, 3.0, 4.0]})
    out = csv_safe(frame)
    assert list(out["term"]) == ["'-x", "'+y", "'@z", "ok"]
    assert list(out["coef"]) == [-1.5, 2.0, 3.0, 4.0]


# ---------------------------------------------------------------- the rest of the reading


def test_durbin_watson_has_a_verdict_that_agrees_with_the_lag1_test(tmp_path: Path) -> None:
    result, text = _run(tmp_path, make_study1(1, experiences=8, learners=3))
    diag = result.tables["diagnostics"].set_index("test")
    assert np.isfinite(diag.loc["durbin_watson", "p"])
    dw_sig = diag.loc["durbin_watson", "p"] < 0.05
    r1_sig = diag.loc["lag1_autocorrelation", "p"] < 0.05
    assert dw_sig == r1_sig
    assert "Durbin–Watson and the lag-1 test measure the same correlation" in text


def test_exact_moments_of_the_lag1_statistics_match_simulation() -> None:
    from sins.analysis.diagnostics import _pairs, _quadratic, ratio_moments

    rng = np.random.default_rng(np.random.SeedSequence(7))
    cells = np.repeat(np.arange(3), 5)
    exp = np.tile(np.arange(1, 6), 3).astype(float)
    x = np.column_stack([np.ones(15), exp, exp**2])
    i, j = _pairs(cells, exp)
    resid_maker = np.eye(15) - x @ np.linalg.pinv(x)
    z = rng.normal(size=(4000, 15)) @ resid_maker
    for kind in ("dw", "r1"):
        q = _quadratic(15, i, j, kind)
        mean, sd = ratio_moments(x, q)
        sim = np.einsum("ki,ij,kj->k", z, q.toarray(), z) / np.einsum("ki,ki->k", z, z)
        assert mean == pytest.approx(sim.mean(), abs=4 * sd / np.sqrt(4000))
        assert sd == pytest.approx(sim.std(), rel=0.06)


def test_natural_unit_coefficients_give_the_same_predictions(tmp_path: Path) -> None:
    result, text = _run(tmp_path, make_study1(2, experiences=5, learners=2))
    nat = result.tables["coefficients_natural"].set_index("term")["coef"]
    m = result.tables["medians"]
    pred = np.full(len(m), nat["Intercept"])
    for term, coef in nat.items():
        if term == "Intercept":
            continue
        value = np.ones(len(m))
        for part in str(term).split(":"):
            value *= (m[part[:-2]].to_numpy(float) ** 2 if part.endswith("^2")
                      else m[part].to_numpy(float))
        pred += coef * value
    coefs = result.tables["coefficients"]
    std = result.tables["standardisation"].set_index("factor")
    z = {f: (m[f] - std.loc[f, "mean"]) / std.loc[f, "sd"] for f in std.index}
    fitted = np.full(len(m), coefs.loc[coefs["term"] == "Intercept", "coef"].iloc[0])
    for _, row in coefs[coefs["term"] != "Intercept"].iterrows():
        value = np.ones(len(m))
        for part in row["term"].split(":"):
            value *= z[part[:-2]] ** 2 if part.endswith("^2") else z[part]
        fitted += row["coef"] * value
    np.testing.assert_allclose(pred, fitted, rtol=1e-9)
    assert "coef (natural units)" in text and "s per experience" in text


def test_the_response_and_alpha_are_options(tmp_path: Path) -> None:
    frame = make_study1(2, experiences=5, learners=2)
    result, text = _run(tmp_path, frame,
                        AnalysisOptions(mixed_model=False, response="path_length", alpha=0.1))
    expected = frame.groupby(["max_cases", "max_case_size", "experience"])["path_length"].median()
    got = result.tables["medians"].set_index(["max_cases", "max_case_size", "experience"])
    np.testing.assert_allclose(got["median"].to_numpy(), expected.to_numpy())
    assert "median `path_length`" in text and "Significance level 0.1" in text
    assert " m;" in text  # σ̂ in metres
    with pytest.raises(Exception, match="response must be one of"):
        AnalysisOptions(response="wall_time")


def test_the_summary_leads_the_report(tmp_path: Path) -> None:
    _, text = _run(tmp_path, make_study1(2, experiences=5, learners=2))
    assert text.index("## Summary") < text.index("## Factors")
    summary = text.split("## Summary", 1)[1].split("## Factors", 1)[0]
    assert "With experience the time to goal" in summary and "R² =" in summary


def test_the_summary_numbers_share_one_format_and_counts_stay_whole(tmp_path: Path) -> None:
    """No ``109.300 → 92 s`` and no ``max_case_size = 17.884``: every time in the summary
    has one decimal, and max_cases / max_case_size (whole levels) are whole numbers, a point
    of the model between levels marked ≈."""
    _, text = _run(tmp_path, make_study1(4, experiences=6, learners=2))
    summary = text.split("## Summary", 1)[1].split("## Factors", 1)[0]
    times = re.findall(r"(\d+(?:\.\d+)?) s\b", summary)
    assert times and all(re.fullmatch(r"\d+\.\d", t) for t in times), times
    settings = re.findall(r"max_case(?:s|_size) ([=≈]) (\S+?)[,;)]", text)
    assert settings and all(re.fullmatch(r"-?\d+", v) for _, v in settings), settings
    assert any(sign == "≈" for sign, _ in settings)  # some optimum lies between levels


def test_case_profile_never_pools_max_cases_levels(tmp_path: Path) -> None:
    result, _ = _run(tmp_path, make_study1(2, experiences=4, learners=2))
    profile = result.tables["case_profile"]
    groups = set(profile.loc[profile["panel"] == "all", "group"])
    assert groups == {"max_cases=10", "max_cases=20", "max_cases=40", "max_cases=80"}



def test_a_single_configuration_is_named_by_its_world_not_cell_0() -> None:
    frame = make_trials(3, {}, {"Intercept": 100.0, "experience": -5.0}, experiences=6,
                        learners=4)
    world = str(frame["world"].iloc[0])
    one = run_analysis(describe_study(frame, Path("trials.csv")), FAST)
    assert one.labels["cell"] == f"{world} (the only configuration)"
    many = run_analysis(describe_study(make_study1(2, experiences=5, learners=2),
                                       Path("trials.csv")), FAST)
    assert many.labels["cell"].startswith("cell ")  # several: the best cell, by its levels
