"""``sins world generate --kind mixed``: a world file, or one line and exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from sins.cli import app
from sins.sim.mixed import generate_mixed
from sins.sim.world import load_world, world_to_yaml

runner = CliRunner()


def invoke(*args: object):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def test_generates_the_librarys_mixed_world(tmp_path: Path) -> None:
    out = tmp_path / "m.yaml"
    result = invoke("world", "generate", "--kind", "mixed", "--seed", 3, "-o", out)
    assert result.exit_code == 0, result.output
    assert "mixed:" in result.stdout
    # The command's defaults are the library's: the same file as generate_mixed(3).
    assert out.read_text() == world_to_yaml(generate_mixed(3))


def test_the_mixed_options_reach_the_generator(tmp_path: Path) -> None:
    out = tmp_path / "m.yaml"
    result = invoke(
        "world", "generate", "--kind", "mixed", "--seed", 1, "--band-depth", 7,
        "--band-clutter", 0.2, "--sparse-clutter", 0, "--canyon-width", 6,
        "--canyon-depth", 4, "--height", 42, "--r-max", 1.5, "-o", out,
    )
    assert result.exit_code == 0, result.output
    world = load_world(out)
    assert world.height == 42 and world.generator["r_max"] == 1.5
    assert world.generator["band_clutter"] == 0.2
    assert world.generator["sparse_clutter"] == 0.0
    low, high = world.generator["regions"]["band"]
    assert high - low == pytest.approx(7.0)
    assert (world.generator["canyon"]["width"], world.generator["canyon"]["depth"]) == (6, 4)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--band-clutter", "0.7"], "band clutter must be a finite number in (0, 0.6)"),
        (["--band-depth", "nan"], "band depth must be a finite number"),
        (["--band-depth", "3"], "raise --band-depth above 3.2 m or lower --r-max"),
        (["--canyon-width", "29"], "(at most 28 m); lower --canyon-width"),
        (["--height", "30"], "lower --band-depth or --canyon-depth, or raise --height"),
        (
            ["--band-clutter", "0.45"],
            "lower --band-clutter or --min-gap, or use larger obstacles (--r-min, --r-max)",
        ),
        (["--clutter", "0.2"], "--clutter: not used by mixed worlds (mixed uses --sparse-clutter"),
        (["--traps", "2"], "--traps: only for --kind traps, not mixed worlds"),
    ],
)
def test_a_bad_request_is_one_line_and_writes_nothing(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "m.yaml"
    result = invoke("world", "generate", "--kind", "mixed", *args, "-o", out)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.output
    assert not out.exists()


@pytest.mark.parametrize("kind", ["clutter", "traps", "box-canyon", "lab"])
def test_mixed_options_for_another_kind_of_world_are_refused(tmp_path: Path, kind: str) -> None:
    out = tmp_path / "w.yaml"
    result = invoke("world", "generate", "--kind", kind, "--band-depth", 7, "-o", out)
    assert result.exit_code == 2
    assert f"--band-depth: only for --kind mixed, not {kind} worlds" in result.stderr
    assert not out.exists()


def test_the_other_kinds_keep_their_defaults(tmp_path: Path) -> None:
    out = tmp_path / "c.yaml"
    result = invoke("world", "generate", "--seed", 2, "-o", out)
    assert result.exit_code == 0, result.output
    world = load_world(out)
    assert (world.width, world.height) == (30.0, 30.0)
    assert (world.generator["r_min"], world.generator["r_max"]) == (0.4, 1.2)
