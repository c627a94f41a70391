"""Issue 11, *Resources* and *Bad values*: every absurd or malformed value is refused up
front with one line and exit 2, stating the limit; nothing is silently accepted."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from sins.cbr.library import MAX_EXPERIENCE, CaseLibrary, LibraryShape, save_library
from sins.cbr.settings import SinsSettings
from sins.cli import app
from sins.config import RangesConfig, check_number, load_config, read_yaml
from sins.errors import InputError
from sins.sim.generate import MAX_GRID_CELLS, is_solvable
from sins.sim.world import World, load_world

runner = CliRunner()


def one_line_error(result: Any, *fragments: str) -> str:
    """Exit 2, a single ``error: …`` line on stderr holding every fragment."""
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "internal error" not in lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def invoke(*args: object) -> Any:
    return runner.invoke(app, [str(a) for a in args])


# ------------------------------------------------------------------ the one range check


@pytest.mark.parametrize(
    "value", [float("nan"), float("inf"), -float("inf"), -1.0, 1e9, True, "3", None, 10**400]
)
def test_check_number_refuses_what_is_not_a_finite_number_in_range(value: Any) -> None:
    with pytest.raises(InputError, match=r"^x must be a finite number in \(0, 10\] m, got "):
        check_number(value, "x", 0.0, 10.0, low_open=True, unit="m")


def test_check_number_takes_integers_exactly() -> None:
    assert check_number(2**63 - 1, "seed", 0, 2**63 - 1, integer=True) == 2**63 - 1
    with pytest.raises(InputError, match="must be an integer in"):
        check_number(2**63, "seed", 0, 2**63 - 1, integer=True)
    with pytest.raises(InputError, match="must be an integer in"):
        check_number(1.5, "seed", 0, 10, integer=True)


# ------------------------------------------------------------------ YAML anywhere


def deep_yaml(depth: int = 50_000) -> str:
    return "a: " + "[" * depth + "]" * depth + "\n"


@pytest.mark.parametrize("text", [deep_yaml(), "a: " + "{b: " * 50_000 + "1" + "}" * 50_000])
def test_yaml_nested_50000_deep_is_malformed_not_a_crash(tmp_path: Path, text: str) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match="nested deeper than 64 levels"):
        read_yaml(path)


def test_deep_yaml_is_refused_by_every_command_that_reads_yaml(
    tmp_path: Path, tiny_world_file: Path
) -> None:
    deep = tmp_path / "deep.yaml"
    deep.write_text(deep_yaml(), encoding="utf-8")
    for args in (
        ("run", tiny_world_file, "--config", deep, "--out", tmp_path / "o"),
        ("run", deep, "--out", tmp_path / "o"),
        ("world", "show", deep, "-o", tmp_path / "w.png"),
        ("sweep", deep, "--out", tmp_path / "s"),
        ("robot", "calibration", "--check", deep),
    ):
        one_line_error(invoke(*args), "deep.yaml", "nested deeper")


def test_yaml_alias_bombs_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "bomb.yaml"
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"expands to more than 2,097,152 values \(aliases\)"):
        read_yaml(path)
    path.write_text("a: &a [1, 2]\nb: *a\n", encoding="utf-8")
    assert read_yaml(path) == {"a": [1, 2], "b": [1, 2]}  # a few aliases are fine


@pytest.mark.parametrize("target", ["/dev/zero", "fifo", "big"])
def test_yaml_that_is_not_a_small_regular_file_is_not_read(tmp_path: Path, target: str) -> None:
    path = tmp_path / "config.yaml"
    if target == "fifo":
        os.mkfifo(path)
    elif target == "big":
        path.write_bytes(b"# " + b"x" * (5 * 2**20) + b"\n")
    else:
        path.symlink_to(target)
    with pytest.raises(InputError, match=r"not a regular file|limit for a YAML file"):
        load_config(path)


@pytest.mark.parametrize("target", ["/dev/zero", "fifo"])
@pytest.mark.parametrize("command", ["analyze", "trace"])
def test_csv_that_is_not_a_regular_file_is_not_read(
    tmp_path: Path, target: str, command: str
) -> None:
    """``sins analyze`` and ``sins trace plot`` read CSVs as config files are read: a
    regular file of bounded size, never a device or a FIFO (which would read forever)."""
    path = tmp_path / ("trials.csv" if command == "analyze" else "trace.csv")
    if target == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to(target)
    if command == "analyze":
        result = invoke("analyze", tmp_path, "--out", tmp_path / "report")
    else:
        result = invoke("trace", "plot", path, "-o", tmp_path / "t.png")
    one_line_error(result, "not a regular file")


def test_a_csv_over_its_limit_is_not_read(tmp_path: Path, monkeypatch: Any) -> None:
    from sins.analysis.data import load_trials

    monkeypatch.setattr("sins.analysis.data.MAX_TRIALS_CSV_BYTES", 10)
    (tmp_path / "trials.csv").write_text("trial,time\n1,2.0\n")
    with pytest.raises(InputError, match=r"limit for a trials\.csv"):
        load_trials(tmp_path)


def test_booleans_are_not_numbers_in_a_config(write_yaml: Any) -> None:
    path = write_yaml("c.yaml", {"learner": {"max_cases": True}})
    with pytest.raises(InputError, match=r"learner\.max_cases: expected a number, got a boolean"):
        load_config(path)
    path = write_yaml("r.yaml", {"ranges": {"goal_gain": [True, 2]}})
    with pytest.raises(InputError, match=r"ranges\.goal_gain: expected a number"):
        load_config(path)


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("trial", "goal_tolerance", 1e9),
        ("trial", "time_limit", 1e12),
        ("robot", "radius", 1e6),
        ("params", "goal_gain", 1e300),
        ("learner", "max_cases", 10**7),
        ("version", None, -5),
    ],
)
def test_config_numbers_have_upper_bounds(
    write_yaml: Any, section: str, key: str | None, value: Any
) -> None:
    data: dict[str, Any] = {section: value} if key is None else {section: {key: value}}
    with pytest.raises(InputError, match=section):
        load_config(write_yaml("c.yaml", data))


def test_a_library_too_big_for_memory_is_refused_in_the_config(write_yaml: Any) -> None:
    path = write_yaml("c.yaml", {"learner": {"max_cases": 10_000, "max_case_size": 1000}})
    with pytest.raises(InputError, match=r"needs \d+ MiB, more than the 256 MiB limit"):
        load_config(path)


# ------------------------------------------------------------------ sins world generate


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--width", "nan", "width must be a finite number in (0, 200] m, got nan"),
        ("--width", "inf", "width must be a finite number in (0, 200] m, got inf"),
        ("--width", "1e7", "width must be a finite number in (0, 200] m"),
        ("--height", "-5", "height must be a finite number in (0, 200] m"),
        ("--min-gap", "nan", "min_gap must be a finite number in [0, 10] m, got nan"),
        ("--robot-radius", "-1", "robot_radius must be a finite number in (0, 2] m"),
        ("--robot-radius", "nan", "robot_radius must be a finite number in (0, 2] m, got nan"),
        ("--r-min", "1e-4", "r_min must be a finite number in [0.05, 200] m"),
        ("--clutter", "nan", "clutter must be a finite number in (0, 0.6)"),
    ],
)
def test_world_generate_refuses_bad_values(
    tmp_path: Path, option: str, value: str, message: str
) -> None:
    out = tmp_path / "w.yaml"
    one_line_error(invoke("world", "generate", "-o", out, f"{option}={value}"), message)
    assert not out.exists()


def test_world_generate_refuses_a_request_needing_too_many_obstacles(tmp_path: Path) -> None:
    args = ("--width", 200, "--height", 200, "--clutter", 0.5, "--r-min", 0.05, "--r-max", 0.1)
    one_line_error(
        invoke("world", "generate", "-o", tmp_path / "w.yaml", *args),
        "needs about 1,091,348 obstacles, more than the limit of 10,000",
    )


@pytest.mark.parametrize("kind", ["lab", "box-canyon"])
def test_options_a_kind_does_not_use_are_refused(tmp_path: Path, kind: str) -> None:
    result = invoke("world", "generate", "-o", tmp_path / "w.yaml", "--kind", kind, "--min-gap=nan")
    one_line_error(result, "--min-gap: not used by")


def test_a_world_file_beyond_the_arena_limit_is_refused(
    tmp_path: Path, write_yaml: Any, tiny_world_dict: dict[str, Any]
) -> None:
    tiny_world_dict["arena"] = {"width": 1e7, "height": 8.0}
    with pytest.raises(InputError, match=r"arena\.width: Input should be less than or equal"):
        load_world(write_yaml("huge.yaml", tiny_world_dict))


def test_the_solvability_grid_is_bounded() -> None:
    world = World(200.0, 200.0, np.array([1.0, 1.0]), np.array([199.0, 199.0]), np.empty((0, 3)))
    with pytest.raises(InputError, match=f"more than the limit of {MAX_GRID_CELLS:,}"):
        is_solvable(world, 0.3, resolution=0.01)


# ------------------------------------------------------------------ sins run


def test_params_without_values_are_refused(tmp_path: Path, tiny_world_file: Path) -> None:
    result = invoke("run", tiny_world_file, "--out", tmp_path / "o", "--params", ",,,")
    one_line_error(result, "--params", "no values")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--params", "1e300,1,1,1", "--params obstacle_gain must be a finite number in [0, 100]"),
        ("--params", "go=1,go=2", "obstacle_gain is given twice"),
        ("--trials", "100000000000", "--trials must be an integer in [1, 100000]"),
        ("--seed", str(2**64), "--seed must be an integer in [0, 9223372036854775807]"),
        ("--time-limit", "1e12", "--time-limit must be a finite number in (0, 86400] s"),
    ],
)
def test_run_refuses_out_of_range_values(
    tmp_path: Path, tiny_world_file: Path, option: str, value: str, message: str
) -> None:
    result = invoke("run", tiny_world_file, "--out", tmp_path / "o", f"{option}={value}")
    one_line_error(result, message)


def test_a_goal_tolerance_the_start_already_meets_is_refused(
    tmp_path: Path, tiny_world_file: Path, write_yaml: Any
) -> None:
    config = write_yaml("c.yaml", {"trial": {"goal_tolerance": 4.99}})
    big = write_yaml("big.yaml", {"format": "sins-world", "arena": {"width": 3, "height": 3},
                                  "start": [0.5, 0.5], "goal": [2.5, 2.5]})  # fmt: skip
    lib = tmp_path / "libs" / "lib.npz"
    result = invoke("run", big, "--config", config, "--out", tmp_path / "o", "--library", lib)
    one_line_error(result, "goal tolerance 4.99 m must be smaller than the start-goal distance")
    # Refused in sins.runner.prepare_run before anything is locked or created.
    assert not (tmp_path / "o").exists() and not (tmp_path / "libs").exists()


def test_experience_at_the_int64_limit_is_refused_on_load(
    tmp_path: Path, tiny_world_file: Path
) -> None:
    shape = LibraryShape.from_config(SinsSettings(), RangesConfig())
    library = CaseLibrary(shape)
    library.experience = 2**63 - 1
    path = tmp_path / "lib.npz"
    save_library(library, path)
    result = invoke("run", tiny_world_file, "--library", path, "--out", tmp_path / "o")
    one_line_error(result, f"experience {2**63 - 1} is outside 0..{MAX_EXPERIENCE}")


# ------------------------------------------------------------------ terminals


ESCAPE = "\x1b]0;pwned\x07\x1b[2J"


def test_world_names_with_escape_sequences_are_printed_inert(
    tmp_path: Path, tiny_world_file: Path
) -> None:
    hostile = tmp_path / f"{ESCAPE}[red]world.yaml"
    hostile.write_bytes(tiny_world_file.read_bytes())
    result = invoke(
        "run", hostile, "--out", tmp_path / "o", "--learner", "fixed", "--time-limit", 3
    )
    assert result.exit_code == 0, result.output
    assert "\x1b" not in result.output and "\x07" not in result.output
    assert "\\x1b]0;pwned\\x07" in result.stdout and "[red]world" in result.stdout
    result = invoke("world", "show", tmp_path / f"{ESCAPE}.yaml", "-o", tmp_path / "w.png")
    one_line_error(result, "\\x1b]0;pwned\\x07\\x1b[2J.yaml: no such file")


def test_library_metadata_with_escape_sequences_is_printed_inert(tmp_path: Path) -> None:
    import zipfile

    shape = LibraryShape.from_config(SinsSettings(), RangesConfig())
    path = tmp_path / "lib.npz"
    save_library(CaseLibrary(shape), path)
    spoiled = tmp_path / "evil.npz"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(spoiled, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "format.npy":
                import io

                buf = io.BytesIO()
                np.lib.format.write_array(buf, np.array(ESCAPE))
                data = buf.getvalue()
            dst.writestr(info.filename, data)
    line = one_line_error(invoke("library", "show", spoiled), "not a sins case library")
    assert "\x1b" not in line and "\x07" not in line
