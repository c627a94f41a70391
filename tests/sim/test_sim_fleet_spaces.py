"""A fleet's pymunk space outlives it (sins.sim.fleet): the next fleet in the world takes
it instead of making the static shapes again, and a robot moves in it bit for bit as in a
new space."""

from __future__ import annotations

import gc
import weakref
from pathlib import Path

import numpy as np
import pytest

from sins.config import RobotConfig
from sins.sim import fleet as fleet_module
from sins.sim.fleet import MAX_IDLE_SPACES, Fleet
from sins.sim.simbody import SimBody
from sins.sim.world import World, load_world

ROOT = Path(__file__).resolve().parents[2]
TB3_ROBOT = RobotConfig(radius=0.105, v_max=0.22)


def idle_spaces(world: World) -> int:
    entry = fleet_module._SPACES.get(id(world))
    return len(entry[1]) if entry is not None and entry[0]() is world else 0


def drive(world: World, config: RobotConfig, seed: int, steps: int = 400):
    """A robot driven from the start by random commands wandering about the goal's
    direction (it runs into things and slides along them): its path, ranges and contacts,
    and the space it was in."""
    body = SimBody(world, config, np.random.default_rng(0))
    rng = np.random.default_rng(seed)
    towards = np.arctan2(*(world.goal - world.start)[::-1])
    heading = towards + np.cumsum(rng.normal(0.0, 0.3, steps)) * 0.3
    speed = rng.uniform(0.2, 0.6, steps)
    path, ranges = [], []
    for h, v in zip(heading, speed, strict=True):
        body.act(v * np.array([np.cos(h), np.sin(h)]))
        percept = body.sense()
        path.append(percept.pose)
        ranges.append(percept.ranges)
    return np.array(path), np.array(ranges), body.sense().contacts, body.fleet.space


@pytest.mark.parametrize(
    ("name", "config"),
    [("clutter20.yaml", RobotConfig()), ("box-canyon.yaml", RobotConfig()),
     ("turtlebot3.yaml", TB3_ROBOT)],
)  # fmt: skip
def test_a_robot_in_a_used_space_moves_as_in_a_new_one(name, config):
    fresh = [drive(load_world(ROOT / "worlds" / name), config, seed) for seed in range(3)]
    assert sum(f[2] for f in fresh) > 0  # robots did run into things
    world = load_world(ROOT / "worlds" / name)
    crowd = Fleet(world, config, 5)  # a batch of robots in the space first
    for lane in range(5):
        crowd.place(lane, np.random.default_rng(lane))
    for k in range(150):
        crowd.act(np.tile([0.3 * np.cos(k / 9), 0.3 * np.sin(k / 7)], (5, 1)))
    space = crowd.space
    del crowd
    for seed in range(3):  # one robot after the other in that space
        path, ranges, contacts, used = drive(world, config, seed)
        assert used is space
        np.testing.assert_array_equal(path, fresh[seed][0])
        np.testing.assert_array_equal(ranges, fresh[seed][1])
        assert contacts == fresh[seed][2]


def test_fleets_alive_at_once_have_spaces_of_their_own_and_give_them_back():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    fleets = [Fleet(world, RobotConfig(), 2) for _ in range(MAX_IDLE_SPACES + 2)]
    assert len({id(f.space) for f in fleets}) == len(fleets)
    for f in fleets:
        f.place(0, np.random.default_rng(0))
    assert idle_spaces(world) == 0
    del fleets, f
    assert idle_spaces(world) == MAX_IDLE_SPACES  # as soon as dropped: no cycle holds them
    again = Fleet(world, RobotConfig(), 1)
    assert idle_spaces(world) == MAX_IDLE_SPACES - 1
    assert not again.space.bodies  # the robots of the fleet it came from are gone
    assert again.contacts.tolist() == [0]


def test_an_idle_space_does_not_keep_its_world():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    ref = weakref.ref(world)
    body = SimBody(world, RobotConfig(), np.random.default_rng(0))
    del body
    assert idle_spaces(world) == 1
    del world
    gc.collect()
    assert ref() is None
    other = load_world(ROOT / "worlds" / "box-canyon.yaml")
    SimBody(other, RobotConfig(), np.random.default_rng(0))  # its give-back forgets the others
    assert all(r() is not None for r, _ in fleet_module._SPACES.values())
    assert idle_spaces(other) == 1
