"""Why SINS' cases learn little (issue 29's first questions), answered with traces and
numbers on the development worlds of :mod:`benchmarks.learnlab` (``dev``: 15 % clutter,
seeds 201–204), never on the worlds the learner is judged on.

1. **Where the learning goes.** The default learner, traced (``CycleRecord`` per control
   interval): how many intervals are judged good (and so only reinforce), how many
   explore, how far an exploration moves the gains, how the use concentrates on a few
   cases, and the goal gain in use at the first trial and at trials 26–30.
2. **Does ρ rank gain settings as trial times do?** A grid of fixed gains (the learner
   traced with an empty, frozen library: it judges every interval and changes nothing):
   each setting's mean ρ per interval against its median trial time, and their rank
   correlation.
3. **What one interval's ρ says about each gain.** Gains perturbed every interval around
   the cases' (``search: gradient`` with a step too small to move them): the interval's
   reward regressed on the gains used, one intercept per case — the direction a
   one-interval judge pushes each gain — beside the direction the trial times point.
   3b (``--part horizon``, ``make bench-cases-horizon`` → ``benchmarks/cases-horizon.md``):
   the same against the reward of the interval and the ones after it (:data:`HORIZONS`).
4. **The variants** that act on it (``search: gradient``: each case's gains moved along
   the perturbation that paid; shared with every case; credited over a horizon;
   ``search: momentum``: Learning Momentum's step on the case's gains, which the case
   keeps), each a configuration, against the default and fixed gains.

5. **What the offline policy does differently**: a σ(W·x + b) policy found by CMA-ES on
   the same worlds, run as a learner, and its inputs → gains map beside the cases' on the
   inputs the cases met; 6. the same policy against fixed gains at its mean on mixed
   worlds.

``make bench-cases`` writes ``benchmarks/cases.md``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.learnlab import ROOT, Arm, arm_seed, run_arm, world_set
from benchmarks.run import packages
from sins.agent.params import PARAM_NAMES
from sins.agent.perception import J
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.trace import CycleRecord
from sins.config import SinsConfig
from sins.sim.world import World
from sins.sweep.factors import set_path

ROOT_SEED = 2026
INPUTS = ("density", "absolute", "relative", "towards")
"""The four SINS inputs of an interval (Obstacle-Density, Absolute-Motion, Relative-Motion,
Motion-Towards-Goal), as trace columns."""
POLICY_BUDGET = {"generations": 20, "population": 12, "episodes": 3, "evaluation": 8}
"""Section 5's offline search on the development worlds (``sins.policy.search``)."""

GRID = {"obstacle_gain": (0.1, 0.3, 0.5, 1.0), "goal_gain": (0.5, 1.25, 2.0)}
"""Section 2's fixed settings (noise gain 0.5 and persistence 10.5, the centre)."""
PERTURBED = {
    "learner.search": "gradient",
    "learner.gradient_rate": 1e-9,
    "learner.new_case_outputs": "current",
}
"""Section 3: gains perturbed every interval (σ = 0.1 of each range), cases not moved."""
GRADIENT = {"learner.search": "gradient", "learner.new_case_outputs": "current"}
ARMS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("default (explore after a bad interval)", {}),
    ("new cases keep the gains in use", {"learner.new_case_outputs": "current"}),
    ("a good interval is one of ρ ≤ 0.2 (default 0.5)", {"learner.good_threshold": 0.2}),
    ("a good interval is one of ρ ≤ 0.1", {"learner.good_threshold": 0.1}),
    ("Learning Momentum (its own learner)", {"learner.kind": "momentum"}),
    ("TPE (the four gains, one setting per trial)", {"learner.kind": "tpe"}),
)
"""Section 4's SINS arms of this tree (dotted overrides of the defaults)."""
PATCHED_ARMS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("perturbed every interval, never moved", PERTURBED),
    ("gradient, each case its own (rate 0.03)", {**GRADIENT, "learner.gradient_rate": 0.03}),
    ("gradient, each case its own (rate 0.01)", {**GRADIENT, "learner.gradient_rate": 0.01}),
    (
        "gradient shared by every case (rate 0.01)",
        {**GRADIENT, "learner.gradient_rate": 0.01, "learner.gradient_shared": 1.0},
    ),
    (
        "gradient shared, credited over 10 intervals (rate 0.003)",
        {
            **GRADIENT,
            "learner.gradient_rate": 0.003,
            "learner.gradient_shared": 1.0,
            "learner.gradient_horizon": 10.0,
        },
    ),
    (
        "gradient, half shared (rate 0.03)",
        {**GRADIENT, "learner.gradient_rate": 0.03, "learner.gradient_shared": 0.5},
    ),
    ("Learning Momentum's step on the case's gains", {"learner.search": "momentum"}),
    (
        "the same, library reset every trial",
        {"learner.search": "momentum", "learner.memory": "reset"},
    ),
)
"""Section 4's arms of ``search: gradient`` and ``search: momentum``, which lost and are a
patch (:data:`PATCH`)."""
PATCH = ROOT / "benchmarks" / "patches" / "cases-search.diff"
"""The ``learner.search`` variants: ``gradient`` (with ``gradient_sigma``,
``gradient_rate``, ``gradient_shared``, ``gradient_horizon``) and ``momentum``; sections 3
and 4 run them in a copy of this tree with the patch applied (:func:`patched`)."""


def _config(overrides: dict[str, Any], gains: Sequence[float] | None = None) -> SinsConfig:
    data: dict[str, Any] = {}
    for path, value in overrides.items():
        set_path(data, path, value)
    if gains is not None:
        data["params"] = dict(zip(PARAM_NAMES, (float(g) for g in gains), strict=True))
    return SinsConfig.model_validate(data)


Task = tuple[World, dict[str, Any], tuple[float, ...] | None, int, int, str]
"""A traced learner: world, overrides, fixed gains (or ``None``), seed, trials, tag."""


def _traced(task: Task) -> dict[str, Any]:
    """One traced learner: its trial times and, per interval, (trial, case, ρ, reward,
    good, action, gains used, gains next)."""
    world, overrides, gains, seed, trials, tag = task
    config = _config(overrides, gains)
    learner = SinsLearner(config)
    rows: list[tuple[Any, ...]] = []

    def keep(r: CycleRecord) -> None:
        # the inputs of the interval just ended: what the gains of the next were chosen on
        inputs = learner.history.view()[0, :J].tolist()
        rows.append(
            (
                r.experience,
                r.case,
                r.rho,
                r.reward,
                r.good,
                r.action,
                *r.gains_used,
                *r.gains_next,
                *inputs,
            )
        )

    learner.on_cycle = keep
    times = [
        rec.result.time for rec in iter_trials(world, config, learner, trials=trials, seed=seed)
    ]
    return {"tag": tag, "times": times, "rows": rows}


def _frame(results: Sequence[dict[str, Any]]) -> Any:
    import pandas as pd

    columns = [
        "trial",
        "case",
        "rho",
        "reward",
        "good",
        "action",
        *(f"used_{n}" for n in PARAM_NAMES),
        *(f"next_{n}" for n in PARAM_NAMES),
        *INPUTS,
    ]
    frames = []
    for k, r in enumerate(results):
        f = pd.DataFrame(r["rows"], columns=columns)
        f["learner"] = k
        f["tag"] = r["tag"]
        frames.append(f)
    return pd.concat(frames, ignore_index=True)


def where_learning_goes(
    pool: ProcessPoolExecutor, worlds: Sequence[World], learners: int, trials: int
) -> tuple[str, Any]:
    tasks: list[Task] = [
        (w, {}, None, arm_seed(ROOT_SEED, "cases", w.name, w.seed, i), trials, w.name)
        for w in worlds
        for i in range(learners)
    ]
    results = list(pool.map(_traced, tasks))
    t = _frame(results)
    t = t[t.case >= 0]
    ranges = SinsConfig().ranges.as_array()
    span = ranges[:, 1] - ranges[:, 0]
    explored = t[t.action == "explore"]
    step = (
        np.abs(
            explored[[f"next_{n}" for n in PARAM_NAMES]].to_numpy()
            - explored[[f"used_{n}" for n in PARAM_NAMES]].to_numpy()
        )
        / span
    )
    uses = t.groupby(["learner", "case"]).size()
    share_top = float(uses.groupby(level=0).apply(lambda u: u.nlargest(1).sum() / u.sum()).median())
    share_top3 = float(
        uses.groupby(level=0).apply(lambda u: u.nlargest(3).sum() / u.sum()).median()
    )
    first, late = t[t.trial == 1], t[t.trial > trials - 5]

    def q(frame: Any, name: str) -> str:
        a, b, c = frame[f"used_{name}"].quantile([0.1, 0.5, 0.9]).to_numpy()
        return f"{b:.2f} ({a:.2f}–{c:.2f})"

    early_t = statistics.median(x for r in results for x in r["times"][:5])
    late_t = statistics.median(x for r in results for x in r["times"][-5:])
    lines = [
        "## 1. Where the default learner's learning goes",
        "",
        f"The default configuration, {len(worlds)} worlds × {learners} learners × {trials} "
        f"trials, every control interval traced ({len(t):,} intervals directed by a case); "
        f"median trial time {early_t:.1f} s (trials 1–5) → {late_t:.1f} s (last 5).",
        "",
        "| measure | value |",
        "|---|---|",
        f"| intervals judged good (ρ ≤ 0.5, no collision): reinforce only, the gains unchanged "
        f"| {t.good.mean():.1%} |",
        f"| intervals that explore | {(t.action == 'explore').mean():.1%} |",
        f"| median ρ of an interval | {t.rho.median():.3f} |",
        "| mean move of an exploration, fraction of each range (obstacle, goal, noise, "
        f"persistence) | {', '.join(f'{v:.2f}' for v in step.mean(axis=0))} |",
        f"| share of a learner's intervals directed by its most-used case / its top 3 "
        f"(median) | {share_top:.0%} / {share_top3:.0%} |",
        f"| goal gain in use, trial 1: median (10–90 %) | {q(first, 'goal_gain')} |",
        f"| goal gain in use, trials {trials - 4}–{trials} | {q(late, 'goal_gain')} |",
        f"| obstacle gain in use, trial 1 | {q(first, 'obstacle_gain')} |",
        f"| obstacle gain in use, trials {trials - 4}–{trials} | {q(late, 'obstacle_gain')} |",
        "",
    ]
    return "\n".join(lines), t


INPUT_NAMES = ("Obstacle-Density", "Absolute-Motion", "Relative-Motion", "Motion-Towards-Goal")


def _corr(a: Any, b: Any) -> str:
    """Pearson's r of ``a`` and ``b`` to two places (a dash where either is constant)."""
    if np.std(a) == 0 or np.std(b) == 0:
        return "—"
    return f"{np.corrcoef(a, b)[0, 1]:+.2f}"


def policy_against_cases(
    pool: ProcessPoolExecutor,
    worlds: Sequence[World],
    traces: Any,
    learners: int,
    trials: int,
) -> str:
    """Section 5: a σ(W·x + b) policy found offline on the same worlds, its time as a
    learner of its own, and its inputs → gains map beside the cases' on the inputs the
    cases met in their last five trials."""
    import pandas as pd

    from sins.policy.file import save_policy
    from sins.policy.search import SearchBudget, train_policy

    budget = SearchBudget(**POLICY_BUDGET)
    trained = train_policy(worlds, budget=budget, seed=ROOT_SEED)
    policy = trained.policy
    late = traces[traces.trial > trials - 5]
    x = late[list(INPUTS)].to_numpy()
    units = np.stack([policy.units(row) for row in x])
    ranges = policy.ranges
    gains = ranges[:, 0] + units * (ranges[:, 1] - ranges[:, 0])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "policy.npz"
        save_policy(policy, path)
        arm = Arm("policy", {"learner.kind": "policy", "learner.policy": str(path)})
        run = run_arm(pool, arm, worlds, learners=learners, trials=trials, seed=ROOT_SEED)
    early_p, late_p = run.early_late()
    mean_gains = tuple(float(g) for g in gains.mean(axis=0))
    flat = run_arm(
        pool,
        Arm("fixed", fixed=True),
        worlds,
        learners=learners,
        trials=trials,
        seed=ROOT_SEED,
        gains=mean_gains,
    )
    _, late_flat = flat.early_late()
    bins = pd.qcut(late["density"], 4, duplicates="drop")
    lines = [
        "## 5. What the offline policy does differently",
        "",
        f"A policy gains = σ(W·x + b) on the four inputs, found by CMA-ES on these worlds "
        f"({budget.generations} generations × {budget.population} candidates × "
        f"{budget.episodes} episodes per world, `sins.policy.search.train_policy`): on "
        f"fresh episodes {trained.start_time:.1f} s for the centre gains, "
        f"{trained.policy_time:.1f} s for the policy (mean times). Run as a learner like "
        f"the arms of section 4 (same seeds): {early_p:.1f} s (trials 1–5) and {late_p:.1f} s "
        f"(trials {trials - 4}–{trials}); fixed gains at its mean over the intervals below "
        f"({', '.join(f'{g:.2f}' for g in mean_gains)}) {late_flat:.1f} s, so what its "
        "variation with the situation adds is the difference. Its gains and the cases' on "
        "the inputs the cases "
        f"met in trials {trials - 4}–{trials} of section 1 ({len(late):,} intervals), by "
        "quarter of Obstacle-Density (the share of echoes within 2 m), mean of each gain, "
        "cases / policy:",
        "",
        "| Obstacle-Density | obstacle gain | goal gain | noise gain | noise persistence |",
        "|---|---|---|---|---|",
    ]
    for interval, group in late.groupby(bins, observed=True):
        rows = late.index.get_indexer(group.index)
        cells = [
            f"{group[f'next_{n}'].mean():.2f} / {gains[rows, k].mean():.2f}"
            for k, n in enumerate(PARAM_NAMES)
        ]
        low = max(float(interval.left), 0.0)
        lines.append(f"| {low:.2f}–{interval.right:.2f} | {' | '.join(cells)} |")
    lines += [
        "",
        "Correlation of each gain with each input over those intervals, cases / policy:",
        "",
        "| gain | " + " | ".join(INPUT_NAMES) + " |",
        "|---|" + "---|" * len(INPUTS),
    ]
    for k, n in enumerate(PARAM_NAMES):
        cells = []
        for name in INPUTS:
            cases = _corr(late[name].to_numpy(), late[f"next_{n}"].to_numpy())
            pol = _corr(late[name].to_numpy(), gains[:, k])
            cells.append(f"{cases} / {pol}")
        lines.append(f"| {n} | {' | '.join(cells)} |")
    lines.append("")
    return "\n".join(lines)


MIXED_SEEDS = (1, 2, 3)
"""Section 6's mixed worlds (``sins world generate --kind mixed``): the league's development
seeds of its mixed family (``experiments/league.yaml``)."""


def mixed_levels(pool: ProcessPoolExecutor, learners: int, trials: int) -> str:
    """Section 6: on mixed worlds, the offline policy against fixed gains at its mean gains
    (over the intervals it directs) and the centre gains."""
    from sins.policy.file import save_policy
    from sins.policy.learner import PolicyLearner
    from sins.policy.search import SearchBudget, train_policy
    from sins.sim.mixed import generate_mixed

    worlds = [generate_mixed(seed) for seed in MIXED_SEEDS]
    budget = SearchBudget(**POLICY_BUDGET)
    trained = train_policy(worlds, budget=budget, seed=ROOT_SEED)
    units: list[Any] = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "policy.npz"
        save_policy(trained.policy, path)
        config = _config({"learner.kind": "policy", "learner.policy": str(path)})
        for world in worlds:  # the policy's gains over the intervals it directs
            learner = PolicyLearner(config)
            ends = learner.end_interval

            def keep(interval: Any, percept: Any, ends: Any = ends) -> Any:
                params = ends(interval, percept)
                units.append(params.as_array())
                return params

            learner.end_interval = keep  # type: ignore[method-assign]
            for _ in iter_trials(world, config, learner, trials=2, seed=ROOT_SEED):
                pass
        mean_gains = tuple(float(g) for g in np.mean(units, axis=0))
        arms = [
            (
                "policy (offline)",
                Arm("policy", {"learner.kind": "policy", "learner.policy": str(path)}),
                None,
            ),
            ("fixed at the policy's mean gains", Arm("fixed", fixed=True), mean_gains),
            (
                "fixed: the centre gains",
                Arm("fixed", fixed=True),
                tuple(SinsConfig().params.to_params().as_array()),
            ),
            ("SINS, default", Arm("default"), None),
        ]
        rows = []
        for name, arm, gains in arms:
            r = run_arm(
                pool, arm, worlds, learners=learners, trials=trials, seed=ROOT_SEED, gains=gains
            )
            early, late = r.early_late()
            rows.append(f"| {name} | {early:.1f} | {late:.1f} | {r.reached.mean():.1%} |")
    lines = [
        "## 6. The same on mixed worlds",
        "",
        f"Mixed worlds (a sparse start, a dense band, an open field, a canyon before the goal; "
        f"seeds {', '.join(map(str, MIXED_SEEDS))}, the league's development seeds of its "
        f"mixed family): a policy found the same way ({trained.start_time:.1f} s for the centre "
        f"gains, {trained.policy_time:.1f} s for the policy on fresh episodes), and fixed gains "
        f"at its mean over the intervals it directs "
        f"({', '.join(f'{g:.2f}' for g in mean_gains)}); {len(worlds)} worlds × {learners} "
        f"learners × {trials} trials each.",
        "",
        f"| arm | trials 1–5 | trials {trials - 4}–{trials} | goal reached |",
        "|---|---|---|---|",
        *rows,
        "",
    ]
    return "\n".join(lines)


def rho_against_time(
    pool: ProcessPoolExecutor, worlds: Sequence[World], trials: int
) -> tuple[str, tuple[float, float]]:
    from scipy.stats import spearmanr

    frozen = {"learner.memory": "frozen", "learner.freeze_after": 0}
    settings = list(itertools.product(*GRID.values()))
    tasks = [
        (
            w,
            frozen,
            (go, gg, 0.5, 10.5),
            arm_seed(ROOT_SEED, "grid", w.name, w.seed, k),
            trials,
            f"{go},{gg}",
        )
        for k, (go, gg) in enumerate(settings)
        for w in worlds
    ]
    results = list(pool.map(_traced, tasks))
    t = _frame(results)
    rows = []
    for go, gg in settings:
        tag = f"{go},{gg}"
        times = [x for r in results if r["tag"] == tag for x in r["times"]]
        rows.append((go, gg, float(t[t.tag == tag].rho.mean()), statistics.median(times)))
    rho_c = spearmanr([r[2] for r in rows], [r[3] for r in rows])
    best = min(rows, key=lambda r: r[3])
    lines = [
        "## 2. Does ρ rank gain settings as trial times do?",
        "",
        f"Fixed gains (noise 0.5, persistence 10.5) on {len(worlds)} worlds × {trials} "
        "trials each, every interval judged by the default outcome rule (an empty library, "
        "frozen: nothing learns).",
        "",
        "| obstacle gain | goal gain | mean ρ per interval | median trial time (s) |",
        "|---|---|---|---|",
        *(f"| {go} | {gg} | {rho:.3f} | {tm:.1f} |" for go, gg, rho, tm in rows),
        "",
        f"Spearman rank correlation of mean ρ and trial time across the {len(rows)} "
        f"settings: **{rho_c.statistic:.2f}** (p = {rho_c.pvalue:.2g}); the fastest setting "
        f"is obstacle {best[0]}, goal {best[1]} ({best[3]:.1f} s).",
        "",
    ]
    return "\n".join(lines), (best[0], best[1])


def _perturbed(
    pool: ProcessPoolExecutor, worlds: Sequence[World], learners: int, trials: int
) -> Any:
    """Sections 3 and 3b's traced intervals: gains perturbed every interval
    (:data:`PERTURBED`), ``learners`` per world."""
    tasks = [
        (w, PERTURBED, None, arm_seed(ROOT_SEED, "perturbed", w.name, w.seed, i), trials, w.name)
        for w in worlds
        for i in range(learners)
    ]
    return _frame(list(pool.map(_traced, tasks)))


def _by_case(t: Any) -> Any:
    """The intervals a case directed, each with its case's ``group`` (one intercept each)."""
    used = t[t.case >= 0].copy()
    used["group"] = used.tag + "/" + used.learner.astype(str) + "/" + used.case.astype(str)
    return used


def one_interval(
    pool: ProcessPoolExecutor,
    worlds: Sequence[World],
    learners: int,
    trials: int,
    best: tuple[float, float],
) -> str:
    import statsmodels.formula.api as smf

    t = _by_case(_perturbed(pool, worlds, learners, trials))
    fit = smf.ols("reward ~ C(group) + " + " + ".join(f"used_{n}" for n in PARAM_NAMES), t).fit()
    centre = SinsConfig().params.to_params().as_array()
    towards = {"obstacle_gain": (centre[0], best[0]), "goal_gain": (centre[1], best[1])}
    lines = [
        "## 3. What one interval's ρ says about each gain",
        "",
        f"Gains perturbed every interval (σ = 0.1 of each range) around the cases' own, "
        f"which do not move: {len(worlds)} worlds × {learners} learners × {trials} trials, "
        f"{len(t):,} intervals. The interval's reward 1 − ρ regressed on the four gains "
        f"used, one intercept per case (R² {fit.rsquared:.2f}).",
        "",
        "| gain | reward per unit of gain | p | one interval pushes it | the trial times point |",
        "|---|---|---|---|---|",
    ]
    for name in PARAM_NAMES:
        coef, p = float(fit.params[f"used_{name}"]), float(fit.pvalues[f"used_{name}"])
        push = ("up" if coef > 0 else "down") if p < 0.01 else "nowhere (p ≥ 0.01)"
        trial = "not in the grid"
        if name in towards:
            here, there = towards[name]
            trial = f"from {here:g} to {there:g} (section 2's fastest)"
        lines.append(f"| {name} | {coef:+.3f} | {p:.2g} | {push} | {trial} |")
    return "\n".join(lines) + "\n"


HORIZONS = (1, 3, 10, 30)
"""Section 3b: how many intervals on the reward that judges an interval's gains looks."""


def horizons(
    pool: ProcessPoolExecutor,
    worlds: Sequence[World],
    learners: int,
    trials: int,
    best: tuple[float, float],
) -> str:
    """Section 3b: section 3's perturbed intervals, the gains used in each regressed on the
    mean reward of it and the ``H - 1`` intervals after it in the same trial
    (:data:`HORIZONS`): which way a judge that looks ``H`` intervals on pushes each gain.
    The perturbations are independent from interval to interval, so the gains of the
    later intervals are noise around the case's, and what the coefficient measures is
    what the interval's own gains did to the rewards that followed."""
    import statsmodels.formula.api as smf

    t = _perturbed(pool, worlds, learners, trials)
    trial_of = [t.tag, t.learner, t.trial]
    rows = []
    for h in HORIZONS:
        t[f"ahead_{h}"] = t.groupby(trial_of)["reward"].transform(
            lambda r, h=h: r[::-1].rolling(h).mean()[::-1]
        )
    used = _by_case(t)
    for h in HORIZONS:
        data = used.dropna(subset=[f"ahead_{h}"])
        fit = smf.ols(
            f"ahead_{h} ~ C(group) + " + " + ".join(f"used_{n}" for n in PARAM_NAMES), data
        ).fit()
        cells = []
        for name in PARAM_NAMES:
            coef, p = float(fit.params[f"used_{name}"]), float(fit.pvalues[f"used_{name}"])
            way = ("up" if coef > 0 else "down") if p < 0.01 else "—"
            cells.append(f"{coef * h:+.3f} ({way}, p {p:.1g})")  # summed over the H
        rows.append(f"| {h} | {len(data):,} | {fit.rsquared:.2f} | " + " | ".join(cells) + " |")
    centre = SinsConfig().params.to_params().as_array()
    return "\n".join([
        "## 3b. How far a judge must look",
        "",
        f"Section 3's intervals ({len(worlds)} worlds × {learners} learners × {trials} "
        "trials, gains perturbed every interval with σ = 0.1 of each range around the "
        "cases' own, which do not move): the gains used in an interval regressed on the "
        "mean reward 1 − ρ of that interval and the H − 1 after it in the same trial (an "
        "interval with fewer than H − 1 after it in its trial left out), one intercept per "
        "case. Each cell: the reward of the H intervals summed, per unit of the first's "
        "gain (the mean's coefficient × H: H = 1 is section 3's), which way a judge over "
        "H intervals pushes the gain (p < 0.01), p. The trial times (section 2) point the obstacle "
        f"gain from {centre[0]:g} to {best[0]:g} and the goal gain from {centre[1]:g} to "
        f"{best[1]:g}.",
        "",
        "| H | intervals | R² | " + " | ".join(PARAM_NAMES) + " |",
        "|---|---:|---:|" + "---|" * len(PARAM_NAMES),
        *rows,
        "",
    ])


def arm_rows(
    pool: ProcessPoolExecutor,
    arms: Sequence[tuple[str, Arm, tuple[float, ...] | None]],
    worlds: Sequence[World],
    learners: int,
    trials: int,
) -> list[str]:
    """Section 4's table rows of ``arms`` (name, arm, fixed gains or ``None``)."""
    rows = []
    for name, arm, gains in arms:
        r = run_arm(
            pool, arm, worlds, learners=learners, trials=trials, seed=ROOT_SEED, gains=gains
        )
        early, late = r.early_late()
        over = ", ".join(f"`{k.removeprefix('learner.')}={v}`" for k, v in arm.overrides.items())
        rows.append(
            f"| {name} | {over or '—'} | {early:.1f} | {late:.1f} | {late / early:.2f} | "
            f"{r.reached.mean():.1%} |"
        )
    return rows


def variants(rows: Sequence[str], worlds: int, learners: int, trials: int) -> str:
    lines = [
        "## 4. The variants",
        "",
        f"Each arm {worlds} worlds × {learners} learners × {trials} trials from an empty "
        "library (`benchmarks/learnlab.py`, common random numbers across arms); medians of "
        f"trials 1–5 and {trials - 4}–{trials} pool {worlds * learners * 5} trials each. The "
        "`search` rows run the patch `benchmarks/patches/cases-search.diff` (the variants "
        "lost, so they are not configuration keys).",
        "",
        "| arm | overrides | trials 1–5 | last 5 | late / early | goal reached |",
        "|---|---|---|---|---|---|",
        *rows,
    ]
    return "\n".join(lines) + "\n"


def patched(
    learners: int,
    trials: int,
    variant_learners: int,
    best: tuple[float, float],
    workers: int,
    part: str = "patched",
) -> dict[str, Any]:
    """Sections 3 and 4's gradient rows (``part`` ``horizon``: section 3b), run by this
    module in a copy of the package with :data:`PATCH` applied (a subprocess importing the
    copy)."""
    ignore = shutil.ignore_patterns("__pycache__")
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp)
        for package in ("sins", "benchmarks"):
            shutil.copytree(ROOT / package, tree / package, ignore=ignore)
        subprocess.run(["git", "apply", str(PATCH)], cwd=tree, check=True)
        out = tree / "patched.json"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "benchmarks.cases",
                "--part",
                part,
                "--json",
                str(out),
                "--learners",
                str(learners),
                "--trials",
                str(trials),
                "--workers",
                str(workers),
                "--best",
                f"{best[0]},{best[1]}",
                "--variant-learners",
                str(variant_learners),
            ],
            cwd=tree,
            check=True,
            env={**os.environ, "PYTHONPATH": str(tree)},
        )
        result: dict[str, Any] = json.loads(out.read_text())
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/cases.md"))
    parser.add_argument("--learners", type=int, default=4)
    parser.add_argument("--variant-learners", type=int, default=6)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--part", choices=["all", "patched", "horizon"], default="all")
    parser.add_argument("--json", type=Path, help="--part patched: where its results go")
    parser.add_argument("--best", default="0.3,2.0", help="--part patched: section 2's best")
    args = parser.parse_args()
    worlds = world_set("dev")
    start = time.perf_counter()
    centre = tuple(SinsConfig().params.to_params().as_array())
    if args.part == "horizon" and args.json is None:  # this tree: run the part patched
        go, gg = (float(v) for v in args.best.split(","))
        result = patched(args.learners, 10, args.variant_learners, (go, gg), args.workers,
                         part="horizon")
        header = (
            f"# How far a judge must look (development worlds)\n\n`python -m "
            f"benchmarks.cases --part horizon --out {args.out}`: sins, {platform.machine()}, "
            f"{os.cpu_count()} cores, {args.workers} workers, {time.strftime('%Y-%m-%d')}, "
            f"{time.perf_counter() - start:.0f} s wall; {packages()}; root seed {ROOT_SEED}; "
            "the `dev` worlds of `benchmarks/learnlab.py` (15 % clutter, seeds 201–204); "
            "section numbers as in `benchmarks/cases.md`, whose section 2 gives the fastest "
            f"fixed setting (obstacle {go:g}, goal {gg:g}).\n\n"
        )
        args.out.write_text(header + result["horizon"])
        print(f"wrote {args.out}")
        return
    if args.part == "horizon":
        go, gg = (float(v) for v in args.best.split(","))
        with ProcessPoolExecutor(args.workers) as pool:
            table = horizons(pool, worlds, args.learners, 10, (go, gg))
        args.json.write_text(json.dumps({"horizon": table}))
        return
    if args.part == "patched":
        go, gg = (float(v) for v in args.best.split(","))
        with ProcessPoolExecutor(args.workers) as pool:
            third = one_interval(pool, worlds, args.learners, 10, (go, gg))
            arms = [(name, Arm(name, o), None) for name, o in PATCHED_ARMS]
            rows = arm_rows(pool, arms, worlds, args.variant_learners, args.trials)
        args.json.write_text(json.dumps({"third": third, "rows": rows}))
        return
    with ProcessPoolExecutor(args.workers) as pool:
        first, traces = where_learning_goes(pool, worlds, args.learners, args.trials)
        fifth = policy_against_cases(pool, worlds, traces, args.variant_learners, args.trials)
        sixth = mixed_levels(pool, 3, 10)
        second, best = rho_against_time(pool, worlds, 4)
        own = arm_rows(
            pool,
            [(name, Arm(name, o), None) for name, o in ARMS],
            worlds,
            args.variant_learners,
            args.trials,
        )
        fixed = arm_rows(
            pool,
            [
                ("fixed: the centre gains", Arm("fixed", fixed=True), centre),
                (
                    f"fixed: the fastest of section 2 (obstacle {best[0]}, goal {best[1]})",
                    Arm("fixed", fixed=True),
                    (best[0], best[1], 0.5, 10.5),
                ),
            ],
            worlds,
            args.variant_learners,
            args.trials,
        )
    gradient = patched(args.learners, args.trials, args.variant_learners, best, args.workers)
    fourth = variants(
        [*own, *gradient["rows"], *fixed], len(worlds), args.variant_learners, args.trials
    )
    header = [
        "# Why the cases learn little (development worlds)",
        "",
        f"`make bench-cases`: sins, {platform.machine()}, {os.cpu_count()} cores, "
        f"{args.workers} workers, {time.strftime('%Y-%m-%d')}, "
        f"{time.perf_counter() - start:.0f} s wall; {packages()}; root seed {ROOT_SEED}. "
        "Worlds: the `dev` "
        "set of `benchmarks/learnlab.py` (15 % clutter, seeds 201–204), never the judging "
        "worlds. Times are simulated seconds to the goal (300 s when not reached).",
        "",
    ]
    args.out.write_text(
        "\n".join([*header, first, second, gradient["third"], fourth, fifth, sixth])
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
