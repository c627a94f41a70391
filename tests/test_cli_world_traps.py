"""``sins world generate --kind traps``: a world file, or one line and exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from sins.cli import app
from sins.sim.world import load_world

runner = CliRunner()


def invoke(*args: object):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def test_generates_a_trap_world(tmp_path: Path) -> None:
    out = tmp_path / "t.yaml"
    result = invoke("world", "generate", "--kind", "traps", "--seed", 3, "--traps", 2, "-o", out)
    assert result.exit_code == 0, result.output
    world = load_world(out)
    assert world.kind == "traps" and len(world.generator["traps"]) == 2
    assert abs(world.covered_fraction - 0.05) <= 0.005  # the traps' default clutter


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--trap-width", "40"], "a 40 m wide trap does not fit across a 30 m arena"),
        (["--traps", "5", "--trap-depth", "6"], "lower --trap-depth or --traps"),
        (["--trap-width", "nan"], "trap width must be a finite number"),
        (["--trap-kind", "maze"], "unknown trap kind 'maze'"),
        (
            [
                "--traps",
                "1",
                "--trap-kind",
                "canyon",
                "--trap-width",
                "27.9",
                "--robot-radius",
                "1.5",
            ],
            "left no path for a robot of radius 1.5 m",
        ),
    ],
)
def test_an_impossible_request_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "t.yaml"
    result = invoke("world", "generate", "--kind", "traps", *args, "-o", out)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.output
    assert not out.exists()


def test_trap_options_for_another_kind_of_world_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "w.yaml"
    result = CliRunner().invoke(
        app, ["world", "generate", "--kind", "clutter", "--traps", "3", "-o", str(out)]
    )
    assert result.exit_code == 2
    assert "--traps: only for --kind traps, not clutter worlds" in result.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("kind", "args", "named"),
    [
        ("lab", ["--seed", "5", "--clutter", "0.3"], "--clutter, --seed: not used by lab"),
        ("lab", ["--width", "20"], "--width: not used by lab worlds (lab uses no options)"),
        ("box-canyon", ["--seed", "3"], "--seed: not used by box-canyon worlds"),
        ("box-canyon", ["--r-min", "0.2"], "box-canyon uses only --width and --height"),
    ],
)
def test_options_a_kind_does_not_use_are_refused(
    tmp_path: Path, kind: str, args: list[str], named: str
) -> None:
    out = tmp_path / "w.yaml"
    result = invoke("world", "generate", "--kind", kind, *args, "-o", out)
    assert result.exit_code == 2 and named in result.output, result.output
    assert not out.exists()


def test_a_box_canyon_takes_the_arena_size(tmp_path: Path) -> None:
    out = tmp_path / "w.yaml"
    result = invoke("world", "generate", "--kind", "box-canyon", "--width", 20, "-o", out)
    assert result.exit_code == 0, result.output
    assert load_world(out).width == 20


def test_an_empty_world_file_names_every_missing_key(tmp_path: Path) -> None:
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    result = invoke("world", "show", empty, "-o", tmp_path / "w.png")
    assert result.exit_code == 2
    assert "missing required keys 'arena', 'start', 'goal'" in result.output, result.output
