"""Choosing the learner from the command line and in a sweep: one way (``--learner``,
``learner.kind``), the old spellings mapped with a warning, and bad input one line each
(issue 27)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from sins.cli import app
from sins.errors import InputError
from sins.sweep.grid import load_grid

ROOT = Path(__file__).resolve().parents[2]
WORLD = str(ROOT / "worlds" / "clutter15.yaml")
runner = CliRunner()


def _run(*args: str) -> Any:
    return runner.invoke(app, ["run", WORLD, "--time-limit", "5", *args])


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "trials.csv").open(encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--learner", "fixd"], "--learner: unknown learner 'fixd' (did you mean 'fixed'?)"),
        (["--learner", "momentum", "--library", "x.npz"],
         "Learning Momentum neither loads nor saves a case library: drop --library"),
        (["--learner", "fixed", "--trace", "t.csv"],
         "--trace records SINS' learning cycles; the fixed learner has none"),
        (["--learner", "momentum", "--static"],
         "choose the learner once: --learner momentum, --static fixed"),
    ],
)
def test_a_bad_learner_choice_is_one_line_and_exit_2(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "out"
    result = _run("--out", str(out), *[a.replace("x.npz", str(tmp_path / "x.npz")) for a in args])
    assert result.exit_code == 2, result.output
    assert message in result.stderr.replace(str(tmp_path) + "/", "")
    assert result.stderr.strip().splitlines()[-1].startswith("error:")
    assert not out.exists()


def test_a_key_of_another_learner_is_named(tmp_path: Path) -> None:
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump({"learner": {"kind": "fixed", "max_cases": 3}}))
    result = _run("--config", str(config), "--out", str(tmp_path / "out"))
    assert result.exit_code == 2
    assert "learner.max_cases: a setting of sins, not of fixed" in result.stderr


@pytest.mark.parametrize(
    ("args", "mode", "warning"),
    [
        (["--learner", "fixed"], "fixed", None),
        (["--learner", "momentum"], "momentum", None),
        (["--static"], "fixed", "warning: --static is deprecated; use --learner fixed"),
        (["--tuner", "momentum"], "momentum",
         "warning: --tuner is deprecated; use --learner momentum"),
    ],
)
def test_the_learner_is_chosen_once_and_is_the_rows_mode(
    tmp_path: Path, args: list[str], mode: str, warning: str | None
) -> None:
    out = tmp_path / "out"
    result = _run("--out", str(out), *args)
    assert result.exit_code == 0, result.output
    assert [r["mode"] for r in _rows(out)] == [mode]
    if warning is None:
        assert "warning" not in result.stderr
    else:
        assert warning in result.stderr
    written = yaml.safe_load((out / "config.yaml").read_text())
    assert written["learner"]["kind"] == mode


def test_learner_replaces_the_configs_learner_with_its_defaults(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert _run("--config", "paper", "--learner", "momentum", "--out", str(out)).exit_code == 0
    written = yaml.safe_load((out / "config.yaml").read_text())
    assert written["learner"]["strategy"] == "ballooning"
    assert written["navigator"]["avoid_past"]["gain"] == 0.0  # the rest is paper's
    assert _rows(out)[0]["max_cases"] == ""  # a SINS setting: not this learner's


def _grid(tmp_path: Path, factors: dict[str, Any], base: dict[str, Any] | None = None) -> Path:
    path = tmp_path / "grid.yaml"
    doc = {"version": 2, "worlds": [WORLD], "factors": factors, "learners": 1, "trials": 1}
    if base is not None:
        doc["base"] = base
    path.write_text(yaml.safe_dump(doc))
    return path


def test_a_sweep_varies_the_learner_as_one_factor(tmp_path: Path) -> None:
    grid = load_grid(_grid(tmp_path, {"learner.kind": ["sins", "momentum", "fixed"]}))
    assert [c.config.learner.kind for c in grid.cells] == ["sins", "momentum", "fixed"]
    assert [c.label() for c in grid.cells][2].endswith("mode=fixed")
    assert "mode" not in grid.extra_columns  # trials.csv's own column


@pytest.mark.parametrize(
    ("factors", "base", "message"),
    [
        ({"learner.kind": ["sins", "fixed"], "learner.max_cases": [10, 20]}, None,
         "sets learner.max_cases, a setting the fixed learner does not have"),
        ({"learner.max_cases": [10, 20], "learner.kind": ["sins", "fixed"]}, None,
         "sets learner.max_cases, a setting the fixed learner does not have"),
        ({"learner.kind": ["fixed", "momentum"], "params.goal_gain": [1.0, 1.0]}, None,
         "level 1.0 is listed twice"),
        ({"learner.kind": ["sins", "sins"]}, None, "level 'sins' is listed twice"),
        ({"learner.kind": ["sins", "nope"]}, None, "learner.kind: unknown learner 'nope'"),
        ({"learner.strategy": ["squeezing"]}, None,
         "learner.strategy: a setting of momentum, not of sins"),
    ],
)
def test_a_sweep_that_would_mislabel_learners_says_so(
    tmp_path: Path, factors: dict[str, Any], base: dict[str, Any] | None, message: str
) -> None:
    with pytest.raises(InputError) as err:
        load_grid(_grid(tmp_path, factors, base))
    assert message in str(err.value)


def test_two_spellings_of_one_level_are_refused(tmp_path: Path) -> None:
    dup = _grid(tmp_path, {"ranges.goal_gain": [[0.5, 2], [0.5, 2.0]]})
    with pytest.raises(InputError, match="listed twice"):
        load_grid(dup)


def test_a_learners_setting_is_a_factor_of_the_grids_learner(tmp_path: Path) -> None:
    """``learner.strategy`` is validated on the grid's own learner (its ``learner.kind``
    factor), not only on the base's."""
    grid = load_grid(_grid(tmp_path, {"learner.kind": ["momentum"],
                                      "learner.strategy": ["squeezing", "ballooning"]}))
    assert [c.config.learner.strategy for c in grid.cells] == ["squeezing", "ballooning"]
    with pytest.raises(InputError, match="a setting the sins learner does not have"):
        load_grid(_grid(tmp_path, {"learner.kind": ["momentum", "sins"],
                                   "learner.strategy": ["squeezing"]}))
