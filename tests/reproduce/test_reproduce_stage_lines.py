"""``sins reproduce`` where no bar can be redrawn (a pipe, a log, ``CliRunner``): one line
per stage as it finishes; the library tells each stage's end through its progress hook."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pandas as pd
import pytest
from typer.testing import CliRunner

from sins.cli import app
from sins.reproduce import ReproduceProgress, build_plan

STAGES = (("study1", "Study 1", 6), ("robustness", "Robustness", 4), ("fig2", "Fig. 2", 3))


def _fake_reproduce(out: Path, *, progress: Any, **_: Any) -> Any:
    """A reproduction of three stages that reports as the real one does: progress within
    each stage, then the stage's finished report (robustness resumed half-way)."""
    total, done = sum(n for _, _, n in STAGES), 0
    for name, title, n in STAGES:
        progress(ReproduceProgress(name, title, done, total))
        progress(ReproduceProgress(name, title, done + n // 2, total))
        ran = n // 2 if name == "robustness" else n
        done += n
        progress(ReproduceProgress(name, title, done, total, finished=True, ran=ran,
                                   kept=n - ran, seconds=1.25))
    findings = pd.DataFrame({"verdict": ["agrees", "agrees", "differs"]})
    return SimpleNamespace(findings=findings, report=out / "reproduction.md", wall_time=90.0)


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    monkeypatch.delenv("COLUMNS", raising=False)
    monkeypatch.setattr("sins.reproduce.reproduce", _fake_reproduce)


def test_a_pipe_gets_one_plain_line_per_finished_stage(fake: None, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("FORCE_COLOR", "TTY_COMPATIBLE"):
        monkeypatch.delenv(name, raising=False)
    result = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert lines == [
        "study1: ran 6 trials in 1.2 s (6/13 trials of the plan) — Study 1",
        "robustness: ran 2 trials (2 kept from an earlier run) in 1.2 s (10/13 trials of the "
        "plan) — Robustness",
        "fig2: ran 3 trials in 1.2 s (13/13 trials of the plan) — Fig. 2",
    ]
    assert "3 findings: 2 agrees, 1 differs" in result.stdout


def test_a_terminal_gets_the_bar_and_no_stage_lines(fake: None, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TTY_COMPATIBLE", "1")  # rich treats the stream as a terminal
    result = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "13/13" in result.stderr
    assert "kept from" not in result.stderr and "ran 6 trials" not in result.stderr


def test_a_stage_that_kept_every_trial_says_so() -> None:
    from sins.cli.reproduce import stage_line

    p = ReproduceProgress("tuning", "A grid-tuned \x1b[31mfixed navigator", 8, 20,
                          finished=True, ran=0, kept=4, seconds=0.04)
    line = stage_line(p)
    assert line.startswith("tuning: kept its 4 trials from an earlier run in 0.0 s")
    assert "\x1b" not in line  # data text is shown inert


@pytest.mark.slow
def test_each_stage_reports_its_end_once_and_a_rerun_ran_nothing(tmp_path: Path) -> None:
    from sins.reproduce.plan import PlanSize
    from sins.reproduce.stages import _Runner

    size = replace(PlanSize.quick(), tuning={"obstacle_gain": (0.3, 0.5), "goal_gain": (2.0,),
                                             "noise_gain": (0.5,), "noise_persistence": (10.0,)},
                   tuning_learners=1, tuning_trials=1)
    full = build_plan(size, "default")
    plan = replace(full, stages=(full.stage("tuning"),))
    for expect_ran in (2, 0):
        seen: list[ReproduceProgress] = []
        _Runner(plan, tmp_path, 1, None, 0.05, seen.append).run()
        ends = [p for p in seen if p.finished]
        assert len(ends) == 1 and ends[0] is seen[-1]
        end = ends[0]
        assert (end.stage, end.ran, end.kept) == ("tuning", expect_ran, 2 - expect_ran)
        assert end.done == end.total == 2 and end.seconds >= 0
