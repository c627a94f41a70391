"""``sins compare`` end to end (issue 28): the league of a tiny suite, the same
``league.csv`` whatever the workers, after an interruption continued by the same call,
and bad input one line, exit 2, nothing written."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from league_helpers import TINY_SUITE, write_suite
from typer.testing import CliRunner

from sins.cli import app
from sins.league import CompareProgress, run_compare
from sins.league.compare import LEAGUE_COLUMNS


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "league.csv").open(encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_the_league_has_a_row_per_family_and_arm_and_its_files(
    reference: tuple[Path, Path],
) -> None:
    _, out = reference
    rows = _rows(out)
    assert list(rows[0]) == list(LEAGUE_COLUMNS)
    assert [(r["family"], r["arm"]) for r in rows] == [
        (f, a) for f in ("small", "file") for a in ("SINS", "LM", "fixed")
    ]
    assert {r["verdict"] for r in rows if r["arm"] == "SINS"} == {"reference"}
    assert all(r["verdict"] in ("faster", "no difference", "slower")
               for r in rows if r["arm"] != "SINS")
    assert all(float(r["vs_fixed"]) == 1.0 for r in rows if r["arm"] == "fixed")
    for name in ("report.md", "learning_curves.png", "league.png"):
        assert (out / name).stat().st_size > 0
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## small" in report and "## file" in report and "(one world)" in report


def test_two_workers_give_the_same_league(reference: tuple[Path, Path], tmp_path: Path,
                                          serial_sweeps: None) -> None:
    suite, out = reference
    run_compare(suite, tmp_path / "two", workers=2, batch=1)
    assert (tmp_path / "two" / "league.csv").read_bytes() == (out / "league.csv").read_bytes()


def test_an_interrupted_league_continues_to_the_same_table(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    suite, out = reference
    seen: list[CompareProgress] = []

    def stop(p: CompareProgress) -> None:
        seen.append(p)
        if p.trials_done >= 30:
            raise KeyboardInterrupt

    cut = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        run_compare(suite, cut, workers=1, progress=stop)
    assert not (cut / "league.csv").exists()
    done = seen[-1].trials_done
    result = run_compare(suite, cut, workers=1)
    assert result.trials_run == seen[-1].trials_total - done  # no finished trial again
    assert (cut / "league.csv").read_bytes() == (out / "league.csv").read_bytes()
    rerun = run_compare(suite, cut, workers=1)
    assert rerun.trials_run == 0


runner = CliRunner()


@pytest.mark.parametrize(
    ("families", "message"),
    [
        ([{"name": "x", "generate": {"kind": "forest"}, "judging": [1]}], "unknown generator"),
        ([{"name": "x", "worlds": ["nowhere.yaml"]}], "nowhere.yaml"),
        ([{"name": "x", "generate": {"kind": "clutter", "clutter": 0.1}, "development": [1],
           "judging": [1]}], "judging seeds overlap development seeds (1)"),
    ],
)
def test_a_bad_suite_on_the_command_line_is_one_line_exit_2_and_nothing_written(
    tmp_path: Path, families: list[dict[str, object]], message: str
) -> None:
    suite = write_suite(tmp_path, {**TINY_SUITE, "families": families, "quick": {}})
    out = tmp_path / "out"
    result = runner.invoke(app, ["compare", str(suite), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert message in result.output and len(result.output.strip().splitlines()) == 1
    assert "Traceback" not in result.output
    assert not out.exists()


def test_another_suite_in_the_same_directory_is_refused(
    reference: tuple[Path, Path], tmp_path: Path
) -> None:
    _, out = reference
    other = write_suite(tmp_path, {**TINY_SUITE, "seed": 5})
    result = runner.invoke(app, ["compare", str(other), "--out", str(out)])
    assert result.exit_code == 2
    assert "holds a league of another suite file" in result.output
    quick = runner.invoke(app, ["compare", str(reference[0]), "--out", str(out), "--quick"])
    assert quick.exit_code == 2 and "holds the full league of this suite" in quick.output


HEADROOM = {"generations": 2, "population": 4, "episodes": 2, "evaluation": 2}


def test_the_headroom_searches_become_arms_of_families_with_development_worlds(
    tmp_path: Path,
) -> None:
    suite = write_suite(tmp_path, {**TINY_SUITE,
                                   "headroom": {"tuned": HEADROOM, "policy": HEADROOM}})
    out = tmp_path / "out"
    result = run_compare(suite, out, workers=1)
    small = result.table[result.table["family"] == "small"].set_index("arm")
    assert list(small.index) == ["SINS", "LM", "fixed", "tuned (offline)", "policy (offline)"]
    assert small.loc["tuned (offline)", "vs_fixed"] == 1.0  # the fixed baseline: tuned
    shares = small["headroom_share"]
    assert shares.isna().all() or (  # a gap to share: the policy closes it, the start not
        shares["policy (offline)"] == 1.0 and shares["fixed"] == 0.0)
    file_rows = result.table[result.table["family"] == "file"]
    assert list(file_rows["arm"]) == ["SINS", "LM", "fixed"]  # no development worlds
    files = sorted((out / "headroom" / "small").glob("*.npz"))
    assert [p.name for p in files] == ["policy.npz", "tuned.npz"]
    stamps = [p.stat().st_mtime_ns for p in files]
    again = run_compare(suite, out, workers=1)
    assert again.trials_run == 0 and [p.stat().st_mtime_ns for p in files] == stamps


def test_a_headroom_budget_beyond_the_limits_is_one_line(tmp_path: Path) -> None:
    suite = write_suite(tmp_path, {**TINY_SUITE, "headroom": {"policy": {
        **HEADROOM, "population": 1000, "episodes": 1000}}})
    result = runner.invoke(app, ["compare", str(suite), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and "headroom.policy" in result.output
    assert not (tmp_path / "out").exists()
