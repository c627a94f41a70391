"""A run on an imported map refuses a robot wider than the map's passages, in one line that
names the radius the map was imported for; the radius it was imported for runs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from map_helpers import MapWriter, room
from typer.testing import CliRunner

from sins.cli import app
from sins.errors import InputError
from sins.maps.importer import import_map
from sins.sim.generate import check_passable


def _door_map(write_map: MapWriter, tmp_path: Path) -> Path:
    """A 6 × 4 m room cut in two by a wall with a 0.4 m door, imported for a 0.1 m robot."""
    a = room(40, 60)
    a[:, 30] = 0
    a[18:22, 30] = 254
    out = tmp_path / "door.yaml"
    import_map(write_map(a), (1.0, 2.0), (5.0, 2.0), robot_radius=0.1, output=out)
    return out


def test_a_robot_wider_than_the_door_is_refused(write_map: MapWriter, tmp_path: Path) -> None:
    from sins.sim.world import load_world

    world = load_world(_door_map(write_map, tmp_path))
    check_passable(world, 0.1, 0.5)
    check_passable(world, 0.15, 0.5)  # wider than imported for, still through the door
    with pytest.raises(InputError) as info:
        check_passable(world, 0.34, 0.5)
    assert str(info.value) == (
        "door: a robot of radius 0.34 m cannot pass from the start to the goal in this world; "
        "the configuration's robot.radius sets the radius (the map was imported for 0.1 m)")


def test_sins_run_says_so_before_any_trial(write_map: MapWriter, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    monkeypatch.delenv("COLUMNS", raising=False)
    world = _door_map(write_map, tmp_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["run", str(world), "--out", str(out)])  # 0.34 m default
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "radius 0.34 m cannot pass" in lines[0], lines
    assert "robot.radius" in lines[0] and "Traceback" not in result.output
    assert not (out / "trials.csv").exists()
    small = tmp_path / "small.yaml"
    small.write_text(yaml.safe_dump({"version": 4, "robot": {"radius": 0.1},
                                     "trial": {"time_limit": 2.0}}))
    result = CliRunner().invoke(app, ["run", str(world), "--config", str(small), "--out",
                                      str(out)])
    assert result.exit_code == 0, result.output
