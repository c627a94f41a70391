"""Importing a BARN world (``sins world import FILE.world``, ``sins.import_barn``): the
shipped worlds as sins worlds in their frame, the protocol in ``meta.generator``, a run
in one, and every bad input as one line, exit 2, nothing written."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from barn_helpers import BARN_1, BARN_111, cylinder_model, sdf_text, write_sdf
from typer.testing import CliRunner

import sins
from sins.cli import app
from sins.errors import InputError
from sins.filekind import FileKind, sniff
from sins.maps.barn import import_barn
from sins.maps.gazebo import MAX_GAZEBO_WORLD_BYTES
from sins.sim.world import load_world

runner = CliRunner()


def invoke(*args: object):
    return runner.invoke(app, [str(a) for a in args])


def assert_ok(result) -> None:
    assert result.exit_code == 0, (result.stdout, result.stderr, result.exception)


def refused(result, *fragments: str) -> str:
    """Exit 2, one line on stderr naming the problem, no traceback."""
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


# ------------------------------------------------------------------ the shipped worlds


def test_a_barn_world_is_its_cylinders_in_an_arena_around_them(tmp_path) -> None:
    out = tmp_path / "barn1.yaml"
    world = import_barn(BARN_1, output=out)
    assert world.kind == "barn" and world.name == "barn1"
    assert world.circles.shape == (237, 3) and world.walls == ()
    # the corridor [-4.5, 0] x [0, 9.6] and the goal at y = 13, with 2 m all round
    assert (world.width, world.height) == (8.5, 17.0)
    assert world.generator["offset"] == [-6.5, -2.0]
    assert world.start.tolist() == [4.5, 5.0] and world.goal.tolist() == [4.5, 15.0]
    # unit_cylinder_0 at Gazebo (-0.075, 0.075): world = Gazebo - offset
    np.testing.assert_allclose(world.circles[0], [6.425, 2.075, 0.075])
    assert world.generator == {
        "source": os.path.relpath(BARN_1, tmp_path),
        "offset": [-6.5, -2.0],
        "cylinders": 237,
        "robot_radius": 0.34,
        "goal_tolerance": 1.0,
        "time_limit": 100.0,
        "optimal_time": 5.1058,
    }
    assert (out.parent / world.generator["source"]).resolve() == BARN_1.resolve()
    again = load_world(out)
    assert again.generator == world.generator
    np.testing.assert_array_equal(again.circles, world.circles)
    assert [p.name for p in tmp_path.iterdir()] == ["barn1.yaml"]  # no temp file left


def test_the_hardest_shipped_world_imports_and_the_api_names_it() -> None:
    world = sins.import_barn(BARN_111)
    assert world.circles.shape == (339, 3) and world.name == "world_111"
    assert world.generator["optimal_time"] == 6.1701
    assert world.generator["source"] == str(BARN_111)


def test_a_start_and_goal_of_ones_own_take_the_gazebo_frame_and_drop_the_ot() -> None:
    world = import_barn(BARN_1, start=(-2.0, 2.0), goal=(-2.5, 12.0))
    assert world.start.tolist() == [4.5, 4.0] and world.goal.tolist() == [4.0, 14.0]
    assert world.generator["optimal_time"] is None
    # the protocol's own points, given explicitly, are the protocol
    assert import_barn(BARN_1, (-2, 3), (-2, 13)).generator["optimal_time"] == 5.1058


def test_the_gazebo_world_is_sniffed_and_a_command_wanting_a_world_says_import_it() -> None:
    assert sniff(BARN_1) is FileKind.GAZEBO
    result = invoke("run", BARN_1)
    refused(result, "is a Gazebo world (SDF), not a world file",
            f"sins world import {BARN_1} -o WORLD.yaml")


def test_a_robot_wider_than_the_gaps_is_refused() -> None:
    """World 111's narrowest way through admits a robot of radius 0.44 m (world 1's 0.54)."""
    assert import_barn(BARN_111, robot_radius=0.43).generator["robot_radius"] == 0.43
    with pytest.raises(InputError, match="no path from the start to the goal for a robot of "
                       r"radius 0.45 m \(checked on a 0.02 m grid, 0.01 m to spare\)"):
        import_barn(BARN_111, robot_radius=0.45)


# ------------------------------------------------------------------ the command line


def test_import_show_and_run_a_barn_world(tmp_path) -> None:
    out = tmp_path / "barn1.yaml"
    result = invoke("world", "import", BARN_1, "-o", out)
    assert_ok(result)
    assert result.stdout.strip() == (
        f"wrote {out} (8.5 x 17 m, barn: 237 obstacles, 2.9 % covered; BARN protocol: goal "
        "within 1 m in 100 s, optimal time 5.11 s)"
    )
    assert_ok(invoke("world", "show", out, "-o", tmp_path / "barn1.png"))
    config = tmp_path / "barn.yaml"
    config.write_text("version: 4\ntrial: {time_limit: 5.0, goal_tolerance: 1.0}\n")
    result = invoke("run", out, "--trials", 1, "--learner", "fixed", "--config", config,
                    "--out", tmp_path / "run", "--fresh")
    assert_ok(result)
    rows = list(csv.DictReader((tmp_path / "run" / "trials.csv").open()))
    assert [r["world"] for r in rows] == ["barn1"]


def test_start_goal_and_robot_radius_options(tmp_path) -> None:
    out = tmp_path / "w.yaml"
    result = invoke("world", "import", BARN_1, "--start=-2,2", "--goal=-2.5,12", "-o", out)
    assert_ok(result)
    assert "optimal time none (BARN's grid, start and goal only)" in result.stdout
    assert load_world(out).start.tolist() == [4.5, 4.0]
    refused(invoke("world", "import", BARN_1, "--start=0,0", "-o", out),
            "the robot (radius 0.34 m) does not fit at the --start (0, 0): a cylinder is 0.031 m")
    refused(invoke("world", "import", BARN_1, "--goal=-0.075,5.025", "-o", out),
            "--goal (-0.075, 5.025) is inside the cylinder of model 'unit_cylinder_")
    refused(invoke("world", "import", BARN_1, "--start=1e9,0", "-o", out),
            "--start x must be a finite number in [-100, 100] m")
    refused(invoke("world", "import", BARN_1, "--robot-radius", "0", "-o", out), "robot-radius")
    refused(invoke("world", "import", BARN_1, "--unknown", "free", "-o", out),
            "--unknown: only for ROS maps")


def test_a_ros_map_still_needs_its_start_and_goal(tmp_path) -> None:
    from map_helpers import TB3_MAP

    refused(invoke("world", "import", TB3_MAP, "-o", tmp_path / "w.yaml"),
            "a ROS map needs --start X,Y and --goal X,Y")
    assert list(tmp_path.iterdir()) == []


def bad_world(tmp_path: Path, case: str) -> Path:
    path = tmp_path / "bad.world"
    text = BARN_1.read_text(encoding="utf-8")
    if case == "missing":
        return tmp_path / "gone.world"
    if case == "directory":
        path.mkdir()
        return path
    if case == "too large":
        with path.open("wb") as fh:
            fh.truncate(MAX_GAZEBO_WORLD_BYTES + 1)
        return path
    contents = {
        "not XML": "floor: 1\ncylinders: [1, 2]\n",
        "truncated": text[: len(text) // 2],
        "a DOCTYPE": text.replace("<sdf", '<!DOCTYPE sdf SYSTEM "file:///etc/passwd"><sdf', 1),
        "an entity": text.replace("<world", "<!ENTITY x 'y'><world", 1),
        "no cylinders": sdf_text(),
        "a non-finite pose": sdf_text([cylinder_model("c", "nan", 1, 0.075)]),
        "an absurd pose": sdf_text([cylinder_model("c", 1, -1e12, 0.075)]),
        "a non-finite radius": sdf_text([cylinder_model("c", 1, 1, "inf")]),
        "an absurd radius": sdf_text([cylinder_model("c", 1, 1, 1e5)]),
        "too many models": sdf_text(["<model name='m'/>"] * 10_001),
        "a box": sdf_text([cylinder_model("b", 0, 0, 0, geometry="<box><size>1 1 1</size></box>")]),
        "a moving cylinder": sdf_text([cylinder_model("c", 1, 1, 0.075, static="0")]),
        "beyond the arena limit": sdf_text([cylinder_model("c", -99, -99, 0.075),
                                            cylinder_model("d", 99, 99, 0.075)]),
    }
    path.write_text(contents[case], encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("case", "fragment"),
    [
        ("missing", "gone.world: no such file"),
        ("directory", "is a directory, expected a Gazebo world"),
        ("too large", "more than the 16 MiB limit for a Gazebo world"),
        ("not XML", "not well-formed XML (syntax error at line 1, column 1)"),
        ("truncated", "not well-formed XML (unclosed token at line"),
        ("a DOCTYPE", "has a <!DOCTYPE declaration"),
        ("an entity", "has a <!ENTITY declaration"),
        ("no cylinders", "no static cylinders in this Gazebo world"),
        ("a non-finite pose", "model 'c''s pose must be finite numbers, got"),
        ("an absurd pose", "model 'c''s pose (1, -1e+12, 0) is more than 100 m from the origin"),
        ("a non-finite radius", "model 'c''s cylinder radius must be finite numbers"),
        ("an absurd radius", "cylinder radius must be in (0, 10] m, got 100000"),
        ("too many models", "10,002 models, more than the limit of 10,000"),
        ("a box", "model 'b' has box geometry"),
        ("a moving cylinder", "model 'c' is not static"),
        ("beyond the arena limit", "more than the arena limit of 200 m a side"),
    ],
)
def test_bad_gazebo_worlds_are_one_line_exit_2_and_nothing_written(tmp_path, case, fragment):
    source = bad_world(tmp_path, case)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    line = refused(invoke("world", "import", source, "-o", out_dir / "w.yaml"), fragment)
    assert line.startswith(f"error: {source}")
    assert list(out_dir.iterdir()) == []
    with pytest.raises(InputError, match="^" + str(source).replace("\\", "\\\\")):
        import_barn(source)


@pytest.mark.slow
def test_the_command_in_its_own_process_is_one_line_without_a_traceback(tmp_path) -> None:
    truncated = tmp_path / "half.world"
    truncated.write_text(BARN_1.read_text(encoding="utf-8")[:100_000], encoding="utf-8")
    out = tmp_path / "w.yaml"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    args = [sys.executable, "-m", "sins.cli", "world", "import"]
    done = subprocess.run([*args, str(truncated), "-o", str(out)], capture_output=True,
                          text=True, env=env, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {truncated}: not well-formed XML")
    assert not out.exists()
    done = subprocess.run([*args, str(BARN_1), "-o", str(out)], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert load_world(out).generator["optimal_time"] == 5.1058


def test_write_sdf_helper_round_trips(tmp_path) -> None:
    world = import_barn(write_sdf(tmp_path / "w.world", [(0.0, 0.0, 0.1)]), start=(-1, -1),
                        goal=(1, 1))
    assert world.circles.shape == (1, 3) and world.generator["optimal_time"] is None
