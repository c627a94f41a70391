"""A robot moves identically alone and among others in one fleet (sins.sim.fleet)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sins.config import RobotConfig
from sins.sim.fleet import MAX_FLEET, Fleet
from sins.sim.simbody import SimBody
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]


def commands(seed: int, steps: int, towards: float = 0.0) -> np.ndarray:
    """Random velocity commands (m/s) wandering about the direction ``towards`` (rad), so
    robots run into things and slide along them."""
    rng = np.random.default_rng(seed)
    heading = towards + np.cumsum(rng.normal(0.0, 0.3, steps)) * 0.3
    speed = rng.uniform(0.2, 0.6, steps)
    return np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=1)


def towards_goal(world) -> float:
    d = world.goal - world.start
    return float(np.arctan2(d[1], d[0]))


def alone(world, config, seed: int, steps: int) -> tuple[np.ndarray, int, np.ndarray]:
    body = SimBody(world, config, np.random.default_rng(0))
    path, ranges = [], []
    for v in commands(seed, steps, towards_goal(world)):
        body.act(v)
        percept = body.sense()
        path.append(percept.pose[:2])
        ranges.append(percept.ranges)
    return np.array(path), body.sense().contacts, np.array(ranges)


MOTION = {"odometry_scale_sd": 0.03, "odometry_heading_sd": 0.1, "wheel_slip": 0.7,
          "odometry_noise": 0.02, "sonar": {"noise_sd": 0.05}}
"""Every motion key on (drift, slip) with the noise streams they share the robot's rng with."""


@pytest.mark.parametrize(
    ("name", "motion"),
    [
        ("clutter20.yaml", {}),
        ("box-canyon.yaml", {}),
        ("turtlebot3.yaml", {}),
        ("box-canyon.yaml", MOTION),
        ("clutter20.yaml", {**MOTION, "drive": "differential"}),
        ("turtlebot3.yaml", {**MOTION, "drive": "differential", "wheelbase": 0.16,
                             "wheel_speed": 0.22}),
    ],
)
def test_a_robot_among_others_moves_bit_identically_to_one_alone(name, motion):
    world = load_world(ROOT / "worlds" / name)
    tb3 = {"radius": 0.105, "v_max": 0.22} if name == "turtlebot3.yaml" else {}
    config = RobotConfig.model_validate({**tb3, **motion})
    steps, size = 500, 7
    fleet = Fleet(world, config, size)
    # Lanes start at different steps (a lane placed later is a later trial), and lane 3 is
    # replaced half-way: the others must not notice.
    starts = [0, 0, 40, 0, 75, 10, 0]
    seeds = list(range(size))
    plans = {lane: commands(seeds[lane], steps, towards_goal(world)) for lane in range(size)}
    paths: dict[int, list[np.ndarray]] = {lane: [] for lane in range(size)}
    ranges: dict[int, list[np.ndarray]] = {lane: [] for lane in range(size)}
    cmd = np.zeros((size, 2))
    for t in range(steps + max(starts)):
        for lane in range(size):
            if t == starts[lane]:
                fleet.place(lane, np.random.default_rng(0))
        if t == 250:
            fleet.place(3, np.random.default_rng(0))  # a new trial in lane 3
            seeds[3], starts[3] = 99, 250
            plans[3] = commands(99, steps, towards_goal(world))
            paths[3], ranges[3] = [], []
        for lane in range(size):
            k = t - starts[lane]
            cmd[lane] = plans[lane][k] if 0 <= k < steps else 0.0
        fleet.act(cmd)
        sonar = fleet.ranges()
        for lane in range(size):
            k = t - starts[lane]
            if 0 <= k < steps:
                paths[lane].append(fleet.odometry[lane, :2].copy())
                ranges[lane].append(sonar[lane].copy())
                if k == steps - 1:
                    path, contacts, rings = alone(world, config, seeds[lane], steps)
                    np.testing.assert_array_equal(np.array(paths[lane]), path)
                    np.testing.assert_array_equal(np.array(ranges[lane]), rings)
                    assert fleet.contacts[lane] == contacts
    assert fleet.contacts.sum() > 0, "the commands should make some robots bump into things"


def test_an_empty_lane_stays_empty_and_reads_nothing():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    fleet = Fleet(world, RobotConfig(), 3)
    fleet.place(1, np.random.default_rng(0))
    fleet.act(np.array([[0.3, 0.0], [0.3, 0.0], [0.3, 0.0]]))
    assert fleet.steps.tolist() == [0, 1, 0]
    assert fleet.path_length[0] == fleet.path_length[2] == 0.0
    assert (fleet.ranges()[[0, 2]] == RobotConfig().sonar.max_range).all()
    fleet.clear(1)
    fleet.act(np.zeros((3, 2)))
    assert not fleet.live.any()


@pytest.mark.parametrize("name", ["box-canyon.yaml", "clutter20.yaml"])
def test_a_robot_placed_again_after_pushing_into_a_wall_is_a_new_robot(name):
    """Fleet.place puts a lane's robot back in the space rather than making one: after a
    trial that ends pressed against an obstacle (pymunk's solver leaves a bias velocity in
    the body), the next trial moves bit for bit as a robot placed for the first time."""
    world = load_world(ROOT / "worlds" / name)
    config = RobotConfig()
    used = Fleet(world, config, 2)
    for lane in range(2):
        used.place(lane, np.random.default_rng(lane))
    push = commands(5, 400, towards_goal(world))
    pressed = 0
    for k in range(400):  # until both robots have bumped and pressed on for a while
        used.act(np.tile(push[k] * 3.0, (2, 1)))
        pressed += bool(used.contacts.min() > 0)
        if pressed > 5:
            break
    assert used.contacts.min() > 0, "the robots should end pressed against something"
    plan = commands(11, 300, towards_goal(world))
    used.place(0, np.random.default_rng(0))
    fresh = Fleet(world, config, 1)
    fresh.place(0, np.random.default_rng(0))
    for k in range(300):
        used.act(np.vstack([plan[k], push[k % 400]]))
        fresh.act(plan[k][None])
        np.testing.assert_array_equal(used.position[0], fresh.position[0])
        np.testing.assert_array_equal(used.odometry[0], fresh.odometry[0])
    assert used.contacts[0] == fresh.contacts[0]


def test_ranges_into_a_buffer_are_the_ranges_and_a_wrong_buffer_is_refused():
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    fleet = Fleet(world, RobotConfig(), 4)
    for lane in (0, 2, 3):
        fleet.place(lane, np.random.default_rng(lane))
    fleet.clear(3)  # lanes empty, placed and taken out read the range
    fleet.act(np.tile([0.3, 0.1], (4, 1)))
    want = fleet.ranges()
    out = np.zeros_like(want)
    assert fleet.ranges(out) is out
    np.testing.assert_array_equal(out, want)
    assert (out[[1, 3]] == RobotConfig().sonar.max_range).all()
    assert (out[[0, 2]] < RobotConfig().sonar.max_range).any()
    for bad in (np.zeros((3, want.shape[1])), np.zeros(want.shape, dtype=np.float32),
                np.zeros((want.shape[1], 4)).T):
        with pytest.raises(ValueError, match="out must be"):
            fleet.ranges(bad)


@pytest.mark.parametrize("size", [0, -1, MAX_FLEET + 1])
def test_a_fleet_size_out_of_range_is_refused(size):
    world = load_world(ROOT / "worlds" / "clutter15.yaml")
    with pytest.raises(ValueError, match="fleet holds"):
        Fleet(world, RobotConfig(), size)


def _contacts_as_numpy(ids, normals, lane_of_body):
    """The contacts' lanes and normals as the fleet computed them before its kernel
    (a dict of body ids, a Python loop, ``np.lexsort``)."""
    lanes = np.full(ids.shape[0], -1, dtype=np.intp)
    signs = np.ones(ids.shape[0])
    for a, (body_a, body_b) in enumerate(ids.tolist()):
        if body_a in lane_of_body:
            lanes[a] = lane_of_body[body_a]
        elif body_b in lane_of_body:
            lanes[a], signs[a] = lane_of_body[body_b], -1.0
    normals = normals * signs[:, None]
    order = np.lexsort((normals[:, 1], normals[:, 0], lanes))
    return lanes[order], normals[order]


@pytest.mark.parametrize("seed", range(20))
def test_the_contacts_kernel_is_the_dict_and_lexsort_it_replaced(seed):
    from sins.sim.fleet import _contacts_kernel

    rng = np.random.default_rng(seed)
    robots = rng.choice(np.arange(100, 400, dtype=np.uintp), size=int(rng.integers(1, 9)),
                        replace=False)
    lane_of_body = {int(body): lane for lane, body in enumerate(robots.tolist())}
    static = np.uintp(7)
    n = int(rng.integers(0, 25))
    ids = np.empty((n, 2), dtype=np.uintp)
    for a in range(n):  # a robot against the static body, either way round
        robot = rng.choice(robots)
        ids[a] = (robot, static) if rng.random() < 0.5 else (static, robot)
    # repeated normals (ties the sort must keep in pymunk's order), and signed zeros
    normals = rng.choice([-1.0, -0.5, -0.0, 0.0, 0.5, 1.0], size=(n, 2))
    by_id = np.argsort(robots, kind="stable")
    lanes, flipped = _contacts_kernel(ids, normals, robots[by_id],
                                      np.arange(robots.size, dtype=np.intp)[by_id])
    want_lanes, want_normals = _contacts_as_numpy(ids, normals, lane_of_body)
    np.testing.assert_array_equal(lanes, want_lanes)
    assert flipped.tobytes() == want_normals.tobytes()  # -0.0 kept where it was
