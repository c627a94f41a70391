"""``sins compare``: every arm of a suite on every family's judging worlds, as sweeps,
then the league table, its report and figures.

Each family is one sweep (:func:`sins.sweep.run_sweep`) of its judging worlds × the
suite's arms (a grid's ``arms``) × ``learners`` learners × ``trials`` trials, in
``DIR/runs/FAMILY``, so the learners of every arm share the batched engine's lockstep;
one pool of worker processes serves every family. A sweep keeps every finished trial, so the same
command continues an interrupted league where it stopped, and the numbers do not depend
on the batch or the workers (the sweep engine's guarantees). The table is computed from
the sweeps' ``trials.csv`` files every time, so it is the same whether they ran now or
earlier.

Output (``DIR``): ``league.csv`` (one row per family and arm), ``report.md``,
``learning_curves.png``, ``league.png``, and beside them what produced them
(``suite.yaml`` as given, ``worlds/``, ``grids/``, ``runs/``).
"""

from __future__ import annotations

import hashlib
import json
import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from sins.errors import InputError
from sins.fileio import atomic_write_bytes, atomic_write_text, ensure_directory, file_lock
from sins.league.headroom import headroom_arms
from sins.league.measures import (
    ALPHA,
    Pairwise,
    Summary,
    headroom_share,
    pairwise,
    summarise,
)
from sins.league.suite import Arm, Family, Suite, load_suite, slug

LOCK_FILE = ".compare.lock"
IDENTITY_FILE = "suite.json"
GENERATED = ".generated"
"""``DIR/worlds/.generated/``: every generated world by what made it (a rerun reads them
instead of generating them again)."""
LEAGUE_COLUMNS = (
    "family", "arm", "learner", "worlds", "learners", "trials",
    "early_median", "early_lo", "early_hi", "early_success",
    "late_median", "late_lo", "late_hi", "late_success", "late_success_lo", "late_success_hi",
    "ratio", "ratio_lo", "ratio_hi", "p", "p_holm", "verdict",
    "vs_fixed", "headroom_share", "barn_success", "barn_score",
)
"""``league.csv``'s columns: per family and arm, the early and late medians (s) with
their 95 % intervals over worlds, success rates, the Hodges–Lehmann ratio of late times
against the reference with its interval, Mann–Whitney p (raw and Holm-corrected), the
verdict, the late median relative to the fixed gains, the share of the headroom
captured, and in a family of BARN worlds the challenge's success (at the goal, no
collision) and mean score of the late trials."""


@dataclass(frozen=True)
class CompareProgress:
    """What the progress callback is told: at the start of each sweep and after every
    trial (``trials_done`` of ``trials_total``, counting what earlier runs finished)."""

    trials_done: int
    trials_total: int
    family: str
    arm: str
    event: str = "trial"


@dataclass
class LeagueResult:
    """What :func:`run_compare` wrote and found."""

    out: Path
    suite: Suite
    table: pd.DataFrame
    trials: pd.DataFrame
    trials_run: int = 0
    files: list[Path] = field(default_factory=list)


def _identity(suite: Suite, text: bytes) -> dict[str, Any]:
    return {"format": "sins-league", "version": 1,
            "suite_sha256": hashlib.sha256(text).hexdigest(), "quick": suite.quick}


def _check_identity(out: Path, identity: dict[str, Any]) -> None:
    path = out / IDENTITY_FILE
    if not path.exists():
        return
    try:
        held = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise InputError(
            f"{path}: not a league's identity file; use another output directory"
        ) from None
    if held != identity:
        if held.get("suite_sha256") == identity["suite_sha256"]:
            kinds = {True: "--quick", False: "full"}
            raise InputError(
                f"{out} holds the {kinds[bool(held.get('quick'))]} league of this suite; "
                f"use another output directory for the {kinds[identity['quick']]} one"
            )
        raise InputError(f"{out} holds a league of another suite file; use another output "
                         "directory")


def grid_document(suite: Suite, family: Family) -> dict[str, Any]:
    """The sweep grid of one family: its judging worlds (named relative to the grid) × the
    suite's arms (:meth:`Suite.arm_config`) × ``learners`` learners."""
    return {
        "version": 2,
        "base": suite.family_config(family),
        "arms": {arm.label: suite.arm_config(arm) for arm in family.arms},
        "worlds": [f"../worlds/{slug(family.name)}/{w.name}.yaml" for w in family.judging],
        "learners": suite.learners,
        "trials": suite.trials,
        "seed": suite.seed,
    }


def run_compare(
    suite_path: Path,
    out: Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    progress: Callable[[CompareProgress], None] | None = None,
) -> LeagueResult:
    """Run (or continue) the league of ``suite_path`` into ``out`` and write its table,
    report and figures. ``workers`` / ``scheduler`` / ``batch`` go to every sweep (they
    change no number). Raises :class:`InputError` for a bad suite (nothing written) or
    an ``out`` holding another league; ``KeyboardInterrupt`` propagates with every
    finished trial kept, and the same call continues."""
    from sins.sweep import run_sweep
    from sins.sweep.executors import LocalPool

    cache = out / "worlds" / GENERATED
    suite = load_suite(suite_path, quick, cache if cache.is_dir() else None)
    text = suite_path.read_bytes()
    if suite.headroom is not None and any(f.development for f in suite.families):
        from sins.policy.search import train_policy  # noqa: F401 (needs gymnasium: say so now)
    identity = _identity(suite, text)
    _check_identity(out, identity)
    ensure_directory(out)
    total = suite.n_trials
    per_sweep = suite.learners * suite.trials
    with file_lock(out / LOCK_FILE, f"{out} is in use by another sins compare"):
        _check_identity(out, identity)
        atomic_write_text(out / IDENTITY_FILE, json.dumps(identity, indent=2) + "\n")
        atomic_write_bytes(out / "suite.yaml", text)
        for family in suite.families:
            for w, recipe in zip(family.judging, family.recipes, strict=True):
                path = out / "worlds" / slug(family.name) / f"{w.name}.yaml"
                if not path.exists() or path.read_text(encoding="utf-8") != w.text:
                    ensure_directory(path.parent)
                    atomic_write_text(path, w.text)
                if recipe.generator is not None and not (cache / f"{recipe.key}.yaml").exists():
                    ensure_directory(cache)
                    atomic_write_text(cache / f"{recipe.key}.yaml", w.text)
        families = []
        for family in suite.families:
            def searching(name: str, generation: int, f: str = family.name) -> None:
                if progress is not None:
                    progress(CompareProgress(0, total, f, f"{name}: generation {generation}",
                                             "headroom"))

            extra = headroom_arms(suite, family, out, searching)
            families.append(replace(family, arms=family.arms + extra))
        suite = replace(suite, families=tuple(families))
        total = suite.n_trials
        pool = LocalPool(workers, persistent=True) if scheduler is None else None
        offset, ran = 0, 0
        try:
            for family in suite.families:
                grid = out / "grids" / f"{slug(family.name)}.yaml"
                ensure_directory(grid.parent)
                header = f"# sins compare: family {family.name!r}, every arm\n"
                doc = yaml.safe_dump(grid_document(suite, family), sort_keys=False)
                atomic_write_text(grid, header + doc)
                span: list[int] = []  # the sweep's trials done at its start, and now

                def tell(p: Any, base: int = offset, f: str = family.name,
                         span: list[int] = span) -> None:
                    if not span:
                        span.append(p.trials_done)
                    span[1:] = [p.trials_done]
                    if progress is not None:
                        progress(CompareProgress(base + p.trials_done, total, f,
                                                 p.last_label or "",
                                                 "start" if p.event == "start" else "trial"))

                run_sweep(
                    grid, out / "runs" / slug(family.name),
                    workers=None if pool is not None else workers, scheduler=scheduler,
                    batch=batch, progress=tell, executor=pool,
                )
                ran += span[-1] - span[0] if span else 0
                offset += len(family.judging) * len(family.arms) * per_sweep
        finally:
            if pool is not None:
                pool.close()
        trials = collect_trials(suite, out)
        table = league_table(suite, trials)
        files = write_outputs(suite, out, table, trials)
    return LeagueResult(out, suite, table, trials, ran, files)


def collect_trials(suite: Suite, out: Path) -> pd.DataFrame:
    """Every trial of the league: the families' sweeps' ``trials.csv`` rows (with their
    ``arm`` column) and a ``family`` column, in suite order."""
    frames = []
    for family in suite.families:
        frame = pd.read_csv(out / "runs" / slug(family.name) / "trials.csv",
                            dtype={"arm": str, "world": str})
        frame.insert(0, "family", family.name)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def _seed(*parts: str) -> int:
    return zlib.crc32("\x1f".join(parts).encode("utf-8"))


def _block(rows: pd.DataFrame, first: int, last: int, seed: int) -> Summary:
    held = rows[(rows["trial"] >= first) & (rows["trial"] <= last)]
    by_world = [g for _, g in held.groupby("world", sort=True)]
    return summarise([g["time"].to_numpy() for g in by_world],
                     [g["reached"].astype(bool).to_numpy() for g in by_world], seed)


def _late(suite: Suite) -> tuple[int, int]:
    return suite.trials - suite.late + 1, suite.trials


def league_table(suite: Suite, trials: pd.DataFrame) -> pd.DataFrame:
    """The league: one row per family and arm (:data:`LEAGUE_COLUMNS`)."""
    first, last = _late(suite)
    rows: list[dict[str, Any]] = []
    pairs: list[tuple[np.ndarray, np.ndarray]] = []
    at: list[int] = []
    for family in suite.families:
        held = trials[trials["family"] == family.name]
        ref = held[held["arm"] == suite.reference]
        ref_late = ref[ref["trial"] >= first]["time"].to_numpy()
        fixed = fixed_baseline(family.arms)
        fixed_late = float("nan")
        if fixed is not None:
            f_rows = held[(held["arm"] == fixed) & (held["trial"] >= first)]
            fixed_late = float(np.median(f_rows["time"]))
        for arm in family.arms:
            mine = held[held["arm"] == arm.label]
            early = _block(mine, 1, suite.early, _seed(family.name, arm.label, "early"))
            late = _block(mine, first, last, _seed(family.name, arm.label, "late"))
            row: dict[str, Any] = {
                "family": family.name, "arm": arm.label, "learner": arm.kind,
                "worlds": late.worlds, "learners": suite.learners, "trials": suite.trials,
                "early_median": early.median, "early_lo": early.median_ci[0],
                "early_hi": early.median_ci[1], "early_success": early.success,
                "late_median": late.median, "late_lo": late.median_ci[0],
                "late_hi": late.median_ci[1], "late_success": late.success,
                "late_success_lo": late.success_ci[0], "late_success_hi": late.success_ci[1],
                "ratio": math.nan, "ratio_lo": math.nan, "ratio_hi": math.nan,
                "p": math.nan, "p_holm": math.nan, "verdict": "reference",
                "vs_fixed": late.median / fixed_late,
                "headroom_share": math.nan,
                **_barn(family, mine[mine["trial"] >= first]),
            }
            if arm.label != suite.reference:
                pairs.append((ref_late, mine[mine["trial"] >= first]["time"].to_numpy()))
                at.append(len(rows))
            rows.append(row)
    for i, result in zip(at, pairwise(pairs), strict=True):
        rows[i].update(_pair_columns(result))
    table = pd.DataFrame(rows, columns=list(LEAGUE_COLUMNS))
    return _with_headroom(suite, table, trials)


def _barn(family: Family, late: pd.DataFrame) -> dict[str, float]:
    """The BARN challenge's success rate and mean score of ``late`` trials, in a family
    whose every world carries its optimal time (an imported BARN world); NaN otherwise."""
    from sins.maps.barn_metric import barn_score

    held = {w.name: (w.world.generator or {}).get("optimal_time") for w in family.judging}
    optimal = {name: v for name, v in held.items() if isinstance(v, float)}
    if not held or len(optimal) < len(held):
        return {"barn_success": math.nan, "barn_score": math.nan}
    success = late["reached"].astype(bool) & (late["collisions"] == 0)
    scores = [
        barn_score(bool(ok), float(t), optimal[str(w)])
        for ok, t, w in zip(success, late["time"], late["world"], strict=True)
    ]
    return {"barn_success": float(success.mean()), "barn_score": float(np.mean(scores))}


def fixed_baseline(arms: tuple[Arm, ...]) -> str | None:
    """The arm the league measures against as *the fixed gains*: the best fixed gains
    found offline (a ``tuned`` arm) when there is one, else the first ``fixed`` arm."""
    for kind in ("tuned", "fixed"):
        for arm in arms:
            if arm.kind == kind:
                return arm.label
    return None


def _pair_columns(result: Pairwise) -> dict[str, Any]:
    c = result.comparison
    lo, hi = c.ci
    return {"ratio": c.ratio, "ratio_lo": lo, "ratio_hi": hi, "p": c.p,
            "p_holm": result.p_holm, "verdict": result.verdict}


def _with_headroom(suite: Suite, table: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    """The share of the gap between the starting gains (the family's first ``fixed`` arm:
    the configuration's ``params``) and the best found offline (the faster late of its
    ``tuned`` and ``policy`` arms: the best fixed gains and situation-dependent policy, as
    issue 29 measures the headroom) each arm captures — where there is a gap to share:
    that arm's late trials faster than the start's by the league's own test (Mann–Whitney
    p below :data:`~sins.league.measures.ALPHA`, uncorrected: a property of the family,
    not one of the table's comparisons). Without one, every share is blank."""
    from sins.reproduce.stats import compare

    out = table.copy()
    first, _ = _late(suite)
    for family in suite.families:
        starts = [a.label for a in family.arms if a.kind == "fixed"]
        bests = [a.label for a in family.arms if a.kind in ("tuned", "policy")]
        if not starts or not bests:
            continue
        rows = out["family"] == family.name
        late = dict(zip(out.loc[rows, "arm"], out.loc[rows, "late_median"], strict=True))
        fastest = min(bests, key=lambda label: late[label])  # the first of equals
        held = trials[(trials["family"] == family.name) & (trials["trial"] >= first)]
        gap = compare(held.loc[held["arm"] == starts[0], "time"].to_numpy(),
                      held.loc[held["arm"] == fastest, "time"].to_numpy(), "median", ALPHA)
        if not (gap.p < ALPHA and gap.ratio < 1.0):
            continue
        start, best = late[starts[0]], late[fastest]
        out.loc[rows, "headroom_share"] = [
            headroom_share(start, late[a], best) for a in out.loc[rows, "arm"]
        ]
    return out


def write_outputs(suite: Suite, out: Path, table: pd.DataFrame, trials: pd.DataFrame) -> list[Path]:
    """``league.csv``, ``report.md`` and the figures, each written atomically."""
    from sins.league.figures import league_chart, learning_curves
    from sins.league.report import report_markdown

    csv_path = out / "league.csv"
    atomic_write_text(csv_path, table.to_csv(index=False, float_format="%.6g"))
    curves = learning_curves(suite, trials, out / "learning_curves.png")
    chart = league_chart(suite, table, out / "league.png")
    report = out / "report.md"
    atomic_write_text(report, report_markdown(suite, table, [curves, chart]))
    return [csv_path, report, curves, chart]
