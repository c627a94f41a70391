"""Synthetic ``trials.csv`` data from known models, for tests and benchmarks.

The truth is a polynomial in *standardised* factors with the analysis' own convention
(mean and ``ddof=1`` sd over the balanced grid of cells × experience levels), so on a
balanced design the analysis should recover the given coefficients, named as in
``coefficients.csv``. Per-trial noise is Gaussian; an optional random intercept per
learner makes the trials of one learner dependent. Randomness comes only from ``seed``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from itertools import product

import numpy as np
import pandas as pd

from sins.paper import table2

#: Paper Table 2 (5.3), in this package's term names (from ``sins/paper.yaml``).
PAPER_TABLE2: dict[str, float] = table2()

#: A study-2 truth: high-level + stochastic is best, no representation × adaptation effect.
STUDY2_TRUTH: dict[str, float] = {
    "Intercept": 70.0,
    "experience": -12.0,
    "experience^2": 2.5,
    "representation[low]": 9.0,
    "adaptation[stochastic]": -4.0,
    "representation[low]:experience": 2.0,
    "adaptation[stochastic]:experience": 1.5,
}


def grid_standardisation(
    levels: Mapping[str, Sequence[object]],
) -> dict[str, tuple[float, float]]:
    """Mean and ``ddof=1`` sd of each numeric factor over the full grid of ``levels``.

    The grid is every combination of all factors' levels (categorical ones replicate the
    numeric ones), as the analysis' medians table would hold one row per combination.
    Factors with one level get ``(value, 1.0)`` (their standardised value is 0).
    """
    grid = list(product(*levels.values()))
    out = {}
    for j, name in enumerate(levels):
        if not all(isinstance(v, int | float) for v in levels[name]):
            continue
        col = np.array([row[j] for row in grid], dtype=float)
        sd = float(col.std(ddof=1)) if col.size > 1 else 0.0
        out[name] = (float(col.mean()), sd if sd > 0 else 1.0)
    return out


def evaluate(
    coefficients: Mapping[str, float],
    values: Mapping[str, np.ndarray],
    std: Mapping[str, tuple[float, float]],
) -> np.ndarray:
    """The polynomial ``coefficients`` at ``values`` (original units, standardised by ``std``).

    A term name is ``a``, ``a:b``, ``a^2`` or ``Intercept``; ``a[level]`` is an indicator of
    a categorical value.
    """
    n = len(next(iter(values.values())))
    out = np.zeros(n)

    def atom(name: str) -> np.ndarray:
        if name.endswith("]") and "[" in name:
            factor, level = name[:-1].split("[", 1)
            return (np.asarray(values[factor]).astype(str) == level).astype(float)
        m, s = std[name]
        return (np.asarray(values[name], dtype=float) - m) / s

    for term, coef in coefficients.items():
        if term == "Intercept":
            out += coef
            continue
        col = np.ones(n)
        for part in term.split(":"):
            if part.endswith("^2"):
                col = col * atom(part[:-2]) ** 2
            else:
                col = col * atom(part)
        out += coef * col
    return out


def _measurements(
    frame: pd.DataFrame, rng: np.random.Generator, time_limit: float | None
) -> pd.DataFrame:
    if time_limit is not None:
        frame["reached"] = frame["time"] < time_limit
        frame["time"] = np.minimum(frame["time"], time_limit)
    else:
        frame["reached"] = True
    e = frame["experience"].to_numpy(dtype=float)
    n = len(frame)
    cmax = frame["max_cases"].to_numpy(dtype=float)
    smax = frame["max_case_size"].to_numpy(dtype=float)
    frame["collisions"] = rng.poisson(np.maximum(0.5, 6.0 / np.sqrt(e)), n)
    frame["virtual_collisions"] = rng.poisson(np.maximum(1.0, 40.0 / np.sqrt(e)), n)
    frame["path_length"] = frame["time"] * rng.uniform(0.3, 0.45, n)
    frame["steps"] = np.round(frame["time"] * 10).astype(np.int64)
    growth = 1.0 - np.exp(-e / 6.0)
    frame["n_cases"] = np.minimum(cmax, np.round(cmax * growth * rng.uniform(0.5, 0.9, n)))
    frame["n_cases"] = frame["n_cases"].astype(np.int64)
    frame["mean_case_length"] = 2.0 + (smax - 2.0) * growth * rng.uniform(0.3, 0.7, n)
    frame["trial"] = frame["experience"]
    frame["wall_time"] = np.round(frame["steps"] * rng.uniform(1e-4, 2e-4, n), 4)
    return frame


COLUMNS = [
    "learner", "trial", "experience", "seed", "time", "reached", "collisions",
    "virtual_collisions", "path_length", "steps", "n_cases", "mean_case_length", "mode",
    "max_cases", "max_case_size", "representation", "adaptation", "reward", "world", "clutter",
    "wall_time",
]
"""Columns of the generated trials: ``sins run``'s ``trials.csv`` columns plus ``learner``."""


def make_trials(
    seed: int,
    levels: Mapping[str, Sequence[object]],
    coefficients: Mapping[str, float],
    *,
    experiences: int = 30,
    learners: int = 5,
    noise_sd: float = 14.0,
    learner_sd: float = 0.0,
    time_limit: float | None = None,
    constants: Mapping[str, object] | None = None,
) -> pd.DataFrame:
    """Per-trial rows for every combination of ``levels`` × learners × experience 1..N.

    ``time = truth + learner effect + noise`` with ``truth`` = :func:`evaluate` of
    ``coefficients`` (numeric factors standardised over the cell × experience grid),
    learner effects ``N(0, learner_sd²)`` and noise ``N(0, noise_sd²)``. ``constants``
    fills the configuration columns that do not vary. Columns: :data:`COLUMNS`, then any
    factor of ``levels`` that is not among them.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    base: dict[str, object] = {
        "mode": "sins",
        "max_cases": 40,
        "max_case_size": 10,
        "representation": "high",
        "adaptation": "stochastic",
        "reward": "external",
        "world": "synthetic",
        "clutter": 0.15,
    }
    base.update(constants or {})
    names = list(levels)
    cells = list(product(*levels.values()))
    rows = []
    for cell in cells:
        for learner in range(learners):
            for e in range(1, experiences + 1):
                row = dict(base)
                row.update(dict(zip(names, cell, strict=True)))
                row["learner"] = learner
                row["experience"] = e
                rows.append(row)
    frame = pd.DataFrame(rows)
    grid: dict[str, Sequence[object]] = dict(levels)
    grid["experience"] = list(range(1, experiences + 1))
    std = grid_standardisation(grid)
    truth = evaluate(coefficients, {c: frame[c].to_numpy() for c in frame.columns}, std)
    effects = rng.normal(0.0, learner_sd, (len(cells), learners)) if learner_sd > 0 else None
    noise = rng.normal(0.0, noise_sd, len(frame))
    time = truth + noise
    if effects is not None:
        cell_idx = np.repeat(np.arange(len(cells)), learners * experiences)
        learner_idx = frame["learner"].to_numpy()
        time = time + effects[cell_idx, learner_idx]
    frame["time"] = time
    frame["seed"] = seed * 1000 + frame["learner"]
    frame = _measurements(frame, rng, time_limit)
    return frame[COLUMNS + [c for c in levels if c not in COLUMNS]]


def make_study1(
    seed: int,
    *,
    max_cases: Sequence[int] = (10, 20, 40, 80),
    max_case_size: Sequence[int] = (5, 10, 15, 20),
    experiences: int = 30,
    learners: int = 5,
    coefficients: Mapping[str, float] | None = None,
    noise_sd: float = 14.0,
    learner_sd: float = 0.0,
    time_limit: float | None = None,
    world: str = "synthetic-15",
    clutter: float = 0.15,
) -> pd.DataFrame:
    """A study-1 shaped sweep (paper 5.2): ``max_cases × max_case_size × experience``.

    The truth defaults to paper Table 2 (:data:`PAPER_TABLE2`); per-trial noise sd 14 s
    gives medians of 5 learners a residual sd close to the paper's σ̂ = 7.37.
    """
    return make_trials(
        seed,
        {"max_cases": list(max_cases), "max_case_size": list(max_case_size)},
        PAPER_TABLE2 if coefficients is None else coefficients,
        experiences=experiences,
        learners=learners,
        noise_sd=noise_sd,
        learner_sd=learner_sd,
        time_limit=time_limit,
        constants={"world": world, "clutter": clutter},
    )


def make_study2(
    seed: int,
    *,
    experiences: int = 30,
    learners: int = 5,
    coefficients: Mapping[str, float] | None = None,
    noise_sd: float = 10.0,
    learner_sd: float = 0.0,
) -> pd.DataFrame:
    """A study-2 shaped sweep (paper 5.7): ``representation × adaptation × experience``."""
    return make_trials(
        seed,
        {"representation": ["high", "low"], "adaptation": ["select-best", "stochastic"]},
        STUDY2_TRUTH if coefficients is None else coefficients,
        experiences=experiences,
        learners=learners,
        noise_sd=noise_sd,
        learner_sd=learner_sd,
    )


def make_single_run(
    seed: int,
    *,
    experiences: int = 20,
    coefficients: Mapping[str, float] | None = None,
    noise_sd: float = 8.0,
    learner_column: bool = False,
) -> pd.DataFrame:
    """A plain ``sins run``: one learner, one configuration; no ``learner`` column by default."""
    truth = {"Intercept": 80.2, "experience": -2.86, "experience^2": 2.53}
    frame = make_trials(
        seed, {}, truth if coefficients is None else coefficients,
        experiences=experiences, learners=1, noise_sd=noise_sd,
    )
    return frame if learner_column else frame.drop(columns=["learner"])
