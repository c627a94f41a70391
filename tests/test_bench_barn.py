"""The BARN check of issue 29 (``benchmarks/barn.py``): which worlds it takes, the league
it writes and the success it reports."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml

from benchmarks import barn as bench
from sins.league.suite import load_suite

ROOT = Path(__file__).resolve().parents[1]


def _folder(tmp_path: Path, numbers: list[int]) -> Path:
    folder = tmp_path / "BARN"
    folder.mkdir()
    for n in numbers:
        shutil.copy(ROOT / "worlds" / "barn" / "world_1.world", folder / f"world_{n}.world")
    (folder / "README.md").write_text("not a world\n", encoding="utf-8")
    return folder


def test_the_worlds_are_taken_by_number_without_the_leagues(tmp_path: Path) -> None:
    folder = _folder(tmp_path, [111, 13, 1, 3, 7])
    assert [p.name for p in bench.barn_worlds(folder, 3)] == [
        "world_3.world", "world_7.world", "world_13.world"]
    with pytest.raises(ValueError, match="holds 3 BARN worlds besides the league's, not 4"):
        bench.barn_worlds(folder, 4)


def test_the_suite_is_a_league_of_one_family_with_every_arm(tmp_path: Path) -> None:
    worlds = bench.barn_worlds(_folder(tmp_path, [3, 7]), 2)
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(bench.suite_document(worlds, 2)), encoding="utf-8")
    suite = load_suite(path)
    assert [f.name for f in suite.families] == ["barn"]
    assert [a.label for a in suite.arms] == [a["label"] for a in bench.ARMS]
    assert (suite.trials, suite.learners, suite.headroom) == (bench.TRIALS, 2, None)
    assert len(suite.families[0].judging) == 2


def test_success_needs_the_goal_and_no_collision() -> None:
    """One arm, two worlds: on world a trial 1 fails (a collision) and trials 6-10 all
    succeed; on world b all succeed but one late trial times out: trial 1 50 %, late 90 %,
    the change by world +40 %."""
    rows = []
    for world in ("a", "b"):
        for trial in range(1, bench.TRIALS + 1):
            collided = world == "a" and trial == 1
            timed_out = world == "b" and trial == 8
            rows.append({"arm": "SINS", "world": world, "trial": trial,
                         "reached": not timed_out, "collisions": int(collided),
                         "time": 100.0 if timed_out else 10.0})
    line = bench.report(pd.DataFrame(rows), {"a": 5.0, "b": 5.0})[2]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[0] == "SINS"
    assert cells[1].startswith("50%") and cells[2].startswith("90%")
    assert cells[3].startswith("+40.0%")
    assert cells[4] == "10.0" and cells[5] == f"{0.5 * 9 / 10:.3f}"


def test_worlds_no_arm_succeeds_on_are_counted() -> None:
    trials = pd.DataFrame({"world": ["a", "a", "b", "b", "c"], "reached": [1, 0, 0, 1, 0],
                           "collisions": [0, 0, 0, 2, 0]})
    assert bench._never(trials) == 2  # b reached only with a collision
