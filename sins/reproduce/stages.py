"""``reproduce()``: run the plan stage by stage, then write the reproduction report.

Every simulated stage is an ordinary sweep (:func:`sins.sweep.run_sweep`) into
``OUT/<stage>/`` and, where the paper analysed it, an ordinary analysis
(:func:`sins.analysis.analyze`) into ``OUT/<stage>/report/``. Interrupted at any point,
the same call continues: each sweep keeps its finished learners, each emulated learner
that finished is kept, and the cheap parts (analyses, Fig. 2, the report) are redone.
A lock keeps two reproductions out of one directory.
"""

from __future__ import annotations

import json
import logging
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from sins.errors import InputError
from sins.fileio import atomic_write_text, file_lock
from sins.reproduce.plan import (
    Plan,
    PlanSize,
    Stage,
    StageResult,
    build_plan,
    robustness_experience,
)
from sins.reproduce.provenance import git_revision
from sins.sweep.executors import LocalPool

log = logging.getLogger(__name__)

PLAN_FILE = "plan.json"
TIMINGS_FILE = "timings.json"
REVISIONS_FILE = "revisions.json"
"""The git revision that last ran each stage's trials."""
"""Wall seconds of each stage when it last ran trials (a resumed stage keeps its time)."""
LOCK_FILE = ".reproduce.lock"
REPORT_FILE = "reproduction.md"


@dataclass(frozen=True)
class ReproduceProgress:
    """What the progress callback is told: trials done over the whole plan, and, once per
    stage, that the stage finished — what it ran and how long it took — so a display that
    cannot redraw a bar (a pipe, a log) can still show the plan advancing."""

    stage: str
    title: str
    done: int
    total: int
    finished: bool = False
    """This report closes its stage (its analysis and what later stages take from it done)."""
    ran: int = 0
    """When ``finished``: trials the stage ran in this call."""
    kept: int = 0
    """When ``finished``: trials kept from an earlier, interrupted call (not run again)."""
    seconds: float = 0.0
    """When ``finished``: wall seconds the stage took in this call."""


ProgressCallback = Callable[[ReproduceProgress], None]


@dataclass
class Reproduction:
    """What :func:`reproduce` wrote."""

    out: Path
    report: Path
    plan: Plan
    stages: dict[str, StageResult]
    context: dict[str, Any]
    findings: pd.DataFrame
    files: list[Path]
    wall_time: float


def _read_timings(path: Path) -> dict[str, float]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {str(k): float(v) for k, v in data.items()
            if isinstance(v, int | float) and 0 <= v < 1e7}


def _read_revisions(path: Path) -> dict[str, str]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {str(k): str(v)[:64] for k, v in data.items()}


def _plan_identity(plan: Plan) -> dict[str, Any]:
    return {"format": "sins-reproduction", "version": 1, "size": plan.size.name,
            "config": plan.config, "base": plan.base}


def _check_out(out: Path, plan: Plan) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a directory; choose another output")
    marker = out / PLAN_FILE
    if marker.exists():
        try:
            old = json.loads(marker.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise InputError(
                f"{marker}: unreadable ({err}); remove it or choose another output"
            ) from None
        if old != _plan_identity(plan):
            raise InputError(
                f"{out} holds a reproduction of another plan ({old.get('size')}, config "
                f"{old.get('config')!r}); choose another output directory"
            )


def reproduce(
    out: Path,
    *,
    quick: bool = False,
    config: str = "paper",
    workers: int | None = None,
    scheduler: str | None = None,
    alpha: float = 0.05,
    progress: ProgressCallback | None = None,
    size: PlanSize | None = None,
) -> Reproduction:
    """Run every study of the paper's section 5 into ``out`` and write
    ``out/reproduction.md`` (with its figures and CSVs).

    ``quick`` runs the same plan at a reduced size; ``config`` is the configuration
    reproduced (a shipped name such as ``paper`` or ``default``, or a YAML file);
    ``workers`` / ``scheduler`` go to every sweep. ``progress`` is told the trials done
    over the whole plan and, as each stage finishes, what it ran; ``size`` replaces the
    full or quick plan's size (tests use tiny plans). Raises
    :class:`sins.errors.InputError` before anything runs for a bad configuration or
    output directory; rerun the same call to continue after an interruption.
    """
    from sins.reproduce.report import write_report

    if not 0.0 < alpha < 1.0:
        raise InputError(f"alpha must be in (0, 1), got {alpha}")
    t0 = wallclock.perf_counter()
    out = Path(out)
    if size is None:
        size = PlanSize.quick() if quick else PlanSize.full()
    plan = build_plan(size, config)
    _check_out(out, plan)
    with file_lock(out / LOCK_FILE, f"{out} is in use by another sins reproduce"):
        atomic_write_text(out / PLAN_FILE, json.dumps(_plan_identity(plan), indent=2) + "\n")
        runner = _Runner(plan, out, workers, scheduler, alpha, progress)
        runner.run()
        findings, files = write_report(plan, runner.results, runner.context, out, alpha,
                                       wallclock.perf_counter() - t0)
    return Reproduction(out=out, report=out / REPORT_FILE, plan=plan, stages=runner.results,
                        context=runner.context, findings=findings, files=files,
                        wall_time=wallclock.perf_counter() - t0)


class _Runner:
    def __init__(self, plan: Plan, out: Path, workers: int | None, scheduler: str | None,
                 alpha: float, progress: ProgressCallback | None) -> None:
        self.plan, self.out, self.workers, self.scheduler = plan, out, workers, scheduler
        self.alpha = alpha
        self.progress = progress
        self.results: dict[str, StageResult] = {}
        self.context: dict[str, Any] = {}
        self.offset = 0
        self.ran = False
        """Whether the current stage ran anything (not only resumed)."""
        self.trials_run = 0
        """Trials the current stage ran in this call (what its finished report says)."""
        self.pool: LocalPool | None = None
        """The worker processes every sweep stage runs on (local runs)."""

    def tell(self, stage: Stage, done_in_stage: int) -> None:
        if self.progress is not None:
            self.progress(ReproduceProgress(stage.name, stage.title,
                                            self.offset + min(done_in_stage, stage.trials),
                                            self.plan.total_trials))

    def tell_finished(self, stage: Stage, seconds: float) -> None:
        if self.progress is not None:
            ran = min(self.trials_run, stage.trials)
            self.progress(ReproduceProgress(stage.name, stage.title, self.offset + stage.trials,
                                            self.plan.total_trials, finished=True, ran=ran,
                                            kept=stage.trials - ran, seconds=seconds))

    def run(self) -> None:
        # One pool of worker processes for every sweep stage (started once, not per stage).
        self.pool = LocalPool(self.workers, persistent=True) if self.scheduler is None else None
        try:
            self._run_stages()
        finally:
            if self.pool is not None:
                self.pool.close()

    def _run_stages(self) -> None:
        timings = self.out / TIMINGS_FILE
        seconds: dict[str, float] = _read_timings(timings)
        self.context["stage_seconds"] = seconds
        revisions = _read_revisions(self.out / REVISIONS_FILE)
        self.context["stage_revisions"] = revisions
        for stage in self.plan.stages:
            t0 = wallclock.perf_counter()
            # the revision the stage starts with: its workers import that code, and a
            # commit made while it runs did not run it
            revision = git_revision()
            self.ran = False
            self.trials_run = 0
            self.tell(stage, 0)
            if stage.kind == "sweep":
                result = self.sweep(stage)
            elif stage.kind == "emulated":
                from sins.reproduce.emulated import run_emulated

                told: list[int] = []  # the first report is what an earlier call finished

                def tell(k: int, s: Stage = stage, told: list[int] = told) -> None:
                    told.append(k)
                    self.tell(s, k)

                result = run_emulated(self.plan, stage, self.out / stage.name, tell)
                self.ran = bool(result.extra.get("ran"))
                self.trials_run = stage.trials - told[0] if told else 0
            else:
                from sins.reproduce.paths import run_paths

                result = run_paths(self.plan, stage, self.out / stage.name,
                                   self.results["study1"])
                self.trials_run = stage.trials  # its few trials are run again every time
            self.results[stage.name] = result
            self.decide(stage.name, result)
            elapsed = wallclock.perf_counter() - t0
            self.tell_finished(stage, elapsed)
            self.offset += stage.trials
            if self.ran or stage.name not in seconds:
                seconds[stage.name] = elapsed
                atomic_write_text(timings, json.dumps(seconds, indent=2) + "\n")
                revisions[stage.name] = revision
                atomic_write_text(self.out / REVISIONS_FILE,
                                  json.dumps(revisions, indent=2) + "\n")

    def sweep(self, stage: Stage) -> StageResult:
        from sins.analysis import AnalysisOptions, analyze
        from sins.sweep import run_sweep

        assert stage.build is not None
        grid = stage.build(self.context)
        grid_path = self.out / "grids" / f"{stage.name}.yaml"
        header = f"# sins reproduce: {stage.title} (paper {stage.section})\n"
        atomic_write_text(grid_path, header + yaml.safe_dump(grid, sort_keys=False))
        directory = self.out / stage.name

        def on_progress(p: Any) -> None:
            self.tell(stage, p.done * p.trials_per_learner)

        pool = self.pool
        summary = run_sweep(grid_path, directory,
                            workers=None if pool is not None else self.workers,
                            scheduler=self.scheduler, save_libraries=stage.save_libraries,
                            progress=on_progress, executor=pool)
        self.ran = summary.learners_run > 0
        self.trials_run = summary.trials_run
        trials = pd.read_csv(directory / "trials.csv")
        analysis = None
        if stage.analyse:
            options = AnalysisOptions(alpha=self.alpha,
                                      surface_experience=stage.surface_experience)
            analysis = analyze(directory, options=options)
        return StageResult(stage, directory, trials, analysis)

    def decide(self, name: str, result: StageResult) -> None:
        """What later stages take from this one."""
        if name == "study1":
            self.context["robustness_config"] = best_configuration(
                result, robustness_experience(self.plan.size))
        elif name == "tuning":
            self.context["tuned_params"] = tuned_params(result.trials)


def best_configuration(result: StageResult, experience: int) -> dict[str, int]:
    """Max cases and max case size that study 1's model puts best at ``experience``:
    its stationary point when that is an interior minimum, else the minimum over the
    design region (the paper took the stationary point, 5.5). Without a surface, the
    best observed cell at that experience."""
    table = None
    if result.analysis is not None:
        table = result.analysis.tables.get("surface")
    if table is not None and len(table):
        rows = table[table["experience"].astype(float) == float(experience)]
        if len(rows):
            row = rows.iloc[0]
            if row["verdict"] == "minimum" and bool(row["inside"]):
                c, s = row["stationary_max_cases"], row["stationary_max_case_size"]
            else:
                c, s = row["best_max_cases"], row["best_max_case_size"]
            return {"max_cases": max(1, round(float(c))), "max_case_size": max(2, round(float(s)))}
    trials = result.trials
    at = trials[trials["experience"] == experience]
    medians = at.groupby(["max_cases", "max_case_size"])["time"].median()
    best: Any = medians.idxmin()
    return {"max_cases": int(best[0]), "max_case_size": int(best[1])}


PARAM_COLUMNS = ("obstacle_gain", "goal_gain", "noise_gain", "noise_persistence")


def tuned_params(trials: pd.DataFrame) -> dict[str, float]:
    """The fixed gains with the lowest median time in the tuning grid (ties: the lower
    mean time, then the first cell)."""
    columns = [f"params.{n}" for n in PARAM_COLUMNS if f"params.{n}" in trials.columns]
    if not columns:
        raise InputError("the tuning sweep varied no gain")
    stats = trials.groupby("cell").agg(median=("time", "median"), mean=("time", "mean"))
    best = int(stats.sort_values(["median", "mean"], kind="stable").index[0])
    row = trials[trials["cell"] == best].iloc[0]
    from sins.config import SinsConfig

    params = SinsConfig().params.model_dump()
    for name in PARAM_COLUMNS:
        if f"params.{name}" in trials.columns:
            params[name] = float(row[f"params.{name}"])
    return params
