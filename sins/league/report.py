"""The league's ``report.md``: per family, each arm's early and late trials with their
intervals, each arm against the reference with its verdict, and the headroom."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pandas as pd

from sins import __version__
from sins.analysis.markdown import fmt_p, text
from sins.league.measures import ALPHA, BOOTSTRAP
from sins.league.suite import Suite


def _s(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.1f}"


def _interval(lo: float, hi: float, worlds: int, unit: str = " s") -> str:
    if worlds < 2:
        return "(one world)"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    return f"[{lo:.1f}, {hi:.1f}]{unit}"


def _ratio(row: pd.Series) -> str:
    if not math.isfinite(row["ratio"]):
        return ""
    lo, hi = row["ratio_lo"], row["ratio_hi"]
    ends = [("∞" if math.isinf(x) else f"{x:.3f}") for x in (lo, hi)]
    return f"{row['ratio']:.3f} [{ends[0]}, {ends[1]}]"


def _share(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.0%}"


BARN_BASELINE = "success 0.85–0.88, score 0.158–0.169"
"""The BARN challenge's move_base + DWA baseline (max_vel_x 0.5 m/s) over its 50 test
worlds × 10 runs (the challenge's published figures)."""


def _barn_lines(rows: pd.DataFrame) -> list[str]:
    lines = [
        "The BARN challenge's protocol on these worlds: a success reaches the goal (within "
        "the world's goal tolerance) in time *with no collision*; one run's score is "
        "success × OT / clip(AT, 2·OT, 8·OT), OT the optimal time of the world's grid path "
        "at 2 m/s (computed from its cylinders: a lower bound of the challenge's, so a score "
        "here is at most the challenge's). The challenge's move_base + DWA baseline, on its "
        f"own 50 test worlds: {BARN_BASELINE}.",
        "",
        "| arm | success (late, BARN) | mean score (late) |",
        "|---|---:|---:|",
    ]
    for _, row in rows.iterrows():
        lines.append(f"| {text(row['arm'])} | {row['barn_success']:.2f} | "
                     f"{row['barn_score']:.3f} |")
    return [*lines, ""]


def report_markdown(suite: Suite, table: pd.DataFrame, figures: list[Path]) -> str:
    """The report of ``table`` (:func:`sins.league.compare.league_table`)."""
    late_first = suite.trials - suite.late + 1
    lines = [
        "# League",
        "",
        f"sins {__version__}; `sins compare {text(suite.source.name)}"
        f"{' --quick' if suite.quick else ''}`; written "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        f"{len(suite.arms)} arms × {len(suite.families)} families (and, where a family has "
        "development worlds and the suite a `headroom`, the two found offline there); in "
        "each family every arm "
        f"runs {suite.learners} learner(s) per judging world × {suite.trials} trials. "
        f"*Early* is trials 1–{suite.early}, *late* trials {late_first}–{suite.trials}. "
        "A trial that misses the goal counts the time limit. Medians and success rates pool "
        f"worlds and learners; their 95 % intervals resample the worlds ({BOOTSTRAP} "
        "bootstrap resamples). Each arm's late trials are compared with the reference's "
        f"(**{text(suite.reference)}**): the Hodges–Lehmann ratio of times with its 95 % "
        "interval (below 1: faster) and the Mann–Whitney p, Holm-corrected across the whole "
        f"table; the verdict is *faster* or *slower* when the corrected p is below {ALPHA} "
        "and *no difference* otherwise.",
        "",
    ]
    for family in suite.families:
        rows = table[table["family"] == family.name]
        worlds = ", ".join(text(w.name) for w in family.judging)
        lines += [
            f"## {text(family.name)}",
            "",
            f"Judging worlds: {worlds}; time limit {family.time_limit:g} s.",
            "",
            "| arm | learner | early median | late median | late 95 % | late success "
            "| vs reference (HL ratio, 95 %) | p (Holm) | verdict | vs fixed | headroom |",
            "|---|---|---:|---:|---|---:|---|---:|---|---:|---:|",
        ]
        for _, row in rows.iterrows():
            verdict = "—" if row["verdict"] == "reference" else row["verdict"]
            vs_fixed = "" if not math.isfinite(row["vs_fixed"]) else f"{row['vs_fixed']:.3f}"
            spread = _interval(row["late_lo"], row["late_hi"], row["worlds"])
            lines.append(
                f"| {text(row['arm'])} | {text(row['learner'])} | {_s(row['early_median'])} s "
                f"| {_s(row['late_median'])} s | {spread} "
                f"| {row['late_success']:.0%} | {_ratio(row)} | {fmt_p(row['p_holm'])} "
                f"| {verdict} | {vs_fixed} | {_share(row['headroom_share'])} |"
            )
        lines.append("")
        if rows["barn_score"].notna().any():
            lines += _barn_lines(rows)
    lines += [
        "*vs fixed*: the late median relative to the fixed gains' (the best fixed gains "
        "found offline, a `tuned` arm, else the `fixed` arm). *headroom*: the share of "
        "the gap between the `fixed` arm (the starting gains) and the best found offline "
        "(the faster late of the `tuned` and `policy` arms: the best fixed gains and the "
        "best situation-dependent policy) that the arm's late median closes (1: the best's "
        "time; 0: the start's), shown where there is a gap to share — the best's late "
        "trials faster than the start's by the Mann–Whitney test at "
        f"{ALPHA} — and blank otherwise. The offline arms keep no memory between trials: "
        "an arm that does (SINS and Learning Momentum keep the dead ends of their trials) "
        "can pass them, a share above 1.",
        "",
    ]
    for figure in figures:
        lines += [f"![{text(figure.stem)}]({figure.name})", ""]
    return "\n".join(lines)
