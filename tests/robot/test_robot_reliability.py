"""``sins robot``: nothing runaway (issue 11). A second controller on a port, a bad option
or a library in use is refused with exit 2 and one line — before a single byte reaches the
robot (an emulator on a pty, counting every byte it reads)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from robot_helpers import EmulatorFactory, drive_commands, wait_until

from sins.fileio import file_lock, lock_file_for
from sins.robot import oi
from sins.robot.__main__ import main
from sins.robot.emulator import Emulator
from sins.robot.emuworld import lab_world

RUN_ROBOT = (
    "import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "runpy.run_module('sins.robot', run_name='__main__')"
)


def error_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]


def assert_untouched(emu: Emulator) -> None:
    time.sleep(0.2)  # let the emulator read whatever might have been sent
    assert emu.bytes_received == 0 and emu.commands() == []
    assert emu.mode == oi.OIMode.OFF


@pytest.mark.slow
def test_a_second_controller_on_the_port_is_refused_and_sends_nothing(
    make_emulator: EmulatorFactory, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The second one's start-up (128) knocked the first out of Safe mode."""
    emu = make_emulator(world=lab_world())
    first = subprocess.Popen(
        [
            sys.executable,
            "-c",
            RUN_ROBOT,
            "--port",
            emu.slave_path,
            "--goal",
            "5,0",
            "--no-wait",
            "--trials",
            "1",
            "--out",
            str(tmp_path / "o1"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    try:
        assert wait_until(
            lambda: any(c.data != oi.STOP_WHEELS for c in drive_commands(emu)), timeout=20.0
        )
        seen = len(emu.commands())
        argv = ["--port", emu.slave_path, "--goal", "1,0", "--trials", "1", "--no-wait"]
        assert main([*argv, "--time-limit", "20", "--out", str(tmp_path / "o2")]) == 2
        line = error_line(capsys)
        assert f"serial port {emu.slave_path} is in use by another program" in line, line
        time.sleep(0.3)
        assert emu.mode == oi.OIMode.SAFE  # the first one drives on, undisturbed
        assert {c.data[0] for c in emu.commands()[seen:]} == {oi.Opcode.DRIVE_DIRECT}
        assert first.poll() is None
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=10)
    finally:
        first.kill()
    assert first.returncode == 130, err
    assert not (tmp_path / "o2").exists()


BAD_OPTIONS = [
    ("--seed", "-1", "--seed"),
    ("--trials", "0", "--trials"),
    ("--trials", "-3", "--trials"),
    ("--time-limit", "inf", "--time-limit"),
    ("--time-limit", "nan", "--time-limit"),
    ("--time-limit", "0", "--time-limit"),
    ("--speedup", "inf", "--speedup"),
    ("--speedup", "nan", "--speedup"),
    ("--speedup", "-2", "--speedup"),
    ("--max-speed", "inf", "--max-speed"),
    ("--max-speed", "nan", "--max-speed"),
    ("--max-speed", "0.9", "--max-speed"),
    ("--max-speed", "0", "--max-speed"),
    ("--goal", "inf,0", "--goal"),
    ("--goal", "nan,0", "--goal"),
    ("--goal", "0,0", "--goal"),
    ("--goal", "1", "--goal"),
    ("--goal-tolerance", "inf", "--goal-tolerance"),
    ("--goal-tolerance", "nan", "--goal-tolerance"),
    ("--goal-tolerance", "0", "--goal-tolerance"),
    ("--out", "{file}", "--out"),
    ("--out", "{file}/sub", "--out"),
    ("--library", "{dir}", "is a directory"),
    ("--library", "{file}/lib.npz", "--library"),
    ("--calibration", "{bad_cal}", "max_rang_m"),
    ("--config", "{bad_cfg}", "trail"),
]


@pytest.mark.parametrize(
    ("option", "value", "fragment"), BAD_OPTIONS, ids=[f"{o}={v}" for o, v, _ in BAD_OPTIONS]
)
def test_bad_options_are_refused_before_a_single_byte(
    make_emulator: EmulatorFactory,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    option: str,
    value: str,
    fragment: str,
) -> None:
    """``--seed -1`` entered Safe mode, started the stream and drove before it failed."""
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir").mkdir()
    (tmp_path / "cal.yaml").write_text("max_rang_m: 1\n")
    (tmp_path / "cfg.yaml").write_text("trail: {}\n")
    places = {"file": tmp_path / "file", "dir": tmp_path / "dir"}
    places |= {"bad_cal": tmp_path / "cal.yaml", "bad_cfg": tmp_path / "cfg.yaml"}
    emu = make_emulator(world=lab_world())
    options = {
        "--port": emu.slave_path,
        "--goal": "1,0",
        "--trials": "1",
        "--time-limit": "20",
        "--out": str(tmp_path / "out"),
        option: value.format(**places),
    }
    argv = [*(x for kv in options.items() for x in kv), "--no-wait"]
    assert main(argv) == 2
    line = error_line(capsys)
    assert fragment in line, line
    assert_untouched(emu)
    assert not (tmp_path / "out").exists()


def test_a_library_in_use_is_refused_before_a_single_byte(
    make_emulator: EmulatorFactory, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Another run holding the library (here this test) keeps the robot untouched."""
    emu = make_emulator(world=lab_world())
    lib = tmp_path / "lib.npz"
    argv = ["--port", emu.slave_path, "--goal", "1,0", "--library", str(lib), "--no-wait"]
    with file_lock(lock_file_for(lib), "held by the test"):
        assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert "another run is using this case library" in error_line(capsys)
    assert_untouched(emu)
    assert not lib.exists()
