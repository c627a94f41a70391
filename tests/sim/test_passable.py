"""A run refuses, before its first trial, a world its robot cannot cross (every trial would
end at the time limit with no hint why); the check never refuses a world it can cross."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

import sins
from sins.cli import app
from sins.errors import InputError
from sins.sim.generate import check_passable, generate_clutter, is_solvable, may_pass
from sins.sim.world import World, load_world, save_world, world_from_dict

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
DOOR = 0.8
"""The gap of :func:`door_world`'s wall: a 0.68 m robot passes, a 1 m one does not."""


def door_world() -> World:
    """A 10 × 4 m room cut in two by a wall at x = 5 with a door at its top."""
    return world_from_dict({
        "arena": {"width": 10.0, "height": 4.0}, "start": [1.5, 2.0], "goal": [8.5, 2.0],
        "walls": [[[5.0, 0.0], [5.0, 4.0 - DOOR]]],
    }, "door.yaml", name="door")


def test_the_door_lets_the_default_robot_through_and_not_a_wider_one() -> None:
    world = door_world()
    assert may_pass(world, 0.34, 0.5)
    assert not may_pass(world, 0.5, 0.5)
    assert may_pass(world, 0.5, 4.2)  # the goal in reach from this side of the wall


@pytest.mark.parametrize("seed", [7, 8, 11])
@pytest.mark.parametrize("radius", [0.34, 0.6, 0.9])
def test_it_never_refuses_what_the_conservative_check_solves(seed: int, radius: float) -> None:
    world = generate_clutter(0.2, seed)
    if is_solvable(world, radius):
        assert may_pass(world, radius, 0.5)


def test_a_generated_world_too_tight_for_a_bigger_robot_is_refused() -> None:
    world = load_world(WORLDS / "clutter15.yaml")  # generated for the default radius
    check_passable(world, 0.34, 0.5)
    with pytest.raises(InputError) as info:
        check_passable(world, 1.0, 0.5)
    assert str(info.value) == (
        "clutter15: a robot of radius 1 m cannot pass from the start to the goal in this "
        "world; the configuration's robot.radius sets the radius")


def test_the_shipped_worlds_pass_at_the_default_radius() -> None:
    for path in sorted(WORLDS.glob("*.yaml")):
        check_passable(load_world(path), 0.34, 0.5)


def _config(tmp_path: Path, radius: float) -> Path:
    path = tmp_path / f"r{radius}.yaml"
    data: dict[str, Any] = {"version": 4, "robot": {"radius": radius},
                            "trial": {"time_limit": 3.0}}
    path.write_text(yaml.safe_dump(data))
    return path


def test_sins_run_refuses_in_one_line_before_the_first_trial(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    monkeypatch.delenv("COLUMNS", raising=False)
    world = tmp_path / "door.yaml"
    save_world(door_world(), world)
    runner = CliRunner()
    result = runner.invoke(app, ["run", str(world), "--config", str(_config(tmp_path, 0.5)),
                                 "--out", str(tmp_path / "big")])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stderr.strip().splitlines() == [
        "error: door: a robot of radius 0.5 m cannot pass from the start to the goal in this "
        "world; the configuration's robot.radius sets the radius"]
    assert not (tmp_path / "big" / "trials.csv").exists()
    result = runner.invoke(app, ["run", str(world), "--config", str(_config(tmp_path, 0.34)),
                                 "--out", str(tmp_path / "small")])
    assert result.exit_code == 0, result.output


def test_the_api_refuses_too() -> None:
    config = sins.Config(robot={"radius": 0.5}, trial={"time_limit": 3.0})
    learner = sins.make_learner(config)
    with pytest.raises(InputError, match=r"radius 0\.5 m cannot pass"):
        sins.run_trials(door_world(), learner, config=config)
