"""``sins run --library`` across invocations, its refusals, and ``sins library show/plot``,
through typer's test runner (``result.stderr`` is kept apart from ``result.stdout``)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from sins.cbr.library import load_library
from sins.cli import app

PNG = b"\x89PNG\r\n\x1a\n"
LIBRARY_COLUMNS = (
    "experience",
    "n_cases",
    "mean_case_length",
    "max_cases",
    "max_case_size",
    "representation",
    "adaptation",
    "reward",
    "world",
    "clutter",
)

runner = CliRunner()


def invoke(*args: object) -> Any:
    return runner.invoke(app, [str(a) for a in args])


def assert_ok(result: Any) -> None:
    assert result.exit_code == 0, (result.stdout, result.stderr, result.exception)


def assert_one_line_error(result: Any, *fragments: str) -> str:
    """Exit 2, exactly one line on stderr naming the problem, no traceback."""
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def learn(world: Path, library: Path, out: Path, *extra: object) -> Any:
    return invoke(
        "run", world, "--trials", 2, "--time-limit", 20, "--library", library, "--out", out, *extra
    )


@pytest.fixture
def learned(tmp_path: Path, tiny_world_file: Path) -> Path:
    """A library after one ``sins run --trials 2`` (experience 2)."""
    library = tmp_path / "lib.npz"
    assert_ok(learn(tiny_world_file, library, tmp_path / "d1"))
    return library


# ------------------------------------------------------------------ learning across invocations


def test_second_run_continues_the_library(tmp_path: Path, tiny_world_file: Path) -> None:
    library = tmp_path / "lib.npz"
    first = learn(tiny_world_file, library, tmp_path / "d1")
    assert_ok(first)
    rows1 = read_rows(tmp_path / "d1" / "trials.csv")
    assert [r["experience"] for r in rows1] == ["1", "2"]
    assert load_library(library).experience == 2

    second = learn(tiny_world_file, library, tmp_path / "d2")
    assert_ok(second)
    rows2 = read_rows(tmp_path / "d2" / "trials.csv")
    assert [r["experience"] for r in rows2] == ["3", "4"]
    assert [r["trial"] for r in rows2] == ["1", "2"]  # the run's own count restarts
    lib = load_library(library)
    assert lib.experience == 4
    for column in LIBRARY_COLUMNS:
        assert column in rows2[0], column
    last = rows2[-1]
    assert int(last["n_cases"]) == lib.n_cases >= 1
    assert float(last["mean_case_length"]) == pytest.approx(lib.mean_length, abs=1e-6)
    assert int(last["n_cases"]) >= int(rows1[-1]["n_cases"])  # cases carried over
    assert (last["max_cases"], last["max_case_size"]) == ("20", "10")
    assert (last["representation"], last["adaptation"], last["reward"]) == (
        "high",
        "stochastic",
        "external",
    )
    assert (last["world"], last["clutter"], last["mode"]) == ("tiny", "", "sins")
    assert "experience 4" in second.stdout


def test_fresh_starts_the_library_over(
    tmp_path: Path, tiny_world_file: Path, learned: Path
) -> None:
    assert_ok(learn(tiny_world_file, learned, tmp_path / "d2", "--fresh"))
    assert [r["experience"] for r in read_rows(tmp_path / "d2" / "trials.csv")] == ["1", "2"]
    assert load_library(learned).experience == 2


@pytest.mark.parametrize(
    ("choose", "warning"),
    [
        (["--learner", "fixed"], None),
        (["--static"], "warning: --static is deprecated; use --learner fixed"),
    ],
)
def test_fixed_gains_refuse_a_library_and_leave_it_alone(
    tmp_path: Path, tiny_world_file: Path, learned: Path, choose: list[str], warning: str | None
) -> None:
    before = learned.read_bytes()
    result = learn(tiny_world_file, learned, tmp_path / "d2", *choose)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert "fixed gains neither loads nor saves a case library: drop --library" in lines[-1]
    assert lines[:-1] == ([] if warning is None else [warning]), lines
    assert learned.read_bytes() == before
    assert not (tmp_path / "d2" / "trials.csv").exists()


# ------------------------------------------------------------------ refusals


def _directory(path: Path) -> None:
    path.mkdir()
    (path / "keep.txt").write_text("mine", encoding="utf-8")


def _text(path: Path) -> None:
    path.write_text("this is not a case library\n", encoding="utf-8")


def _truncated(path: Path, world: Path) -> None:
    assert_ok(learn(world, path, path.parent / "seed-run"))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def snapshot(path: Path) -> Any:
    if path.is_dir():
        return {p.name: p.read_bytes() for p in sorted(path.iterdir())}
    return path.read_bytes()


@pytest.mark.parametrize(
    ("kind", "fragment"),
    [("directory", "is a directory"), ("text", "not an .npz"), ("truncated", "lib.npz")],
)
def test_bad_library_is_refused_and_left_untouched(
    tmp_path: Path, tiny_world_file: Path, kind: str, fragment: str
) -> None:
    library = tmp_path / "lib.npz"
    if kind == "directory":
        _directory(library)
    elif kind == "text":
        _text(library)
    else:
        _truncated(library, tiny_world_file)
    before = snapshot(library)
    result = learn(tiny_world_file, library, tmp_path / "d")
    assert_one_line_error(result, fragment)
    assert snapshot(library) == before
    assert not (tmp_path / "d" / "trials.csv").exists()  # refused before any trial ran


def test_library_of_another_representation_is_refused(
    tmp_path: Path, tiny_world_file: Path, write_yaml: Any
) -> None:
    low = write_yaml("low.yaml", {"version": 4, "learner": {"representation": "low"}})
    library = tmp_path / "lib.npz"
    assert_ok(learn(tiny_world_file, library, tmp_path / "d1", "--config", low))
    assert load_library(library).shape.representation == "low"
    before = library.read_bytes()
    result = learn(tiny_world_file, library, tmp_path / "d2")
    assert_one_line_error(result, "representation", "'low'", "'high'")
    assert library.read_bytes() == before
    # with the matching config it continues
    assert_ok(learn(tiny_world_file, library, tmp_path / "d3", "--config", low))
    assert load_library(library).experience == 4


def test_a_library_of_position_reward_tables_is_shown_but_not_run(
    tmp_path: Path, tiny_world_file: Path, shape_of: Any
) -> None:
    """``reward_scope: position`` is gone from runs; its files still load for a look."""
    from sins.cbr.library import CaseLibrary, save_library

    library = tmp_path / "lib.npz"
    shape = shape_of(max_cases=20, max_case_size=10, reward_bins=8, reward_scope="position")
    save_library(CaseLibrary(shape), library)
    assert_ok(invoke("library", "show", library))
    before = library.read_bytes()
    result = learn(tiny_world_file, library, tmp_path / "d")
    assert_one_line_error(result, "reward_scope: position", "version 4 removed", "--fresh")
    assert library.read_bytes() == before
    assert not (tmp_path / "d" / "trials.csv").exists()


def test_library_file_must_end_in_npz(tmp_path: Path, tiny_world_file: Path) -> None:
    result = learn(tiny_world_file, tmp_path / "lib.bin", tmp_path / "d")
    assert_one_line_error(result, ".npz")
    assert not (tmp_path / "lib.bin").exists()


# ------------------------------------------------------------------ sins library show / plot


def test_library_show_prints_cases_and_experience(learned: Path) -> None:
    result = invoke("library", "show", learned)
    assert_ok(result)
    lib = load_library(learned)
    assert f"cases: {lib.n_cases} of 20" in result.stdout
    assert "experience: 2 trials" in result.stdout
    assert "representation: high" in result.stdout
    assert "most used" in result.stdout
    caption = [line for line in result.stdout.splitlines() if "match mean/sd:" in line]
    assert len(caption) == 1 and "pred mean:" in caption[0] and "lower is better" in caption[0]


def test_library_plot_writes_a_png(tmp_path: Path, learned: Path) -> None:
    png = tmp_path / "case.png"
    result = invoke("library", "plot", learned, "-o", png)
    assert_ok(result)
    assert png.read_bytes().startswith(PNG)
    assert "case" in result.stdout


def test_library_plot_rejects_a_case_out_of_range(tmp_path: Path, learned: Path) -> None:
    result = invoke("library", "plot", learned, "-o", tmp_path / "c.png", "--case", 999)
    assert_one_line_error(result, "--case 999")
    assert not (tmp_path / "c.png").exists()


@pytest.mark.parametrize("kind", ["missing", "text", "directory"])
def test_library_show_refuses_bad_files(tmp_path: Path, kind: str) -> None:
    path = tmp_path / "lib.npz"
    if kind == "text":
        _text(path)
    elif kind == "directory":
        _directory(path)
    assert_one_line_error(invoke("library", "show", path), "lib.npz")


def test_library_show_refuses_a_malformed_array_with_exit_2(tmp_path: Path, learned: Path) -> None:
    # numbers stored as text: a bad file (exit 2), not an internal error (exit 1)
    with np.load(learned, allow_pickle=False) as npz:
        arrays = {name: npz[name] for name in npz.files}
    arrays["cases"] = np.full(arrays["cases"].shape, "x")
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    assert_one_line_error(invoke("library", "show", bad), "bad.npz")
