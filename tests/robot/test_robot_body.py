"""``CreateBody`` over the emulator: the ``Body`` protocol, ranges, contacts, odometry; its
pacing and stale-stream timing on fake clocks, with one generous real-time check."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest
from robot_helpers import EmulatorFactory, FakeClock, ScriptedCreate, wait_until

from sins.agent.body import Body
from sins.errors import RunFailure
from sins.robot import oi
from sins.robot.calibration import default_calibration
from sins.robot.clock import Clock, WallClock
from sins.robot.createbody import CreateBody
from sins.robot.driver import CreateDriver
from sins.robot.emulator import Emulator
from sins.robot.emuworld import EmuWorld

CAL = default_calibration()
# a wall 6 cm in front of the robot's bumper
WALL_AHEAD = EmuWorld(
    width=4.0,
    height=2.0,
    start=(1.0, 1.0),
    goal=(3.0, 1.0),
    walls=(np.array([[1.234, 0.2], [1.234, 1.8]]),),
)
OPEN_ROOM = EmuWorld(width=8.0, height=6.0, start=(2.0, 3.0), goal=(6.0, 3.0))


class SteppedClock:
    """Robot time that jumps to where ``sleep_until`` asks (plus a lag the test sets)."""

    def __init__(self) -> None:
        self.t = 50.0
        self.targets: list[float] = []
        self.lag = 0.0

    def now(self) -> float:
        return self.t

    def sleep_until(self, t: float) -> None:
        self.targets.append(t)
        self.t = max(self.t, t) + self.lag


@pytest.fixture
def body_on(make_emulator: EmulatorFactory) -> Iterator[object]:
    drivers: list[CreateDriver] = []

    def make(
        world: EmuWorld, speedup: float = 1.0, clock: Clock | None = None, **kw: object
    ) -> tuple[Emulator, CreateBody]:
        emu = make_emulator(world=world, speedup=speedup, signal_noise=0.0, **kw)
        driver = CreateDriver(emu.slave_path)
        driver.open()
        drivers.append(driver)
        body_clock = clock if clock is not None else WallClock(speedup)
        body = CreateBody(driver, CAL, clock=body_clock, max_speed=0.3)
        return emu, body

    yield make
    for d in drivers:
        d.close()


def test_is_a_body(body_on: object) -> None:
    _, body = body_on(OPEN_ROOM)  # type: ignore[operator]
    assert isinstance(body, Body)
    assert (body.dt, body.radius, body.v_max) == (0.1, 0.174, 0.3)


def test_percept_ranges_follow_the_light_bumps(body_on: object) -> None:
    emu, body = body_on(WALL_AHEAD)  # type: ignore[operator]
    body.begin_trial()
    time.sleep(0.05)
    p = body.sense()
    assert p.ranges.shape == p.bearings.shape == (8,)
    assert p.max_range == 0.15
    assert np.degrees(p.bearings) == pytest.approx([65, 38, 12, -12, -38, -65, 35, -35])
    truth = emu.physics.clearances(np.radians(CAL.light_bump.bearings_deg), CAL.max_range_m)
    # the wall is at 6 cm: ±12° read 6.5 cm, ±38° 12.3 cm, ±65° nothing (0.15)
    assert truth == pytest.approx([0.15, 0.123, 0.0652, 0.0652, 0.123, 0.15], abs=1e-3)
    assert p.ranges[:6] == pytest.approx(truth, abs=0.003)
    assert p.ranges[6:] == pytest.approx([0.15, 0.15])  # bumpers not pressed
    assert p.contacts == 0


def test_bumping_counts_one_contact_and_reads_zero(body_on: object) -> None:
    emu, body = body_on(WALL_AHEAD, speedup=2.0)  # type: ignore[operator]
    body.begin_trial()
    for _ in range(15):
        body.act(np.array([0.1, 0.0]))
    p = body.sense()
    assert emu.physics.bumpers() == (True, True)
    assert p.contacts == 1
    assert p.ranges[6:] == pytest.approx([0.0, 0.0])
    assert p.ranges[2:4] == pytest.approx([0.01, 0.01])  # the default table resolves 1 cm
    body.stop()


def test_odometry_matches_the_emulated_truth_across_encoder_wrap(body_on: object) -> None:
    emu, body = body_on(OPEN_ROOM, speedup=4.0, encoder_start=(65400, 65400))  # type: ignore[operator]
    body.begin_trial()
    for k in range(40):
        angle = 0.8 * np.sin(k / 8)
        body.act(0.25 * np.array([np.cos(angle), np.sin(angle)]))
    body.stop()
    assert wait_until(lambda: emu.physics.wheel_left == 0.0)
    time.sleep(0.05)
    truth = emu.physics.pose - np.array([2.0, 3.0, 0.0])
    assert np.hypot(*truth[:2]) > 0.5
    assert body.sense().pose == pytest.approx(truth, abs=0.005)
    assert body.path.shape[1] == 3


def test_act_paces_itself_by_the_clock(body_on: object) -> None:
    clock = SteppedClock()
    _, body = body_on(OPEN_ROOM, clock=clock)  # type: ignore[operator]
    body.begin_trial()
    for _ in range(3):
        body.act(np.array([0.1, 0.0]))
    assert body.clock() == pytest.approx(0.3)
    clock.lag = 0.25  # the next step overruns by 2.5 steps …
    body.act(np.array([0.1, 0.0]))
    clock.lag = 0.0
    for _ in range(2):
        body.act(np.array([0.1, 0.0]))
    steps = [t - 50.0 for t in clock.targets]
    # … so the loop re-synchronises instead of rushing through the steps it missed
    assert steps == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.75, 0.85])
    assert body.clock() == pytest.approx(0.85)
    body.stop()


def test_act_paces_itself_in_real_time(body_on: object) -> None:
    _, body = body_on(OPEN_ROOM, speedup=5.0)  # type: ignore[operator]
    t0 = time.monotonic()  # before the trial's clock starts: the lower bound holds exactly
    body.begin_trial()
    for _ in range(10):
        body.act(np.array([0.1, 0.0]))
    wall = time.monotonic() - t0
    assert body.clock() >= 1.0 - 1e-9  # ten steps of 0.1 robot s: never early …
    # … and 1 robot second at 5× is at least 0.2 s of wall time (how much more depends on
    # the machine's load: no upper bound; the pacing itself is the fake-clock test's)
    assert wall >= 0.2 - 1e-3
    body.stop()


def test_wall_clock_runs_speedup_times_faster_than_wall_time() -> None:
    wall = FakeClock(7.0)
    clock = WallClock(5.0, monotonic=wall, sleep=wall.advance)
    assert clock.now() == 0.0
    wall.advance(0.5)
    assert clock.now() == pytest.approx(2.5)
    clock.sleep_until(3.5)  # 1 robot second: 0.2 s of wall time
    assert wall.t == pytest.approx(7.7)
    clock.sleep_until(1.0)  # in the past: no sleep
    assert wall.t == pytest.approx(7.7)


def test_sense_gives_up_on_a_stale_stream() -> None:
    robot, now = ScriptedCreate(), FakeClock()
    with CreateDriver("scripted", serial_factory=lambda port: robot, clock=now) as driver:
        body = CreateBody(driver, CAL, clock=SteppedClock(), stale_timeout=1.0)
        body.begin_trial()  # arms: the scripted robot sends one frame
        now.advance(0.999)
        assert body.sense().contacts == 0
        now.advance(0.002)
        with pytest.raises(RunFailure, match=r"no valid sensor frame from the robot for 1\.0 s"):
            body.sense()
        assert robot.received[-1] == oi.STOP_WHEELS


def test_between_trials_the_robot_is_passive(body_on: object) -> None:
    emu, body = body_on(OPEN_ROOM)  # type: ignore[operator]
    body.begin_trial()
    body.act(np.array([0.2, 0.0]))
    body.end_trial()
    assert wait_until(lambda: emu.mode.name == "PASSIVE")
    assert emu.physics.wheel_left == 0.0
    body.begin_trial()
    assert emu.mode.name == "SAFE"
    assert body.sense().pose == pytest.approx([0.0, 0.0, 0.0], abs=1e-3)
