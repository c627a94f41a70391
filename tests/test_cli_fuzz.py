"""Every numeric option, fed anything: the CLI exits 0 or 2, never 1, never a traceback.

Hypothesis throws floats (nan, ±inf, huge, negative, subnormal), integers of any size and
odd strings at each numeric option of ``sins world generate`` (clutter and mixed worlds),
``sins run``, ``sins sweep`` (through the values of a small grid), ``sins robot`` and
``sins robot emulate``.
A value is either refused with one line and exit 2, or accepted and the command
succeeds (or fails on a later, deliberate bad input: a missing port or world, exit 2).

Valid values that would only make a command *slow* (a day-long trial, a clutter the
generator must try hard to reach) are left out of the draws: they are covered by the
tests of those limits, not here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from sins.cli import app
from sins.config import MAX_SEED, MAX_TRIALS

runner = CliRunner()

FUZZ = settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

ODD_STRINGS = st.sampled_from(
    ["nan", "-nan", "inf", "-inf", "1e309", "-1e309", "1e-400", "", " ", "0x10", "1_0",
     "½", "٣", "\x1b[2J", "1,2", "true", "None", "9" * 400, "-0", "+5"]
)  # fmt: skip
FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)
INTS = st.integers(min_value=-(2**70), max_value=2**70)
ANY_NUMBER = st.one_of(FLOATS, INTS, ODD_STRINGS, st.text(max_size=6))


def as_arg(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)  # 'nan', 'inf', '1e+300'
    return str(value)


def finite_number(value: Any) -> float | None:
    """``value`` as a finite float when it reads as one, else ``None``."""
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return number if math.isfinite(number) else None


def outside(low: float, high: float) -> Callable[[Any], bool]:
    """Keep draws that are not numbers in ``[low, high]`` (those are the slow valid ones)."""

    def keep(value: Any) -> bool:
        number = finite_number(value)
        return number is None or not low <= number <= high

    return keep


def assert_exit_0_or_2(result: Any, args: Iterable[str]) -> None:
    where = " ".join(args)
    assert result.exit_code in (0, 2), (where, result.exit_code, result.output)
    assert "Traceback" not in result.output, (where, result.output)
    assert "internal error" not in result.output, (where, result.output)
    if result.exit_code == 2:
        assert result.exception is None or isinstance(result.exception, SystemExit), where


def invoke(args: list[str]) -> Any:
    result = runner.invoke(app, args)
    assert_exit_0_or_2(result, args)
    return result


@pytest.fixture
def workdir(tmp_path: Path, tiny_world_file: Path) -> Iterator[Path]:
    yield tmp_path


# ------------------------------------------------------------------ sins world generate

WORLD_OPTIONS = {
    # option: values kept out of the draws (valid ones that only make generation slow)
    "--clutter": outside(0.12, 0.6),
    "--seed": lambda v: True,
    "--width": outside(12.0, 200.0),
    "--height": outside(12.0, 200.0),
    "--r-min": outside(0.05, 0.35),
    "--r-max": lambda v: True,
    "--min-gap": outside(0.0, 10.0),
    "--robot-radius": lambda v: True,
}


@pytest.mark.parametrize("option", sorted(WORLD_OPTIONS))
def test_world_generate_options(workdir: Path, option: str) -> None:
    @FUZZ
    @given(value=ANY_NUMBER.filter(WORLD_OPTIONS[option]))
    def check(value: Any) -> None:
        base = {"--width": "10", "--height": "10", "--clutter": "0.1"}
        base[option] = as_arg(value)
        args = ["world", "generate", "-o", str(workdir / "w.yaml")]
        args += [f"{k}={v}" for k, v in base.items()]
        invoke(args)

    check()


MIXED_OPTIONS = {
    # option: values kept out of the draws (a band or strip the generator must try hard
    # to reach, jamming attempt after attempt)
    "--sparse-clutter": outside(0.08, 0.6),
    "--band-clutter": outside(0.27, 0.6),
    "--band-depth": lambda v: True,
    "--canyon-width": lambda v: True,
    "--canyon-depth": lambda v: True,
    "--height": lambda v: True,
}


@pytest.mark.parametrize("option", sorted(MIXED_OPTIONS))
def test_world_generate_mixed_options(workdir: Path, option: str) -> None:
    @FUZZ
    @given(value=ANY_NUMBER.filter(MIXED_OPTIONS[option]))
    def check(value: Any) -> None:
        args = ["world", "generate", "--kind", "mixed", "-o", str(workdir / "w.yaml")]
        invoke([*args, f"{option}={as_arg(value)}"])

    check()


# ------------------------------------------------------------------ sins run

RUN_OPTIONS = {
    "--trials": st.one_of(ANY_NUMBER.filter(outside(3, MAX_TRIALS)), st.integers(1, 2)),
    "--seed": ANY_NUMBER,
    "--time-limit": ANY_NUMBER.filter(outside(5.0, 86_400.0)),
    "--params": st.one_of(
        ANY_NUMBER.map(as_arg),
        st.lists(ANY_NUMBER.map(as_arg), min_size=1, max_size=5).map(",".join),
        st.builds("go={},gg={}".format, ANY_NUMBER.map(as_arg), ANY_NUMBER.map(as_arg)),
    ),
}


@pytest.mark.parametrize("option", sorted(RUN_OPTIONS))
def test_run_options(workdir: Path, tiny_world_file: Path, option: str) -> None:
    @FUZZ
    @given(value=RUN_OPTIONS[option])
    def check(value: Any) -> None:
        base = {"--time-limit": "5", "--trials": "1"}
        base[option] = as_arg(value)
        args = ["run", str(tiny_world_file), "--out", str(workdir / "out"), "--fresh"]
        args += [f"{k}={v}" for k, v in base.items()]
        invoke(args)

    check()


# ------------------------------------------------------------------ sins sweep


GRID_VALUES: dict[str, st.SearchStrategy[Any]] = {
    "learners": st.one_of(ANY_NUMBER.filter(outside(2, 10**6)), st.just(1)),
    "trials": st.one_of(ANY_NUMBER.filter(outside(2, 10**6)), st.just(1)),
    "seed": st.one_of(ANY_NUMBER, st.integers(MAX_SEED - 2, MAX_SEED + 2)),
    "time_limit": ANY_NUMBER.filter(outside(3.0, 86_400.0)),
    "world.width": ANY_NUMBER.filter(outside(12.0, 200.0)),
    "world.clutter": ANY_NUMBER.filter(outside(0.12, 0.6)),
    "world.seeds": st.one_of(ANY_NUMBER, st.booleans()),
    "world.r_min": ANY_NUMBER.filter(outside(0.05, 0.35)),
    "world.min_gap": ANY_NUMBER.filter(outside(0.0, 10.0)),
    "world.robot_radius": ANY_NUMBER,
    "factor.learner.temperature": st.one_of(ANY_NUMBER, st.booleans()),
    "factor.learner.max_cases": st.one_of(ANY_NUMBER.filter(outside(30, 10_000)), st.booleans()),
    "base.trial.goal_tolerance": ANY_NUMBER,
}


def grid_with(key: str, value: Any) -> dict[str, Any]:
    world: dict[str, Any] = {"kind": "clutter", "clutter": [0.1], "seeds": [1]}
    world |= {"width": 10.0, "height": 10.0}
    grid: dict[str, Any] = {"worlds": [world], "learners": 1, "trials": 1, "time_limit": 2}
    section, _, name = key.partition(".")
    if section == "world":
        world[name] = [value] if name in ("clutter", "seeds") else value
    elif section == "factor":
        grid["factors"] = {name: [value]}
    elif section == "base":
        grid["base"] = {"trial": {"goal_tolerance": value}}
    else:
        grid[key] = value
    return grid


@pytest.mark.parametrize("key", sorted(GRID_VALUES))
@pytest.mark.usefixtures("serial_sweeps")
def test_sweep_grid_values(workdir: Path, key: str) -> None:
    count = iter(range(10**6))

    @FUZZ
    @given(value=GRID_VALUES[key])
    def check(value: Any) -> None:
        grid = workdir / "grid.yaml"
        grid.write_text(yaml.safe_dump(grid_with(key, value)), encoding="utf-8")
        invoke(["sweep", str(grid), "--out", str(workdir / f"sweep{next(count)}")])

    check()


@FUZZ
@given(value=ANY_NUMBER)
def test_sweep_workers_option(tmp_path_factory: pytest.TempPathFactory, value: Any) -> None:
    folder = tmp_path_factory.mktemp("workers")
    grid = folder / "grid.yaml"
    grid.write_text(yaml.safe_dump(grid_with("learners", 1)), encoding="utf-8")
    # a scheduler is given too, so a valid --workers is refused (both) without running
    args = ["sweep", str(grid), "--out", str(folder / "o"), f"--workers={as_arg(value)}"]
    invoke([*args, "--scheduler", "tcp://127.0.0.1:1"])


# ------------------------------------------------------------------ sins robot

ROBOT_OPTIONS = {
    "--trials": ANY_NUMBER,
    "--seed": ANY_NUMBER,
    "--max-speed": ANY_NUMBER,
    "--time-limit": ANY_NUMBER,
    "--speedup": ANY_NUMBER,
    "--goal-tolerance": ANY_NUMBER,
    "--goal": st.one_of(
        ANY_NUMBER.map(as_arg),
        st.builds("{},{}".format, ANY_NUMBER.map(as_arg), ANY_NUMBER.map(as_arg)),
    ),
}


@pytest.mark.parametrize("option", sorted(ROBOT_OPTIONS))
def test_robot_options(tmp_path: Path, option: str) -> None:
    @FUZZ
    @given(value=ROBOT_OPTIONS[option])
    def check(value: Any) -> None:
        # Valid options end at the port, which does not exist: exit 2, nothing sent.
        base = {"--goal": "2,0", "--port": str(tmp_path / "no-such-tty"), "--trials": "1"}
        base[option] = as_arg(value)
        args = ["robot", *(f"{k}={v}" for k, v in base.items())]
        result = invoke([*args, "--out", str(tmp_path / "out"), "--no-wait"])
        assert result.exit_code == 2, result.output

    check()


@pytest.mark.parametrize("option", ["--speedup", "--seed", "--encoder-start"])
def test_robot_emulate_options(tmp_path: Path, option: str) -> None:
    @FUZZ
    @given(value=ANY_NUMBER)
    def check(value: Any) -> None:
        # Valid options end at the world file, which does not exist: exit 2, no emulator.
        args = ["robot", "emulate", f"{option}={as_arg(value)}"]
        result = invoke([*args, "--world", str(tmp_path / "missing.yaml")])
        assert result.exit_code == 2, result.output

    check()
