"""The pymunk robot body: contacts, odometry, path length, sensing, the start check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sins.agent.body import Body
from sins.config import RobotConfig, SonarConfig
from sins.errors import InputError
from sins.sim.simbody import WALL_RADIUS, SimBody
from sins.sim.world import World

R = 0.34
EAST = np.array([0.5, 0.0])
WEST = np.array([-0.5, 0.0])


def body_in(world: World, seed: int = 0, **robot: object) -> SimBody:
    return SimBody(world, RobotConfig(**robot), np.random.default_rng(seed))  # type: ignore[arg-type]


def drive(body: SimBody, velocity: np.ndarray, steps: int) -> None:
    for _ in range(steps):
        body.act(velocity)


def test_simbody_is_a_body(tiny_world):
    body = body_in(tiny_world)
    assert isinstance(body, Body)
    assert (body.dt, body.radius, body.v_max) == (0.1, R, 0.5)


# ---------------------------------------------------------------- collisions


def test_driving_into_the_arena_wall_is_one_contact_however_long_it_pushes(make_world):
    body = body_in(make_world(10.0, 6.0, start=[8.0, 3.0], goal=[2.0, 3.0]))
    drive(body, EAST, 200)  # reaches the wall after ~3.3 s, then pushes for ~17 s
    assert body.sense().contacts == 1
    # It stopped at the wall, not beyond it.
    assert body.position[0] < 10.0 - R + 0.25
    drive(body, WEST, 20)
    assert body.sense().contacts == 1
    drive(body, EAST, 60)
    assert body.sense().contacts == 2


def test_driving_into_a_circle_is_one_contact(make_world):
    world = make_world(
        10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], obstacles=[{"x": 5.0, "y": 3.0, "r": 1.0}]
    )
    body = body_in(world)
    drive(body, EAST, 150)
    assert body.sense().contacts == 1
    assert body.position[0] < 4.0 - R + 0.25
    assert body.sense().ranges[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("target", ["wall", "circle"])
def test_pushing_against_an_obstacle_does_not_sink_into_it(make_world, target):
    """The robot should stop at contact. With pymunk's default ``collision_slop`` (0.1,
    meant for pixels) and one 0.1 s step per command it sits ~0.2 m (60 % of its radius)
    inside whatever it pushes against."""
    obstacles = [{"x": 5.0, "y": 3.0, "r": 1.0}] if target == "circle" else []
    world = make_world(10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], obstacles=obstacles)
    body = body_in(world)
    drive(body, EAST, 200)
    surface = 4.0 if target == "circle" else 10.0 - WALL_RADIUS
    penetration = body.position[0] + R - surface
    assert penetration <= 0.05, f"robot is {penetration:.3f} m inside the {target}"


def test_sliding_along_a_wall_is_one_contact(make_world):
    body = body_in(make_world(10.0, 6.0, start=[2.0, 5.0], goal=[8.0, 3.0]))
    drive(body, np.array([0.0, 0.5]), 40)  # into the top wall
    assert body.sense().contacts == 1
    drive(body, np.array([0.4, 0.3]), 60)  # slide east along it, still pressing
    assert body.sense().contacts == 1
    assert body.position[0] > 4.0


def test_free_driving_has_no_contacts(tiny_world):
    body = body_in(tiny_world)
    drive(body, np.array([0.3, 0.0]), 30)
    assert body.sense().contacts == 0


# ---------------------------------------------------------------- motion and odometry


def test_acceleration_is_slewed_at_max_accel(make_world):
    body = body_in(make_world(), max_accel=2.0)
    start = body.position
    body.act(EAST)  # 0 -> 0.2 m/s in one 0.1 s step
    np.testing.assert_allclose(body.position - start, [0.02, 0.0], atol=1e-9)
    body.act(EAST)  # 0.4 m/s
    np.testing.assert_allclose(body.position - start, [0.06, 0.0], atol=1e-9)
    body.act(EAST)  # capped by the command: 0.5 m/s
    np.testing.assert_allclose(body.position - start, [0.11, 0.0], atol=1e-9)


def test_odometry_equals_true_position_without_noise(make_world):
    body = body_in(make_world())
    rng = np.random.default_rng(3)
    for _ in range(80):
        body.act(rng.uniform(-0.5, 0.5, size=2))
        p = body.sense()
        np.testing.assert_allclose(p.pose[:2], body.position, atol=1e-9)
        assert p.pose[2] == 0.0


def test_odometry_noise_drifts_but_true_position_is_unaffected(make_world):
    world = make_world()
    clean, noisy = body_in(world), body_in(world, seed=1, odometry_noise=0.1)
    for _ in range(50):
        clean.act(EAST)
        noisy.act(EAST)
    np.testing.assert_allclose(noisy.position, clean.position, atol=1e-12)
    assert not np.allclose(noisy.sense().pose[:2], noisy.position, atol=1e-3)
    again = body_in(world, seed=1, odometry_noise=0.1)
    drive(again, EAST, 50)
    np.testing.assert_array_equal(again.sense().pose, noisy.sense().pose)


def test_path_length_of_a_straight_run_and_a_square(make_world):
    body = body_in(make_world())
    start = body.position
    drive(body, EAST, 40)
    assert body.path_length == pytest.approx(float(np.hypot(*(body.position - start))), abs=1e-9)
    # Round a square at constant speed: path length is the sum of step lengths, far more
    # than the displacement.
    body = body_in(make_world(), max_accel=100.0)
    for v in ([0.5, 0], [0, 0.5], [-0.5, 0], [0, -0.5]):
        drive(body, np.array(v, dtype=float), 10)
    assert body.path_length == pytest.approx(4 * 0.5, abs=1e-9)
    np.testing.assert_allclose(body.position, body.world.start, atol=1e-9)


def test_clock_advances_one_dt_per_act(make_world):
    body = body_in(make_world(), dt=0.05)
    drive(body, np.zeros(2), 7)
    assert body.clock() == pytest.approx(0.35)
    assert body.sense().time == pytest.approx(0.35)


def test_stop_zeroes_the_velocity(make_world):
    body = body_in(make_world())
    drive(body, EAST, 10)
    body.stop()
    before = body.position
    body.act(np.zeros(2))
    np.testing.assert_allclose(body.position, before, atol=1e-12)


# ---------------------------------------------------------------- sensing


def test_sonar_clearances_hand_computed(make_world):
    world = make_world(
        10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], obstacles=[{"x": 2.0, "y": 5.0, "r": 0.5}]
    )
    p = body_in(world).sense()
    assert p.ranges.shape == (24,) and p.bearings.shape == (24,)
    np.testing.assert_allclose(np.degrees(p.bearings), np.arange(24) * 15.0, atol=1e-12)
    assert p.max_range == 8.0
    assert p.ranges[0] == pytest.approx(10.0 - 2.0 - R)  # east wall
    assert p.ranges[6] == pytest.approx(5.0 - 0.5 - 3.0 - R)  # circle to the north
    assert p.ranges[12] == pytest.approx(2.0 - R)  # west wall
    assert p.ranges[18] == pytest.approx(3.0 - R)  # south wall


def test_sonar_is_capped_at_max_range(make_world):
    p = body_in(make_world(40.0, 40.0, start=[20.0, 20.0], goal=[30.0, 30.0])).sense()
    np.testing.assert_array_equal(p.ranges, np.full(24, 8.0))


def test_sonar_noise_stays_in_range_and_is_seeded(make_world):
    world = make_world(10.0, 6.0, start=[0.5, 3.0], goal=[8.0, 3.0])
    cfg = {"sonar": SonarConfig(noise_sd=0.5)}
    a, b = body_in(world, seed=4, **cfg).sense(), body_in(world, seed=4, **cfg).sense()
    clean = body_in(world).sense()
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert not np.allclose(a.ranges, clean.ranges)
    assert np.all((a.ranges >= 0.0) & (a.ranges <= 8.0))


def test_sensor_count_follows_config(make_world):
    p = body_in(make_world(), sonar=SonarConfig(count=8)).sense()
    assert p.ranges.shape == (8,)
    assert p.bearings[1] == pytest.approx(math.pi / 4)


# ---------------------------------------------------------------- the start check


def test_start_too_close_to_an_obstacle_does_not_fit(make_world):
    world = make_world(
        10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], obstacles=[{"x": 3.0, "y": 3.0, "r": 0.8}]
    )  # clearance 0.2 < 0.34
    with pytest.raises(InputError, match="does not fit"):
        body_in(world)


def test_start_too_close_to_the_arena_wall(make_world):
    with pytest.raises(InputError, match="arena wall"):
        body_in(make_world(10.0, 6.0, start=[0.2, 3.0], goal=[8.0, 3.0]))


def test_start_that_just_fits_is_accepted(make_world):
    world = make_world(
        10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], obstacles=[{"x": 3.5, "y": 3.0, "r": 1.0}]
    )  # clearance 0.5
    assert body_in(world).sense().contacts == 0


def test_start_on_a_wall_polyline_does_not_fit(make_world):
    """The start check covers circles and the arena, but not ``walls``: a wall running
    0.1 m from the start is accepted and the robot begins overlapping it."""
    world = make_world(
        10.0, 6.0, start=[2.0, 3.0], goal=[8.0, 3.0], walls=[[[2.1, 1.0], [2.1, 5.0]]]
    )
    with pytest.raises(InputError, match="does not fit"):
        body_in(world)
