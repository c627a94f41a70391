"""``sins world import`` through the CLI runner, and an imported world everywhere a world
goes: ``world show``, ``run``, ``sweep``, the emulated Create 2 and the Gym env."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from map_helpers import TB3_MAP, TB3_WORLD, MapWriter, room
from typer.testing import CliRunner

from sins.cli import app
from sins.sim.world import load_world

PNG = b"\x89PNG\r\n\x1a\n"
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


def test_import_show_and_run_the_turtlebot3_map(tmp_path):
    out = tmp_path / "tb3.yaml"
    result = invoke("world", "import", TB3_MAP, "--start=-2.0,-0.5", "--goal", "1.8,0.5",
                    "-o", out)
    assert_ok(result)
    assert "5.45 x 5.1 m" in result.stdout
    world = load_world(out)
    assert world.kind == "map" and Path(world.map.source).is_absolute() is False
    png = tmp_path / "tb3.png"
    result = invoke("world", "show", out, "-o", png)
    assert_ok(result)
    assert png.read_bytes().startswith(PNG)
    assert "could not be read" not in result.stdout
    # the image is drawn: the figure has the map's grey unknown cells and black walls
    from PIL import Image

    pixels = np.asarray(Image.open(png).convert("L"))
    assert (pixels == 205).sum() > 1000 and (pixels < 30).sum() > 1000
    # moved away from its map, it is still drawn (without the image), and says so
    moved = tmp_path / "elsewhere" / "tb3.yaml"
    moved.parent.mkdir()
    shutil.copy(out, moved)
    result = invoke("world", "show", moved, "-o", tmp_path / "moved.png")
    assert_ok(result)
    assert "could not be read: drawn without it" in result.stdout
    run = tmp_path / "run"
    config = tmp_path / "short.yaml"
    config.write_text("version: 4\ntrial: {time_limit: 10.0}\n")
    for extra in ((), ("--learner", "fixed")):
        result = invoke("run", out, "--trials", 2, "--seed", 1, "--config", config,
                        "--out", run, "--fresh", *extra)
        assert_ok(result)
        rows = list(csv.DictReader((run / "trials.csv").open()))
        assert [r["world"] for r in rows] == ["tb3", "tb3"]


def test_the_shipped_world_loads_and_shows(tmp_path):
    world = load_world(TB3_WORLD)
    assert world.kind == "map" and world.map.source == "maps/turtlebot3_world/map.yaml"
    result = invoke("world", "show", TB3_WORLD, "-o", tmp_path / "w.png")
    assert_ok(result)
    assert "could not be read" not in result.stdout


def bad(write_map: MapWriter, tmp_path: Path, case: str) -> Path:
    a = room(40, 60)
    if case == "missing image":
        return write_map(a, image="gone.pgm")
    if case == "unreadable image":
        path = write_map(a, fmt="png")
        (tmp_path / "m.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
        return path
    if case == "palette image":
        from PIL import Image

        path = write_map(a, fmt="png")
        Image.fromarray(a).convert("P").save(tmp_path / "m.png")
        return path
    if case == "bomb":
        path = write_map(a)
        (tmp_path / "m.pgm").write_bytes(b"P5\n100000 100000\n255\n\0\0\0")
        return path
    keys = {
        "zero resolution": {"resolution": 0.0},
        "absurd resolution": {"resolution": 1e9},
        "thresholds out of order": {"occupied_thresh": 0.2, "free_thresh": 0.6},
        "rotated": {"origin": [0.0, 0.0, 1.0]},
        "over the world limits": {"resolution": 8.0},
    }[case]
    return write_map(a, **keys)


@pytest.mark.parametrize(
    ("case", "fragment"),
    [
        ("missing image", "gone.pgm: no such file"),
        ("unreadable image", "cannot"),
        ("palette image", "is not greyscale or RGB(A)"),
        ("bomb", "pixels (refused before decoding)"),
        ("zero resolution", "resolution"),
        ("absurd resolution", "resolution"),
        ("thresholds out of order", "free_thresh 0.6 must be below occupied_thresh 0.2"),
        ("rotated", "yaw 1 rad is not supported"),
        ("over the world limits", "more than the arena limit of 200 m"),
    ],
)
def test_bad_maps_are_one_line_exit_2_and_nothing_written(
    write_map: MapWriter, tmp_path, case, fragment
):
    out = tmp_path / "out" / "w.yaml"
    out.parent.mkdir()
    result = invoke("world", "import", bad(write_map, tmp_path, case), "--start", "1,1",
                    "--goal", "4,3", "-o", out)
    refused(result, fragment)
    assert list(out.parent.iterdir()) == []


@pytest.mark.parametrize(
    ("start", "goal", "fragment"),
    [
        ("-30,0", "1.8,0.5", "--start (-30, 0) is outside the map"),
        ("-2.0,-0.5", "0,0", "--goal (0, 0) is in an unknown cell"),
        ("-0.15,2.52", "1.8,0.5", "--start (-0.15, 2.52) is in an occupied cell"),
        ("-2.0,-0.5", "99,0", "--goal (99, 0) is outside the map"),
        ("1,2,3", "1.8,0.5", "--start: expected X,Y in metres"),
        ("nan,1", "1.8,0.5", "--start: coordinates must be finite"),
    ],
)
def test_bad_start_or_goal_is_refused(tmp_path, start, goal, fragment):
    out = tmp_path / "w.yaml"
    refused(invoke("world", "import", TB3_MAP, f"--start={start}", f"--goal={goal}", "-o", out),
            fragment)
    assert not out.exists()


def test_unknown_option_values(tmp_path):
    out = tmp_path / "w.yaml"
    refused(invoke("world", "import", TB3_MAP, "--start=-2,-0.5", "--goal=1.8,0.5",
                   "--unknown", "maybe", "-o", out), "--unknown must be 'occupied' or 'free'")
    refused(invoke("world", "import", TB3_MAP, "--start=-2,-0.5", "--goal=1.8,0.5",
                   "--robot-radius", "0", "-o", out), "robot-radius")
    assert not out.exists()
    assert_ok(invoke("world", "import", TB3_MAP, "--start=-2,-0.5", "--goal=1.8,0.5",
                     "--unknown", "free", "-o", out))
    assert load_world(out).map.unknown == "free"


def test_a_sweep_grid_can_name_an_imported_world(tmp_path, serial_sweeps):
    grid = tmp_path / "grid.yaml"
    grid.write_text(yaml.safe_dump({
        "version": 2, "worlds": [str(TB3_WORLD)], "factors": {"learner.max_cases": [5, 10]},
        "learners": 1, "trials": 1, "seed": 1, "time_limit": 5,
    }))
    result = invoke("sweep", grid, "--out", tmp_path / "sweep")
    assert_ok(result)
    rows = list(csv.DictReader((tmp_path / "sweep" / "trials.csv").open()))
    assert len(rows) == 2 and {r["world"] for r in rows} == {"turtlebot3"}


def test_the_gym_env_runs_in_an_imported_world():
    gymnasium = pytest.importorskip("gymnasium")
    import sins
    import sins.gym

    env = gymnasium.make("sins/Navigation-v0", world=str(TB3_WORLD),
                         config=sins.Config(trial={"time_limit": 5.0}))
    obs, _ = env.reset(seed=1)
    assert obs.shape == (6,)
    steps = 0
    truncated = terminated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert 0.0 <= reward <= 1.0
        steps += 1
    assert steps == 5 and truncated
    env.close()
