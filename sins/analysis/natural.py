"""The fitted model in natural units: coefficients per trial, per case, per unit of a factor.

The model is fitted in standardised factors ``x_f = (V_f − m_f)/s_f`` (paper Table 2's
convention). Substituting and expanding every column gives the same polynomial in the
original ``V_f``; the natural-unit coefficients are a fixed linear map ``T`` of the
standardised ones, so their covariance is ``T Σ Tᵀ``. A natural-unit coefficient of a
lower-order term is the effect at ``V = 0`` (not at the design centre), so only the
highest-order terms read the same way in both scales.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import product

import numpy as np
import pandas as pd
from scipy import stats

from sins.analysis.design import INTERCEPT, Atom, Column
from sins.analysis.ols import OLSFit

NATURAL_COLUMNS = ["term", "coef", "se", "ci_low", "ci_high", "unit"]

Key = tuple[tuple[str, ...], tuple[tuple[str, str], ...]]


def _key(atoms: Sequence[Atom]) -> Key:
    numeric = tuple(sorted(a.factor for a in atoms if a.level is None))
    levels = tuple(sorted((a.factor, a.level) for a in atoms if a.level is not None))
    return numeric, levels


def _name(key: Key) -> str:
    numeric, levels = key
    if not numeric and not levels:
        return INTERCEPT
    parts = [f"{f}[{lv}]" for f, lv in levels]
    counts = {f: numeric.count(f) for f in dict.fromkeys(numeric)}
    parts += [f if k == 1 else f"{f}^{k}" for f, k in counts.items()]
    return ":".join(parts)


def _unit(name: str, response_unit: str) -> str:
    head = response_unit or "count"
    parts = [p for p in name.split(":") if "[" not in p and p != INTERCEPT]
    if not parts:
        return head
    per = "·".join(p[:-2] + "²" if p.endswith("^2") else p for p in parts)
    return f"{head} per {per}"


def natural_map(fit: OLSFit) -> tuple[list[str], list[Key], np.ndarray]:
    """``(names, keys, T)``: natural coefficients are ``T @ fit.beta``.

    ``T`` has one row per monomial in the original factors (named as the model's columns
    where one matches: ``experience``, ``max_cases:experience``, ``max_cases^2``, …) and one
    column per model column.
    """
    spec = fit.spec
    std = spec.standardisation
    columns: list[Column] = list(spec.columns)
    keys: list[Key] = [_key(c.atoms) for c in columns]
    names = {k: c.name for k, c in zip(keys, columns, strict=True)}
    rows: dict[Key, np.ndarray] = {k: np.zeros(len(columns)) for k in keys}
    for j, col in enumerate(columns):
        numeric = [a for a in col.atoms if a.level is None]
        levels = [a for a in col.atoms if a.level is not None]
        # (V − m)/s = V/s − m/s: pick, for each numeric atom, the V part or the constant.
        for picks in product((True, False), repeat=len(numeric)):
            weight = 1.0
            kept: list[Atom] = list(levels)
            for atom, keep in zip(numeric, picks, strict=True):
                s, m = std.sd[atom.factor], std.mean[atom.factor]
                weight *= (1.0 / s) if keep else (-m / s)
                if keep:
                    kept.append(atom)
            k = _key(kept)
            if k not in rows:
                rows[k] = np.zeros(len(columns))
                keys.append(k)
            rows[k][j] += weight
    order = list(dict.fromkeys(keys))
    t = np.stack([rows[k] for k in order])
    return [names.get(k, _name(k)) for k in order], order, t


def natural_coefficients(
    fit: OLSFit, alpha: float = 0.05, response_unit: str = "s"
) -> pd.DataFrame:
    """``coefficients_natural.csv``: ``term, coef, se, ci_low, ci_high, unit``.

    The same fitted polynomial written in original units (response units per unit of each
    factor, e.g. seconds per trial of experience); t-based ``(1 − alpha)`` intervals on the
    fit's residual df. Categorical indicators are unchanged (0/1).
    """
    names, _, t = natural_map(fit)
    coef = t @ fit.beta
    se = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", t, fit.cov, t), 0.0))
    q = float(stats.t.ppf(1 - alpha / 2, fit.df_resid))
    return pd.DataFrame(
        {
            "term": names,
            "coef": coef,
            "se": se,
            "ci_low": coef - q * se,
            "ci_high": coef + q * se,
            "unit": [_unit(n, response_unit) for n in names],
        },
        columns=NATURAL_COLUMNS,
    )
