"""Study-3 trials with the SINS agent over a real pty against the emulated lab, sped up."""

from __future__ import annotations

import csv
import threading
from pathlib import Path

import pytest
from robot_helpers import EmulatorFactory

from sins.agent.trials import TRIAL_COLUMNS
from sins.cbr.library import load_library
from sins.config import config_digest
from sins.errors import InputError, RunFailure
from sins.learners import with_learner
from sins.robot.calibration import default_calibration
from sins.robot.configure import robot_config
from sins.robot.emuworld import lab_world
from sins.robot.faults import FaultKind
from sins.robot.session import RobotTrialsRequest, run_robot_trials

SPEEDUP = 4.0
CAL = default_calibration()
CONFIG = robot_config(CAL, max_speed=0.3, time_limit=40.0)
GOAL = (1.5, 0.0)  # 1.5 m straight ahead of the lab's start: clear floor


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames or ()) == TRIAL_COLUMNS
        return list(reader)


def test_short_trials_reach_the_goal_and_learning_carries_over(
    make_emulator: EmulatorFactory, tmp_path: Path
) -> None:
    emu = make_emulator(world=lab_world(), speedup=SPEEDUP)
    lib = tmp_path / "lib.npz"
    waited: list[int] = []
    req = RobotTrialsRequest(
        port=emu.slave_path, goal=GOAL, trials=2, library=lib, out=tmp_path, speedup=SPEEDUP
    )
    summary = run_robot_trials(req, CONFIG, CAL, wait_for_operator=waited.append)
    assert waited == [1, 2]
    rows = _rows(tmp_path / "trials.csv")
    assert [r["experience"] for r in rows] == ["1", "2"]
    assert all(r["reached"] == "True" for r in rows)
    assert all(float(r["time"]) < 20 for r in rows)
    assert all(r["world"] == "create2" and r["adaptation"] == "select-best" for r in rows)
    assert load_library(lib).experience == 2
    assert (tmp_path / "paths" / "trial_001.png").stat().st_size > 0
    assert (tmp_path / "paths" / "trial_002.png").stat().st_size > 0
    assert (tmp_path / "paths.png").stat().st_size > 0
    assert summary.rows[-1]["n_cases"] >= 1
    # the robot was put back on the start for trial 2 (the emulator's operator) and the
    # odometry restarted there: both trials travelled about the same
    assert abs(float(rows[0]["path_length"]) - float(rows[1]["path_length"])) < 0.3

    again = run_robot_trials(
        RobotTrialsRequest(
            port=emu.slave_path, goal=GOAL, trials=1, library=lib, out=tmp_path, speedup=SPEEDUP
        ),
        CONFIG,
        CAL,
    )
    assert again.rows[0]["experience"] == 3
    assert [r["experience"] for r in _rows(tmp_path / "trials.csv")] == ["1", "2", "3"]
    # numbered as rows of trials.csv (and as the path plots), not per invocation
    assert [r["trial"] for r in _rows(tmp_path / "trials.csv")] == ["1", "2", "3"]
    assert (tmp_path / "paths" / "trial_003.png").stat().st_size > 0


def test_a_new_learner_does_not_mix_into_old_trials(
    make_emulator: EmulatorFactory, tmp_path: Path
) -> None:
    (tmp_path / "trials.csv").write_text(",".join(TRIAL_COLUMNS) + "\n")
    req = RobotTrialsRequest(port="/dev/unused", goal=GOAL, trials=1, out=tmp_path)
    with pytest.raises(InputError, match="already holds trials of another learner"):
        run_robot_trials(req, CONFIG, CAL)


def test_disconnect_mid_trial_keeps_the_library(
    make_emulator: EmulatorFactory, tmp_path: Path
) -> None:
    emu = make_emulator(world=lab_world(), speedup=SPEEDUP)
    lib = tmp_path / "lib.npz"
    first = RobotTrialsRequest(
        port=emu.slave_path, goal=GOAL, trials=1, library=lib, out=tmp_path, speedup=SPEEDUP
    )
    run_robot_trials(first, CONFIG, CAL)
    before = load_library(lib)

    def pull_the_cable_during(k: int) -> None:
        threading.Timer(0.4, emu.inject, [FaultKind.DISCONNECT]).start()

    with pytest.raises(RunFailure, match=r"serial connection to the robot .* lost"):
        run_robot_trials(first, CONFIG, CAL, wait_for_operator=pull_the_cable_during)
    after = load_library(lib)  # intact: a complete, loadable file
    assert after.experience == before.experience == 1  # the broken trial is not counted
    assert after.n_cases >= before.n_cases
    assert len(_rows(tmp_path / "trials.csv")) == 1


def test_rows_are_the_simulators_schema_and_steps_are_reported_live(
    make_emulator: EmulatorFactory, tmp_path: Path
) -> None:
    room = lab_world()
    emu = make_emulator(world=room, speedup=SPEEDUP)
    steps: list[tuple[int, float, float, int]] = []
    req = RobotTrialsRequest(
        port=emu.slave_path, goal=GOAL, trials=1, out=tmp_path, speedup=SPEEDUP, seed=7,
        room=room,
    )
    summary = run_robot_trials(
        req, CONFIG, CAL, on_step=lambda *step: steps.append(step)  # type: ignore[arg-type]
    )
    (row,) = summary.rows
    assert tuple(row) == TRIAL_COLUMNS
    assert row["seed"] == 7 and row["world"] == "create2" and row["mode"] == "sins"
    assert row["goal_gain"] == CONFIG.params.goal_gain
    assert row["config_digest"] == config_digest(CONFIG)
    assert _rows(tmp_path / "trials.csv")[0]["config_digest"] == config_digest(CONFIG)
    assert len(steps) == row["steps"] and {s[0] for s in steps} == {1}
    times = [s[1] for s in steps]
    assert times == sorted(times) and times[0] < 0.5
    assert steps[0][2] == pytest.approx(1.5, abs=0.05)  # the goal, 1.5 m ahead at the start
    assert steps[-1][2] < steps[0][2] and steps[-1][3] <= row["virtual_collisions"]
    assert (tmp_path / "paths.png").stat().st_size > 0


def test_the_fixed_navigator_drives_the_robot_without_a_library(
    make_emulator: EmulatorFactory, tmp_path: Path
) -> None:
    fixed = with_learner(CONFIG, "fixed")
    emu = make_emulator(world=lab_world(), speedup=SPEEDUP)
    with pytest.raises(InputError, match="neither loads nor saves"):
        run_robot_trials(
            RobotTrialsRequest(port=emu.slave_path, goal=GOAL, trials=1,
                               library=tmp_path / "lib.npz", out=tmp_path, speedup=SPEEDUP),
            fixed, CAL,
        )
    assert not (tmp_path / "lib.npz").exists()
    summary = run_robot_trials(
        RobotTrialsRequest(port=emu.slave_path, goal=GOAL, trials=2, out=tmp_path,
                           speedup=SPEEDUP),
        fixed, CAL,
    )
    rows = _rows(tmp_path / "trials.csv")
    assert [r["mode"] for r in rows] == ["fixed", "fixed"]
    assert [r["n_cases"] for r in rows] == ["0", "0"]
    assert [r["experience"] for r in rows] == ["1", "2"]
    assert all(r["goal_gain"] == str(CONFIG.params.goal_gain) for r in rows)
    assert len(summary.rows) == 2
