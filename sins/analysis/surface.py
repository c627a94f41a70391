"""Response-surface analysis (paper 5.3–5.4): stationary point, canonical form, constrained optimum.

With everything but the numeric *design* factors ``x`` held fixed (experience ``E'``,
categorical levels, domain factors), a second-order model is a quadratic in the
standardised ``x``::

    f(x) = b0 + gᵀx + xᵀBx,   B_ii = β_ii,  B_ij = β_ij / 2,

where ``g`` collects the first-order coefficients plus every ``x_i:z`` interaction times the
fixed value of ``z`` — this is how the optimum moves with experience. The gradient
``g + 2Bx`` vanishes at ``x* = −½ B⁻¹ g``; the Hessian is ``2B``. Following
``rsm::canonical``, the eigenvalues reported are those of ``B``, and an eigenvalue with
``|λ| < ridge_tol · max|λ|`` counts as zero: the point is then a *ridge* and ``x*`` is the
stationary point on the ridge nearest the design centre (``B``'s pseudo-inverse over the
remaining eigenvectors). Otherwise all ``λ > 0`` is a *minimum*, all ``λ < 0`` a *maximum*,
mixed signs a *saddle*.

The paper's Eq. 2–3 are not used (docs/design.md, *Analysis*: Eq. 3's numerator is
misprinted and the point is a saddle, not a minimum).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import product

import numpy as np
import pandas as pd

from sins.analysis.design import Column, ModelSpec, Standardisation

Verdict = str
MINIMUM, MAXIMUM, SADDLE, RIDGE, FLAT = "minimum", "maximum", "saddle", "ridge", "flat"


@dataclass(frozen=True)
class QuadraticForm:
    """``f(x) = b0 + gᵀx + xᵀBx`` over the standardised design factors ``factors``."""

    factors: tuple[str, ...]
    b0: float
    g: np.ndarray
    B: np.ndarray

    def value(self, x: np.ndarray) -> np.ndarray:
        """``f`` at points ``x`` of shape ``(..., d)``."""
        x = np.asarray(x, dtype=float)
        return self.b0 + x @ self.g + np.einsum("...i,ij,...j->...", x, self.B, x)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """``∇f = g + 2Bx`` at ``x`` (shape ``(d,)``)."""
        return self.g + 2.0 * self.B @ np.asarray(x, dtype=float)


def _context_value(col: Column, design: Sequence[str], context: Mapping[str, float | str]) -> float:
    value = 1.0
    for atom in col.atoms:
        if atom.factor in design:
            continue
        fixed = context.get(atom.factor)
        if fixed is None:
            raise KeyError(f"no fixed value for factor '{atom.factor}'")
        if atom.level is None:
            value *= float(fixed)
        else:
            value *= 1.0 if str(fixed) == atom.level else 0.0
    return value


def quadratic_form(
    spec: ModelSpec,
    beta: np.ndarray,
    design: Sequence[str],
    context: Mapping[str, float | str],
) -> QuadraticForm:
    """The model's quadratic in the ``design`` factors at fixed ``context``.

    ``context`` maps every other factor in the model to its fixed value: standardised for
    numeric factors, a level name for categorical ones. Raises ``ValueError`` for a column
    of degree > 2 in the design factors.
    """
    d = len(design)
    pos = {name: i for i, name in enumerate(design)}
    b0 = 0.0
    g = np.zeros(d)
    b = np.zeros((d, d))
    for col, coef in zip(spec.columns, beta, strict=True):
        c = float(coef) * _context_value(col, design, context)
        if c == 0.0:
            continue
        inside = [pos[a.factor] for a in col.atoms if a.factor in pos]
        if len(inside) == 0:
            b0 += c
        elif len(inside) == 1:
            g[inside[0]] += c
        elif len(inside) == 2:
            i, j = inside
            if i == j:
                b[i, i] += c
            else:
                b[i, j] += c / 2.0
                b[j, i] += c / 2.0
        else:
            raise ValueError(f"column {col.name} is of degree {len(inside)} in the design factors")
    return QuadraticForm(tuple(design), b0, g, b)


FLAT_TOL = 1e-10


def classify(eigenvalues: np.ndarray, ridge_tol: float = 0.1, scale: float = 1.0) -> Verdict:
    """``minimum`` / ``maximum`` / ``saddle`` / ``ridge``, or ``flat`` when ``B ≈ 0``.

    ``flat``: every eigenvalue is below ``1e-10 · scale`` (rounding noise for a response of
    magnitude ``scale``).
    """
    lam = np.asarray(eigenvalues, dtype=float)
    top = float(np.max(np.abs(lam))) if lam.size else 0.0
    if top <= FLAT_TOL * scale:
        return FLAT
    if np.any(np.abs(lam) < ridge_tol * top):
        return RIDGE
    if np.all(lam > 0):
        return MINIMUM
    if np.all(lam < 0):
        return MAXIMUM
    return SADDLE


@dataclass(frozen=True)
class Canonical:
    """Canonical analysis of a :class:`QuadraticForm`.

    ``eigenvalues`` (of ``B``) are in decreasing order with matching ``eigenvectors``
    columns, as R's ``eigen``. ``stationary`` is ``x*`` in standardised units (NaN when
    ``B = 0``) and ``value`` is ``f(x*)``.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    verdict: Verdict
    stationary: np.ndarray
    value: float


def canonical(q: QuadraticForm, ridge_tol: float = 0.1) -> Canonical:
    """Eigen-decompose ``B``, classify, and solve for the (``rsm``-style) stationary point.

    For a ``flat`` form (no curvature) the stationary point is undefined (NaN).
    """
    lam, vec = np.linalg.eigh(q.B)
    order = np.argsort(lam)[::-1]
    lam, vec = lam[order], vec[:, order]
    scale = max(1.0, abs(q.b0), float(np.max(np.abs(q.g))) if q.g.size else 0.0)
    verdict = classify(lam, ridge_tol, scale)
    if verdict == FLAT:
        xs = np.full(len(q.factors), np.nan)
        return Canonical(lam, vec, verdict, xs, float("nan"))
    active = np.abs(lam) >= ridge_tol * float(np.max(np.abs(lam)))
    u = vec[:, active]
    xs = -0.5 * u @ ((u.T @ q.g) / lam[active])
    return Canonical(lam, vec, verdict, xs, float(q.value(xs)))


def box_minimum(
    q: QuadraticForm, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, float]:
    """The exact minimum of ``q`` over the box ``lower ≤ x ≤ upper`` (standardised units).

    The minimum of a quadratic over a box lies in the relative interior of some face,
    where the gradient along the face vanishes; every face (each coordinate free, at its
    lower or at its upper bound: ``3^d`` of them) is solved and the best feasible point
    is kept. Works for any ``B`` (definite or not).
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    d = lower.size
    best_x = lower.copy()
    best_f = float(q.value(best_x))
    span = np.maximum(upper - lower, 1.0)
    for pattern in product((0, 1, 2), repeat=d):
        x = np.where(np.array(pattern) == 1, lower, upper).astype(float)
        free = np.array(pattern) == 0
        if free.any():
            bff = q.B[np.ix_(free, free)]
            rhs = q.g[free] + 2.0 * q.B[np.ix_(free, ~free)] @ x[~free]
            lam = np.abs(np.linalg.eigvalsh(bff))
            if lam.min() <= 1e-12 * max(1.0, float(lam.max())):
                continue  # flat along the face: its minimum lies on a smaller face
            x[free] = np.linalg.solve(2.0 * bff, -rhs)
            slack = 1e-9 * span[free]
            if np.any(x[free] < lower[free] - slack) or np.any(x[free] > upper[free] + slack):
                continue
            x = np.clip(x, lower, upper)
        f = float(q.value(x))
        if f < best_f:
            best_x, best_f = x, f
    return best_x, best_f


def grid_minimum(q: QuadraticForm, levels: Sequence[np.ndarray]) -> tuple[np.ndarray, float]:
    """The best of the observed design points (all combinations of each factor's levels)."""
    grid = np.array(list(product(*[np.asarray(v, dtype=float) for v in levels])))
    values = q.value(grid)
    i = int(np.argmin(values))
    return grid[i], float(values[i])


@dataclass(frozen=True)
class SurfacePoint:
    """One solved context: the quadratic, its canonical form and the constrained optimum.

    Positions (``best``, ``best_observed``, ``lower``, ``upper``) are in standardised units.
    """

    experience: float
    context: dict[str, float | str]
    label: str
    form: QuadraticForm
    canon: Canonical
    inside: bool
    best: np.ndarray
    best_value: float
    best_observed: np.ndarray
    best_observed_value: float
    lower: np.ndarray
    upper: np.ndarray

    @property
    def best_on_boundary(self) -> bool:
        """Whether the constrained optimum touches a face of the design region."""
        tol = 1e-9 * np.maximum(self.upper - self.lower, 1.0)
        return bool(
            np.any(self.best <= self.lower + tol) or np.any(self.best >= self.upper - tol)
        )


def solve_point(
    spec: ModelSpec,
    beta: np.ndarray,
    design: Sequence[str],
    context: Mapping[str, float | str],
    experience: float,
    label: str,
    lower: np.ndarray,
    upper: np.ndarray,
    levels: Sequence[np.ndarray],
    ridge_tol: float = 0.1,
) -> SurfacePoint:
    """Quadratic, canonical analysis, inside-region flag, box optimum and best observed point.

    ``lower``/``upper`` bound the design region and ``levels`` are each factor's observed
    levels, all standardised; ``experience`` (original units) and ``label`` describe the
    context for the tables.
    """
    q = quadratic_form(spec, beta, design, context)
    can = canonical(q, ridge_tol)
    tol = 1e-9
    inside = bool(
        np.all(np.isfinite(can.stationary))
        and np.all(can.stationary >= lower - tol)
        and np.all(can.stationary <= upper + tol)
    )
    best, best_value = box_minimum(q, lower, upper)
    observed, observed_value = grid_minimum(q, levels)
    return SurfacePoint(
        experience, dict(context), label, q, can, inside, best, best_value, observed,
        observed_value, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float),
    )


def surface_table(points: Sequence[SurfacePoint], std: Standardisation) -> pd.DataFrame:
    """``surface.csv``: one row per solved context (columns documented in docs/analysis.md)."""
    rows = []
    for pt in points:
        row: dict[str, object] = {
            "experience": pt.experience,
            "experience_std": pt.context.get("experience", float("nan")),
            "context": pt.label,
        }
        factors = pt.form.factors
        for i, f in enumerate(factors):
            row[f"stationary_{f}_std"] = float(pt.canon.stationary[i])
            row[f"stationary_{f}"] = float(std.original(f, pt.canon.stationary[i]))
        row["predicted_at_stationary"] = pt.canon.value
        for i, lam in enumerate(pt.canon.eigenvalues, start=1):
            row[f"eigen_{i}"] = float(lam)
        row["verdict"] = pt.canon.verdict
        row["inside"] = pt.inside
        for i, f in enumerate(factors):
            row[f"best_{f}_std"] = float(pt.best[i])
            row[f"best_{f}"] = float(std.original(f, pt.best[i]))
        row["best_predicted"] = pt.best_value
        row["best_on_boundary"] = pt.best_on_boundary
        for i, f in enumerate(factors):
            row[f"best_observed_{f}"] = float(std.original(f, pt.best_observed[i]))
        row["best_observed_predicted"] = pt.best_observed_value
        rows.append(row)
    return pd.DataFrame(rows)


def stationary_law(
    spec: ModelSpec,
    beta: np.ndarray,
    design: Sequence[str],
    context: Mapping[str, float | str],
    std: Standardisation,
    ridge_tol: float = 0.1,
) -> pd.DataFrame:
    """The stationary point as a line in experience: ``x*_f' = intercept + slope · E'``.

    In a second-order model ``B`` does not depend on experience and ``g`` is linear in it,
    so ``x*`` is exactly linear in ``E'`` — the corrected form of the paper's Eq. 2–3.
    Columns: ``factor, intercept_std, slope_std, intercept, slope`` (the last two in
    original units per trial of experience).
    """
    at = []
    for e in (0.0, 1.0):
        ctx = dict(context)
        ctx["experience"] = e
        at.append(canonical(quadratic_form(spec, beta, design, ctx), ridge_tol).stationary)
    a, b = at[0], at[1] - at[0]
    me, se = std.mean["experience"], std.sd["experience"]
    rows = []
    for i, f in enumerate(design):
        mf, sf = std.mean[f], std.sd[f]
        rows.append(
            {
                "factor": f,
                "intercept_std": float(a[i]),
                "slope_std": float(b[i]),
                "intercept": float(mf + sf * (a[i] - b[i] * me / se)),
                "slope": float(sf * b[i] / se),
            }
        )
    return pd.DataFrame(rows)


def contour_grid(
    q: QuadraticForm, lower: np.ndarray, upper: np.ndarray, std: Standardisation, n: int = 81
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Predicted values over the first two design factors (others at the centre, 0).

    Returns ``(u, v, z)``: original-unit axes of length ``n`` and ``z`` of shape ``(n, n)``
    with ``z[j, i] = f(u_i, v_j)``.
    """
    a = np.linspace(lower[0], upper[0], n)
    b = np.linspace(lower[1], upper[1], n)
    aa, bb = np.meshgrid(a, b)
    pts = np.zeros((n, n, len(q.factors)))
    pts[..., 0] = aa
    pts[..., 1] = bb
    z = q.value(pts)
    return std.original(q.factors[0], a), std.original(q.factors[1], b), z
