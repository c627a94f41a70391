"""Response surface: the algebra of stationary points, classification and the box optimum."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sins.analysis.data import Factor
from sins.analysis.design import ModelSpec, Standardisation, second_order_terms
from sins.analysis.surface import (
    FLAT,
    MAXIMUM,
    MINIMUM,
    RIDGE,
    SADDLE,
    QuadraticForm,
    box_minimum,
    canonical,
    classify,
    quadratic_form,
    stationary_law,
)
from sins.analysis.synthetic import PAPER_TABLE2

C = Factor("max_cases", "numeric", "design", (10.0, 20.0, 40.0, 80.0))
S = Factor("max_case_size", "numeric", "design", (5.0, 10.0, 15.0, 20.0))
E = Factor("experience", "numeric", "experience", tuple(float(e) for e in range(1, 31)))
UNIT = Standardisation(
    {"max_cases": 0.0, "max_case_size": 0.0, "experience": 0.0},
    {"max_cases": 1.0, "max_case_size": 1.0, "experience": 1.0},
)
DESIGN = ("max_cases", "max_case_size")


def study1_spec() -> ModelSpec:
    return ModelSpec(second_order_terms([C, S, E]), UNIT, {f.name: f for f in (C, S, E)})


def beta_from(spec: ModelSpec, coefs: dict[str, float]) -> np.ndarray:
    assert set(coefs) <= set(spec.names)
    return np.array([coefs.get(n, 0.0) for n in spec.names])


def surface_coefs(b0: float, g: tuple[float, float], b: np.ndarray,
                  g_e: tuple[float, float] = (0.0, 0.0)) -> dict[str, float]:
    """Coefficients whose surface at E' = e is b0 + (g + e·g_e)·x + xᵀBx."""
    return {
        "Intercept": b0,
        "max_cases": g[0],
        "max_case_size": g[1],
        "max_cases^2": b[0, 0],
        "max_case_size^2": b[1, 1],
        "max_cases:max_case_size": 2 * b[0, 1],
        "max_cases:experience": g_e[0],
        "max_case_size:experience": g_e[1],
    }


@pytest.mark.parametrize(
    ("b", "verdict"),
    [
        (np.array([[2.0, 0.5], [0.5, 1.0]]), MINIMUM),
        (np.array([[-2.0, 0.5], [0.5, -1.0]]), MAXIMUM),
        (np.array([[2.0, 0.5], [0.5, -1.0]]), SADDLE),
        (np.array([[1.0, 1.0], [1.0, 1.0]]) * 2.0 + np.diag([1e-3, 0.0]), RIDGE),
    ],
)
def test_designed_surfaces_have_the_algebraic_stationary_point(b: np.ndarray, verdict: str) -> None:
    spec = study1_spec()
    x_true = np.array([0.4, -0.7])
    g = -2.0 * b @ x_true  # so that ∇f = g + 2Bx vanishes at x_true
    beta = beta_from(spec, surface_coefs(50.0, (g[0], g[1]), b))
    q = quadratic_form(spec, beta, DESIGN, {"experience": 0.3})
    np.testing.assert_allclose(q.B, b, atol=1e-12)
    np.testing.assert_allclose(q.g, g, atol=1e-12)
    can = canonical(q)
    assert can.verdict == verdict
    np.testing.assert_allclose(np.sort(can.eigenvalues), np.sort(np.linalg.eigvalsh(b)))
    if verdict != RIDGE:
        np.testing.assert_allclose(can.stationary, x_true, atol=1e-10)
        np.testing.assert_allclose(q.gradient(can.stationary), 0.0, atol=1e-10)
        expected = 50.0 + g @ x_true + x_true @ b @ x_true
        assert can.value == pytest.approx(expected)
    else:
        # rsm: small eigen-directions are dropped; the point is the ridge point nearest 0.
        lam, vec = np.linalg.eigh(b)
        keep = np.abs(lam) >= 0.1 * np.abs(lam).max()
        u = vec[:, keep]
        np.testing.assert_allclose(can.stationary, -0.5 * u @ ((u.T @ g) / lam[keep]),
                                   atol=1e-10)


def test_classify_edge_cases() -> None:
    assert classify(np.array([0.0, 0.0])) == FLAT
    assert classify(np.array([1e-15, -2e-15]), scale=70.0) == FLAT  # rounding noise
    assert classify(np.array([3.0, 0.2])) == RIDGE  # |0.2| < 0.1·3
    assert classify(np.array([3.0, 0.4])) == MINIMUM
    assert classify(np.array([3.0, 0.2]), ridge_tol=0.05) == MINIMUM
    assert classify(np.array([-3.0, 0.4])) == SADDLE


def test_paper_table2_is_a_saddle_and_eq3_is_misprinted() -> None:
    """docs/design.md, *Analysis*: with Table 2 the stationary point is a saddle, not a minimum."""
    spec = study1_spec()
    beta = beta_from(spec, PAPER_TABLE2)
    q = quadratic_form(spec, beta, DESIGN, {"experience": 0.52})
    bcc, bss, bcs = 2.99, -0.95, 0.74
    np.testing.assert_allclose(q.B, [[bcc, bcs / 2], [bcs / 2, bss]])
    can = canonical(q)
    assert can.verdict == SADDLE
    assert can.eigenvalues[0] > 0 > can.eigenvalues[1]
    np.testing.assert_allclose(
        can.eigenvalues, [1.02 + np.hypot(1.97, 0.37), 1.02 - np.hypot(1.97, 0.37)]
    )

    law = stationary_law(spec, beta, DESIGN, {}, UNIT).set_index("factor")
    bc, bs, bce, bse = -5.79, 1.97, -4.32, -0.91
    den = bcs**2 - 4 * bcc * bss
    # Eq. 2 is right: C' = 0.80 + 0.75 E'.
    assert law.at["max_cases", "intercept_std"] == pytest.approx(
        (2 * bss * bc - bcs * bs) / den)
    assert law.at["max_cases", "intercept_std"] == pytest.approx(0.80, abs=0.005)
    assert law.at["max_cases", "slope_std"] == pytest.approx(0.75, abs=0.005)
    # Eq. 3 must have β_CC (not β_SS) in its numerator; the printed 0.05 + 0.41 E' is wrong.
    assert law.at["max_case_size", "intercept_std"] == pytest.approx(
        (2 * bcc * bs - bcs * bc) / den)
    assert law.at["max_case_size", "slope_std"] == pytest.approx(
        (2 * bcc * bse - bcs * bce) / den)
    assert abs(law.at["max_case_size", "intercept_std"] - 0.05) > 1.0
    assert abs(law.at["max_case_size", "slope_std"] - 0.41) > 0.5


def test_stationary_point_moves_linearly_with_experience() -> None:
    spec = study1_spec()
    beta = beta_from(spec, PAPER_TABLE2)
    law = stationary_law(spec, beta, DESIGN, {}, UNIT)
    for e in (-1.5, 0.0, 0.52, 1.7):
        xs = canonical(quadratic_form(spec, beta, DESIGN, {"experience": e})).stationary
        np.testing.assert_allclose(xs, law["intercept_std"] + law["slope_std"] * e, atol=1e-10)


def test_stationary_law_in_original_units() -> None:
    std = Standardisation(
        {"max_cases": 37.5, "max_case_size": 12.5, "experience": 15.5},
        {"max_cases": 26.8, "max_case_size": 5.6, "experience": 8.66},
    )
    spec = ModelSpec(second_order_terms([C, S, E]), std, {f.name: f for f in (C, S, E)})
    beta = beta_from(spec, PAPER_TABLE2)
    law = stationary_law(spec, beta, DESIGN, {}, std)
    for e in (1.0, 20.0):
        ez = (e - 15.5) / 8.66
        xs = canonical(quadratic_form(spec, beta, DESIGN, {"experience": ez})).stationary
        orig = std.original("max_cases", xs[0])
        row = law[law["factor"] == "max_cases"].iloc[0]
        assert row["intercept"] + row["slope"] * e == pytest.approx(float(orig))


def grid_min(q: QuadraticForm, lower: np.ndarray, upper: np.ndarray, n: int = 401) -> float:
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(lower, upper, strict=True)]
    # every point of the grid (product(*axes), without building n**d tuples in Python)
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    return float(q.value(pts).min())


@settings(max_examples=60, deadline=None, database=None)
@given(
    st.lists(st.floats(-3, 3, allow_nan=False), min_size=6, max_size=6),
    st.floats(-2, 0, allow_nan=False),
    st.floats(0.1, 2, allow_nan=False),
)
def test_box_minimum_is_never_beaten_by_a_grid(vals: list[float], lo: float, width: float) -> None:
    b = np.array([[vals[0], vals[1]], [vals[1], vals[2]]])
    q = QuadraticForm(DESIGN, vals[3], np.array(vals[4:6]), b)
    lower = np.array([lo, lo - 0.3])
    upper = lower + width
    x, f = box_minimum(q, lower, upper)
    assert np.all(x >= lower - 1e-9) and np.all(x <= upper + 1e-9)
    assert f == pytest.approx(float(q.value(x)))
    assert f <= grid_min(q, lower, upper, 101) + 1e-9
    # and the grid gets arbitrarily close to it
    assert grid_min(q, lower, upper, 401) - f < 1e-3 * max(1.0, float(np.abs(vals).max())) * width


def test_box_minimum_of_interior_minimum_is_the_stationary_point() -> None:
    b = np.array([[2.0, 0.3], [0.3, 1.0]])
    x_true = np.array([0.2, -0.1])
    q = QuadraticForm(DESIGN, 1.0, -2 * b @ x_true, b)
    x, _ = box_minimum(q, np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(x, x_true, atol=1e-12)


def test_three_design_factors() -> None:
    rng = np.random.default_rng(4)
    a = rng.normal(size=(3, 3))
    b = a @ a.T + np.eye(3)  # positive definite
    x_true = np.array([0.3, -0.2, 0.5])
    q = QuadraticForm(("a", "b", "c"), 0.0, -2 * b @ x_true, b)
    can = canonical(q)
    assert can.verdict == MINIMUM
    np.testing.assert_allclose(can.stationary, x_true, atol=1e-10)
    x, _ = box_minimum(q, -np.ones(3), np.ones(3))
    np.testing.assert_allclose(x, x_true, atol=1e-10)
