"""Issue 11 for sweeps: bad grid values, absurd grids, unusable ``--out`` and scheduler
addresses are refused at once with one line and exit 2; data text prints inert."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from sins.cli import app

runner = CliRunner()


def invoke(*args: object) -> Any:
    return runner.invoke(app, ["sweep", *(str(a) for a in args)])


def one_line_error(result: Any, *fragments: str) -> str:
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert "Traceback" not in result.output and "internal error" not in lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def generated(**world: Any) -> dict[str, Any]:
    spec = {"kind": "clutter", "clutter": [0.1], "seeds": [1], "width": 10.0, "height": 10.0}
    return {"worlds": [{**spec, **world}], "learners": 1, "trials": 1, "time_limit": 2}


@pytest.fixture
def grid_file(tmp_path: Path) -> Callable[[dict[str, Any]], Path]:
    def write(data: dict[str, Any]) -> Path:
        path = tmp_path / "grid.yaml"
        path.write_text(yaml.safe_dump(data), encoding="utf-8")
        return path

    return write


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"seeds": [-5]}, "worlds.0.seeds.0: Input should be greater than or equal to 0"),
        ({"seeds": [True]}, "boolean"),
        ({"clutter": [float("inf")]}, "worlds.0.clutter.0"),
        ({"width": float("nan")}, "worlds.0.width: Input should be a finite number"),
        ({"width": 1e7}, "worlds.0.width: Input should be less than or equal to 200"),
        ({"r_min": 1e-4}, "worlds.0.r_min"),
        ({"min_gap": float("nan")}, "worlds.0.min_gap"),
        ({"robot_radius": -1}, "worlds.0.robot_radius"),
    ],
)
def test_bad_world_specs_are_refused(
    grid_file: Callable[..., Path], tmp_path: Path, change: dict[str, Any], fragment: str
) -> None:
    one_line_error(invoke(grid_file(generated(**change)), "--out", tmp_path / "o"), fragment)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("factors", "fragment"),
    [
        ({"learner.max_cases": [True, 2]}, "level True: learner.max_cases: expected a number"),
        ({"learner.temperature": [2, False]}, "expected a number, got a boolean"),
        ({"learner.temperature": [float("inf")]}, "level inf: learner.temperature"),
        ({"learner.alpha": [float("nan")]}, "learner.alpha: Input should be a finite number"),
        ({"ranges.goal_gain": [[True, 2]]}, "expected a number"),
        ({"trial.goal_tolerance": [1e9]}, "trial.goal_tolerance"),
    ],
)
def test_bad_factor_levels_are_refused(
    grid_file: Callable[..., Path], tmp_path: Path, factors: dict[str, Any], fragment: str
) -> None:
    grid = grid_file({**generated(), "factors": factors})
    one_line_error(invoke(grid, "--out", tmp_path / "o"), fragment)


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 2**64}, "seed: Input should be less than or equal to 9223372036854775807"),
        ({"time_limit": float("inf")}, "time_limit"),
        ({"time_limit": 1e9}, "time_limit: Input should be less than or equal to 86400"),
        ({"learners": True}, "learners: expected a number"),
    ],
)
def test_bad_grid_numbers_are_refused(
    grid_file: Callable[..., Path], tmp_path: Path, change: dict[str, Any], fragment: str
) -> None:
    one_line_error(invoke(grid_file({**generated(), **change}), "--out", tmp_path / "o"), fragment)


def test_a_grid_of_a_million_cells_is_refused_before_anything_is_built(
    grid_file: Callable[..., Path], tmp_path: Path
) -> None:
    levels = [round(0.01 * (i + 1), 3) for i in range(1000)]
    grid = generated()
    grid["factors"] = {"learner.temperature": levels, "learner.alpha": levels}
    line = one_line_error(
        invoke(grid_file(grid), "--out", tmp_path / "o"),
        "1,000,000 cells (worlds × factor levels), more than the limit of 10,000",
    )
    assert "grid.yaml" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("learners", "trials", "fragment"),
    [(200_000, 1, "learners"), (1000, 2000, "2,000,000 trials")],
)
def test_too_many_learners_or_trials_are_refused(
    grid_file: Callable[..., Path], tmp_path: Path, learners: int, trials: int, fragment: str
) -> None:
    grid = {**generated(), "learners": learners, "trials": trials}
    one_line_error(invoke(grid_file(grid), "--out", tmp_path / "o"), fragment)


def test_a_goal_tolerance_the_start_meets_is_refused(
    grid_file: Callable[..., Path], tmp_path: Path
) -> None:
    grid = {**generated(width=4.0, height=4.0, r_min=0.1, r_max=0.2, min_gap=0.1)}
    grid["worlds"][0]["start"] = [1.0, 1.0]
    grid["worlds"][0]["goal"] = [3.0, 3.0]
    grid["base"] = {"trial": {"goal_tolerance": 4.0}}
    one_line_error(
        invoke(grid_file(grid), "--out", tmp_path / "o"),
        "goal tolerance 4 m must be smaller than the start-goal distance 2.83 m",
    )


def test_out_under_a_regular_file_is_refused(
    grid_file: Callable[..., Path], tmp_path: Path
) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("x", encoding="utf-8")
    one_line_error(
        invoke(grid_file(generated()), "--out", blocker / "sub"),
        "--out",
        "afile exists and is not a directory",
    )


def test_out_in_a_read_only_directory_is_refused(
    grid_file: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access  # root may write anywhere: ask as an ordinary user would

    def access(path: Any, mode: int, **kwargs: Any) -> bool:
        if Path(path) == locked and mode & os.W_OK:
            return False
        return real_access(path, mode, **kwargs)

    monkeypatch.setattr("sins.fileio.os.access", access)
    one_line_error(invoke(grid_file(generated()), "--out", locked / "o"), "is not writable")
    assert not (locked / "o").exists()


@pytest.mark.parametrize(
    ("address", "fragment"),
    [
        ("http://127.0.0.1:8787", "not http (that is the dashboard's protocol)"),
        ("https://example.org:443", "not https"),
        ("tcp://127.0.0.1:99999", "port 99999 is not in 1..65535"),
        ("localhost", "expected an address like tcp://HOST:PORT"),
    ],
)
def test_a_scheduler_address_that_cannot_work_is_refused_at_once(
    grid_file: Callable[..., Path],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    address: str,
    fragment: str,
) -> None:
    import distributed

    def no_client(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("a Dask client was started")

    monkeypatch.setattr(distributed, "Client", no_client)
    result = invoke(grid_file(generated()), "--out", tmp_path / "o", "--scheduler", address)
    one_line_error(result, fragment)


@pytest.mark.usefixtures("serial_sweeps")
def test_world_names_from_data_print_inert(tmp_path: Path, tiny_world_file: Path) -> None:
    hostile = tmp_path / "\x1b]0;pwned\x07[red]w.yaml"
    hostile.write_bytes(tiny_world_file.read_bytes())
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        yaml.safe_dump({"worlds": [hostile.name], "learners": 1, "trials": 1, "time_limit": 3}),
        encoding="utf-8",
    )
    result = invoke(grid, "--out", tmp_path / "o")
    assert result.exit_code == 0, result.output
    assert "\x1b" not in result.output and "\x07" not in result.output
    assert "\\x1b]0;pwned\\x07[red]w" in result.stdout
