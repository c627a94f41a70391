"""The emulated Create 2 driving in an imported map, over a real pty, sped up."""

from __future__ import annotations

import csv
import math

import numpy as np
from map_helpers import TB3_WORLD

from sins.robot.calibration import default_calibration
from sins.robot.configure import robot_config
from sins.robot.emulator import Emulator
from sins.robot.emuworld import load_emu_world
from sins.robot.session import RobotTrialsRequest, run_robot_trials

SPEEDUP = 4.0


def test_the_emulated_create2_drives_in_the_turtlebot3_map(tmp_path):
    room = load_emu_world(TB3_WORLD)
    assert len(room.segments()) > 300  # the map's walls, and the arena's four sides
    cal = default_calibration()
    config = robot_config(cal, max_speed=0.3, time_limit=12.0)
    emu = Emulator(world=room, speedup=SPEEDUP, rng=np.random.default_rng(1))
    emu.start()
    try:
        start = np.array(room.start)
        req = RobotTrialsRequest(
            port=emu.slave_path, goal=room.goal_in_start_frame(), trials=1, out=tmp_path,
            speedup=SPEEDUP, room=room,
        )
        run_robot_trials(req, config, cal)
        end = emu.physics.pose[:2]
    finally:
        emu.close()
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert len(rows) == 1 and float(rows[0]["path_length"]) > 0.3
    # it drove towards the goal, and stayed inside the room's walls
    goal = np.array(room.goal)
    assert np.hypot(*(goal - end)) < np.hypot(*(goal - start)) - 0.3
    assert 0.0 < end[0] < room.width and 0.0 < end[1] < room.height
    assert math.isfinite(float(rows[0]["time"]))
    assert (tmp_path / "paths.png").stat().st_size > 0
