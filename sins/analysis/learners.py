"""Learners compared (issue 28): when a results folder holds several learners
(``trials.csv``'s ``mode``: a sweep over ``learner.kind``), each learner's late trials
against the reference learner's — the league's pairwise table
(:mod:`sins.league.measures`): the Hodges–Lehmann ratio with its interval, Mann–Whitney
p, Holm-corrected across the table, and the verdict those numbers give."""

from __future__ import annotations

import math

import pandas as pd

from sins.league.measures import pairwise

REFERENCE = "sins"
"""The learner the others are compared with, when the folder has it (else the first)."""


def late_levels(experience: pd.Series) -> int:
    """The first experience level counted late: the last third of the levels (at least
    one), as the league's *late* trials are its last ones."""
    levels = sorted(experience.unique())
    return int(levels[len(levels) - max(1, len(levels) // 3)])


def learners_table(trials: pd.DataFrame, response: str = "time") -> pd.DataFrame | None:
    """One row per learner of ``trials`` (``mode``): its late median of ``response``,
    and against the reference learner the ratio, its 95 % interval, p, Holm's p and the
    verdict. ``None`` with fewer than two learners."""
    if "mode" not in trials.columns:
        return None
    modes = [str(m) for m in pd.unique(trials["mode"].astype(str))]
    if len(modes) < 2:
        return None
    reference = REFERENCE if REFERENCE in modes else modes[0]
    first = late_levels(trials["experience"])
    late = trials[trials["experience"] >= first]
    values = {m: late.loc[late["mode"].astype(str) == m, response].to_numpy(float) for m in modes}
    others = [m for m in modes if m != reference]
    results = dict(zip(others, pairwise([(values[reference], values[m]) for m in others]),
                       strict=True))
    rows = []
    for m in [reference, *others]:
        row = {"learner": m, "late_trials": len(values[m]),
               "late_median": float(pd.Series(values[m]).median()), "ratio": math.nan,
               "ratio_lo": math.nan, "ratio_hi": math.nan, "p": math.nan, "p_holm": math.nan,
               "verdict": "reference"}
        if m in results:
            r = results[m]
            lo, hi = r.comparison.ci
            row.update(ratio=r.comparison.ratio, ratio_lo=lo, ratio_hi=hi, p=r.comparison.p,
                       p_holm=r.p_holm, verdict=r.verdict)
        rows.append(row)
    table = pd.DataFrame(rows)
    table.attrs["late_from"] = first
    table.attrs["reference"] = reference
    return table
