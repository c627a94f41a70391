"""``make bench-learning``: does experience pay? Results in ``benchmarks/learning.md``.

The protocol of the learning issue, on worlds nothing was tuned on:

* **Fixed gains, grid-tuned** on ``worlds/clutter15.yaml`` (seed 7): the best of a
  72-point grid by the median of 3 trials. The evaluation worlds never see the search.
* **Evaluation** on the ``test`` set of :mod:`benchmarks.learnlab` (four generated 15 %
  worlds, seeds 101–104, not shipped, never used while designing the learner): every arm
  runs ``learners`` independent learners × 30 trials in each world, each learner from an
  empty library; medians are pooled over all worlds and learners.
* **Dense, narrow-gap worlds** (the ``narrow`` set: 20 % clutter, seeds 301–304, whose
  gaps the generator narrowed to 0.81–1.0 m, close to the robot's 0.68 m width): success
  rate at trial 1 against trials 6–10.

Arms: the default configuration, the paper's (``--config paper``), the previous default
(the paper's three schemas, no stuck outcome: before the traps work), the default started
from the tuned gains ("do no harm"), the default with its library reset at every trial
(adaptation only) and frozen after 10 trials (retrieval only), and the two fixed
navigators. Every learner has its own seed (arm, world, learner), so results do not
depend on the worker count.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy import stats

from benchmarks.learnlab import (
    CACHE_HITS,
    DEFAULT_GAINS,
    GRID,
    TUNING_WORLD,
    WORLD_SETS,
    Arm,
    ArmResult,
    grid_tune,
    run_arm,
    world_set,
)
from sins import __version__
from sins.agent.params import PARAM_NAMES
from sins.fileio import atomic_write_text
from sins.sim.world import World, load_world

ROOT = Path(__file__).resolve().parent.parent
TRIALS = 30
NARROW_TRIALS = 10

PAPER = {"preset": "paper"}
CAUTIOUS = {"preset": "cautious"}
THREE_SCHEMAS = {"navigator.avoid_past.gain": 0.0, "learner.stuck_window": 0}
"""The default from before the traps work: the paper's navigator (no avoid-past schema)
and no stuck outcome (docs/design.md, "Escaping traps")."""


def _arms() -> list[tuple[str, Arm, str]]:
    """(label, arm, start gains: 'default' | 'tuned')."""
    return [
        ("SINS, default configuration", Arm("default"), "default"),
        ("SINS, paper configuration", Arm("paper", PAPER), "default"),
        (
            "SINS, the previous default (three schemas, no stuck outcome)",
            Arm("default-3", THREE_SCHEMAS),
            "default",
        ),
        ("SINS default, started from the tuned gains", Arm("default-tuned"), "tuned"),
        ("SINS paper, started from the tuned gains", Arm("paper-tuned", PAPER), "tuned"),
        (
            "SINS default, library reset every trial (adaptation only)",
            Arm("reset", {"learner.memory": "reset"}),
            "default",
        ),
        (
            "SINS default, library frozen after 10 trials (retrieval only)",
            Arm("frozen10", {"learner.memory": "frozen", "learner.freeze_after": 10}),
            "default",
        ),
        (
            "SINS paper, library reset every trial (adaptation only)",
            Arm("paper-reset", {**PAPER, "learner.memory": "reset"}),
            "default",
        ),
        ("SINS cautious, started from the tuned gains", Arm("cautious-tuned", CAUTIOUS), "tuned"),
        ("SINS cautious", Arm("cautious", CAUTIOUS), "default"),
        ("fixed: default gains", Arm("fixed-default", fixed=True), "default"),
        ("fixed: grid-tuned gains", Arm("fixed-tuned", fixed=True), "tuned"),
    ]


def _summary(r: ArmResult) -> dict[str, float]:
    t = r.time
    early, late = t[..., :5].ravel(), t[..., -5:].ravel()
    exp = np.broadcast_to(np.arange(1, t.shape[-1] + 1), t.shape).ravel()
    fit = stats.linregress(exp, t.ravel())
    return {
        "early": float(np.median(early)),
        "late": float(np.median(late)),
        "ratio": float(np.median(late) / np.median(early)),
        "p": float(stats.mannwhitneyu(late, early, alternative="less").pvalue),
        "slope": float(fit.slope),
        "reached": float(100 * r.reached.mean()),
        "cases": float(np.median(r.n_cases[..., -1])),
    }


def _fmt_gains(g: tuple[float, ...]) -> str:
    return ", ".join(f"{n} {v:g}" for n, v in zip(PARAM_NAMES, g, strict=True))


NARROW_ARMS = ("default", "paper", "default-3", "fixed-default", "fixed-tuned")
"""The arms also run on the narrow-gap worlds."""


def _run_set(
    pool: ProcessPoolExecutor,
    worlds: list[World],
    trials: int,
    args: argparse.Namespace,
    tuned: tuple[float, ...],
    only: tuple[str, ...] | None = None,
) -> dict[str, ArmResult]:
    """Every arm of :func:`_arms` (or those named in ``only``) on ``worlds``."""
    out: dict[str, ArmResult] = {}
    for label, arm, start in _arms():
        if only is not None and arm.name not in only:
            continue
        gains = tuned if start == "tuned" else (DEFAULT_GAINS if arm.fixed else None)
        print(f"running {label} ({len(worlds)} worlds) …", flush=True)
        out[label] = run_arm(
            pool,
            arm,
            worlds,
            learners=args.learners,
            trials=trials,
            seed=args.seed,
            gains=gains,
        )
    return out


STORY_FAMILIES = ("clutter15", "narrow", "mixed", "traps")
"""The league's families with a headroom to share (the others: none reaches the goal,
or no development worlds)."""
STORY_ARMS = ("SINS", "SINS (paper)", "SINS (directed)", "Learning Momentum", "TPE",
              "CMA-ES", "fixed", "tuned (offline)", "policy (offline)")


def headroom_story(league: Path) -> tuple[list[str], dict[str, dict[str, float]]]:
    """The story in one table: each learner's share of each family's headroom in the
    league of ``league`` (``sins compare``'s output folder: its ``league.csv``), with its
    late median; and the shares by family and arm, for :func:`_plot_story`. Nothing but a
    line saying how to make it when the league has not been run."""
    import pandas as pd

    path = league / "league.csv"
    if not path.is_file():
        return [f"(No league in `{league}`: run `make bench-league` first.)", ""], {}
    table = pd.read_csv(path, dtype={"family": str, "arm": str})
    shares: dict[str, dict[str, float]] = {}
    lines = [
        "| learner | " + " | ".join(STORY_FAMILIES) + " |",
        "|---|" + "---:|" * len(STORY_FAMILIES),
    ]
    for arm in STORY_ARMS:
        cells = []
        for family in STORY_FAMILIES:
            row = table[(table["family"] == family) & (table["arm"] == arm)]
            if row.empty:
                cells.append("—")
                continue
            share, late = float(row["headroom_share"].iloc[0]), float(row["late_median"].iloc[0])
            shares.setdefault(family, {})[arm] = share
            cells.append(f"{late:.1f} s" if np.isnan(share) else f"{share:.0%} ({late:.1f} s)")
        lines.append(f"| {arm} | " + " | ".join(cells) + " |")
    return [*lines, ""], shares


def _plot_story(shares: dict[str, dict[str, float]], path: Path) -> None:
    """Each learner's share of the headroom, one group of bars per family."""
    import matplotlib.pyplot as plt

    from sins.viz.plots import save_figure

    learners = [a for a in STORY_ARMS if a not in ("fixed", "tuned (offline)", "policy (offline)")]
    fig, ax = plt.subplots(figsize=(11, 4.8), layout="constrained")
    width = 0.8 / len(learners)
    x = np.arange(len(STORY_FAMILIES))
    for k, arm in enumerate(learners):
        values = [shares.get(f, {}).get(arm, np.nan) for f in STORY_FAMILIES]
        shown = np.clip(np.nan_to_num(values, nan=0.0), -1.0, None)
        ax.bar(x + (k - (len(learners) - 1) / 2) * width, shown, width, label=arm)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.text(len(STORY_FAMILIES) - 0.5, 1.02, "the best found offline", ha="right",
            va="bottom", fontsize=8)
    ax.set_xticks(x, STORY_FAMILIES)
    ax.set_ylabel("share of the headroom (late trials 21–30)\n0: the starting gains; "
                  "below −1 drawn at −1")
    ax.set_title("each learner's share of the gap between the starting gains and the best "
                 "found offline")
    ax.legend(fontsize=8, ncol=3)
    ax.grid(alpha=0.3, axis="y")
    save_figure(fig, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "learning.md")
    parser.add_argument("--league", type=Path, default=ROOT / "out" / "league",
                        help="the league's output folder (make bench-league)")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--learners", type=int, default=8)
    parser.add_argument("--set", default="test", choices=list(WORLD_SETS))
    args = parser.parse_args()
    t0 = time.perf_counter()
    worlds = world_set(args.set)
    narrow = world_set("narrow")
    with ProcessPoolExecutor(args.workers) as pool:
        tuned, tuned_score = grid_tune(pool, load_world(TUNING_WORLD), seed=args.seed)
        results = _run_set(pool, worlds, TRIALS, args, tuned)
        narrow_results = _run_set(pool, narrow, NARROW_TRIALS, args, tuned, NARROW_ARMS)
    elapsed = time.perf_counter() - t0
    text = _report(args, worlds, narrow, results, narrow_results, tuned, tuned_score, elapsed)
    story, shares = headroom_story(args.league)
    head, rest = text.split("\n", 1)
    text = "\n".join([
        head, "",
        "## The story: each learner's share of the headroom",
        "",
        "From the league (`make bench-league`, `benchmarks/league.md`: every learner from "
        "nothing on each family's judging worlds, 3 learners × 30 trials per world, late = "
        "trials 21–30): the share of the gap between the starting gains (`fixed`) and the "
        "faster of the best fixed gains and the best situation-dependent policy found "
        "offline on the family's development worlds that each learner closes late — 0 % "
        "at the starting gains, 100 % at the best found offline, above 100 % faster than "
        "it (the dead-end memory, on trap and mixed worlds) — and its late median; a share "
        "is left blank where the league's test finds no gap beyond noise. The rest of "
        "this file: one world set of 15 % clutter, 8 learners per world.",
        "",
        *story,
        f"![headroom shares]({args.out.with_name(args.out.stem + '-headroom.png').name})",
        "",
        rest,
    ])
    if shares:
        _plot_story(shares, args.out.with_name(args.out.stem + "-headroom.png"))
    _plot(results, args.out.with_suffix(".png"))
    atomic_write_text(args.out, text)
    print(text)


def _report(
    args: argparse.Namespace,
    worlds: list,
    narrow: list,
    results: dict[str, ArmResult],
    narrow_results: dict[str, ArmResult],
    tuned: tuple[float, ...],
    tuned_score: float,
    elapsed: float,
) -> str:
    s = {k: _summary(v) for k, v in results.items()}
    fixed = s["fixed: grid-tuned gains"]["late"]
    lines = [
        "# Does experience pay?",
        "",
        f"`make bench-learning`: sins {__version__}, {platform.machine()}, "
        f"{os.cpu_count()} cores, {args.workers} workers, "
        f"{time.strftime('%Y-%m-%d', time.gmtime())}, {elapsed:.0f} s wall"
        + (
            f" ({len(CACHE_HITS)} arms read from `out/bench-cache/`, computed by an earlier "
            "run of the same code and seeds; a run from scratch takes about 14 min)"
            if CACHE_HITS
            else ""
        )
        + "; root seed "
        f"{args.seed}. Evaluation worlds: the `{args.set}` set of `benchmarks/learnlab.py` "
        f"(seeds {', '.join(str(w.seed) for w in worlds)}: 15 % clutter, generated, not shipped, "
        f"never used while designing the learner), {args.learners} learners × {TRIALS} "
        "trials per world and arm, each learner from an empty library. Times are simulated "
        "seconds to the goal (300 s when not reached); medians pool every world and learner "
        f"({len(worlds) * args.learners * 5} trials per median).",
        "",
        f"Fixed gains grid-tuned on `{TUNING_WORLD.relative_to(ROOT)}` (a different world; "
        f"{np.prod([len(v) for v in GRID.values()])} points, median of 3 trials): "
        f"{_fmt_gains(tuned)} (search median {tuned_score:.1f} s). Default gains: "
        f"{_fmt_gains(DEFAULT_GAINS)} (the midpoints of the ranges).",
        "",
        "## Targets",
        "",
        "| target | default | paper |",
        "|---|---|---|",
    ]

    def verdict(ok: bool) -> str:
        return "**met**" if ok else "not met"

    rows = []
    for name, key in (
        ("default", "SINS, default configuration"),
        ("paper", "SINS, paper configuration"),
    ):
        r = s[key]
        tuned_key = f"SINS {name}, started from the tuned gains"
        rt = s[tuned_key]
        fail = results["fixed: default gains"].reached < 1
        sins_reached = results[key].reached[fail].mean() * 100 if fail.any() else 100.0
        nr = narrow_results[key]
        first, later = nr.reached[..., 0].mean(), nr.reached[..., 5:10].mean()
        rows.append(
            (
                f"{r['late']:.1f} / {r['early']:.1f} = {r['ratio']:.2f} "
                f"({verdict(r['ratio'] <= 0.80)})",
                f"{r['late']:.1f} / {fixed:.1f} = {r['late'] / fixed:.2f} "
                f"({verdict(r['late'] <= 1.05 * fixed)})",
                f"{rt['late']:.1f} / {fixed:.1f} = {rt['late'] / fixed:.2f} "
                f"({verdict(rt['late'] <= 1.05 * fixed)})",
                f"{sins_reached:.1f} % of {int(fail.sum())} trials "
                f"({verdict(sins_reached >= 100.0)})",
                f"{100 * first:.0f} % → {100 * later:.0f} % ({verdict(later > first + 0.05)})",
            )
        )
    names = (
        "late median ≤ 0.80 × early (trials 26–30 against 1–5)",
        "late median ≤ 1.05 × the grid-tuned fixed navigator",
        "started from the tuned gains: late ≤ 1.05 × the same fixed navigator",
        "reaches the goal in every trial where the default fixed gains fail "
        "(same world, learner and trial number)",
        "narrow-gap worlds: success rate of trials 6–10 clearly above trial 1 (by > 5 points)",
    )
    for i, name in enumerate(names):
        lines.append(f"| {name} | {rows[0][i]} | {rows[1][i]} |")
    lines += [
        "",
        "## All arms (test worlds)",
        "",
        "| navigator | median trials 1–5 | median trials 26–30 | late / early | "
        "Mann–Whitney p (late < early) | slope (s/trial) | goal reached | cases at the end |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, r in s.items():
        lines.append(
            f"| {label} | {r['early']:.1f} | {r['late']:.1f} | {r['ratio']:.2f} | {r['p']:.2g} | "
            f"{r['slope']:+.2f} | {r['reached']:.1f} % | {r['cases']:.0f} |"
        )
    full, reset = (
        s["SINS, default configuration"],
        s["SINS default, library reset every trial (adaptation only)"],
    )
    pfull, preset = (
        s["SINS, paper configuration"],
        s["SINS paper, library reset every trial (adaptation only)"],
    )
    lines += [
        "",
        "**The learning effect, separated from within-trial adaptation.** A library reset at "
        "every trial adapts within the trial but remembers nothing; the difference between it "
        "and the full learner at trials 26–30 is what memory adds: "
        f"default {reset['late']:.1f} s → {full['late']:.1f} s "
        f"({100 * (1 - full['late'] / reset['late']):+.1f} %), paper {preset['late']:.1f} s → "
        f"{pfull['late']:.1f} s ({100 * (1 - pfull['late'] / preset['late']):+.1f} %).",
        "",
        "## Per world (median trials 1–5 → 26–30)",
        "",
        "| navigator | " + " | ".join(f"seed {w.seed}" for w in worlds) + " |",
        "|---|" + "---|" * len(worlds),
    ]
    for label, r in results.items():
        cells = " | ".join(
            f"{np.median(r.time[w, :, :5]):.1f} → {np.median(r.time[w, :, -5:]):.1f}"
            for w in range(len(worlds))
        )
        lines.append(f"| {label} | {cells} |")
    lines += [
        "",
        f"## Narrow-gap worlds ({NARROW_TRIALS} trials, goal reached per trial; 20 % clutter, "
        "seeds 301–304, gaps narrowed by the generator to "
        + ", ".join(f"{w.generator.get('min_gap', 0):g}" for w in narrow)
        + " m)",
        "",
        "| navigator | " + " | ".join(f"trial {k + 1}" for k in range(NARROW_TRIALS)) + " |",
        "|---|" + "---|" * NARROW_TRIALS,
    ]
    for label, r in narrow_results.items():
        cells = " | ".join(f"{100 * r.reached[..., k].mean():.0f} %" for k in range(NARROW_TRIALS))
        lines.append(f"| {label} | {cells} |")
    lines += [
        "",
        f"## Median time per experience level (all {len(worlds) * args.learners} learners)",
        "",
        "| experience | " + " | ".join(results) + " |",
        "|---|" + "---|" * len(results),
    ]
    for e in range(TRIALS):
        cells = " | ".join(f"{np.median(r.time[..., e]):.1f}" for r in results.values())
        lines.append(f"| {e + 1} | {cells} |")
    lines += ["", f"![learning curves]({args.out.with_suffix('.png').name})", ""]
    study1 = args.out.parent / "study1.md"
    if study1.exists():  # written by benchmarks.study1 (make bench-learning runs it first)
        lines += [study1.read_text(encoding="utf-8")]
    return "\n".join(lines) + "\n"


def _plot(results: dict[str, ArmResult], path: Path) -> None:
    import matplotlib.pyplot as plt

    from sins.viz.plots import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5), layout="constrained")
    x = np.arange(1, TRIALS + 1)
    for label, r in results.items():
        med = np.median(r.time.reshape(-1, TRIALS), axis=0)
        style = "--" if label.startswith("fixed") else "-"
        a.plot(x, med, style, marker="o", ms=2.5, lw=1.2, label=label)
    a.set_xlabel("experience (trial)")
    a.set_ylabel("median time to goal (s)")
    a.set_title("learning curves, test worlds (median of all learners)")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    for label in ("SINS, default configuration", "SINS, paper configuration"):
        r = results[label]
        b.plot(x, np.median(r.n_cases.reshape(-1, TRIALS), axis=0), marker="o", ms=2.5, label=label)
    top = max(float(r.n_cases.max()) for r in results.values())
    b.set_ylim(0, max(1.0, top) * 1.15)  # a full library is a flat line at max cases
    b.set_xlabel("experience (trial)")
    b.set_ylabel("cases in the library (median)")
    b.set_title("case profile (paper Fig. 6)")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    save_figure(fig, path)


if __name__ == "__main__":
    main()
