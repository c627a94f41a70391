"""Helpers shared by the robot tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

import termios
import threading
import time
from collections.abc import Callable

from sins.robot import oi
from sins.robot.emulator import Emulator, ReceivedCommand

EmulatorFactory = Callable[..., Emulator]


def wait_until(predicate: Callable[[], bool], timeout: float = 5.0, period: float = 0.005) -> bool:
    """Poll ``predicate`` until it holds or ``timeout`` (s) passes; return its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return predicate()


def drive_commands(emu: Emulator) -> list[ReceivedCommand]:
    """The Drive Direct (145) commands the emulator received, in order."""
    return [c for c in emu.commands() if c.data[0] == 145]


class FakeClock:
    """A monotonic clock that moves only when the test calls :meth:`advance`.

    Pass it as ``CreateDriver(clock=…)`` or ``WallClock(monotonic=…, sleep=clock.advance)``.
    """

    def __init__(self, start: float = 1000.0) -> None:
        self.t = start

    def __call__(self) -> float:
        return self.t

    def advance(self, seconds: float) -> None:
        self.t += seconds


class ScriptedCreate:
    """A ``SerialLike`` Create 2 that sends a frame only when told to — no timing of its own.

    It answers the mode query (142 35) with its mode, follows Start/Safe/Full, and sends one
    frame when a stream starts (148) and one more at each :meth:`send_frame`, so with a
    :class:`FakeClock` a test knows the stamp of every frame. ``read`` waits at most
    ``timeout`` real seconds for data, like pyserial's. After :meth:`pull_cable`, ``flush``
    raises ``termios.error`` (EIO) as pyserial's ``tcdrain`` does on a dead tty.
    """

    timeout = 0.01

    def __init__(self) -> None:
        self.mode = oi.OIMode.PASSIVE
        self.received: list[bytes] = []
        self.frame_values = dict.fromkeys(oi.PACKETS, 0)
        self._commands = oi.CommandParser()
        self._rx = bytearray()
        self._cond = threading.Condition()
        self._pulled = False

    # --- SerialLike ----------------------------------------------------------------------

    @property
    def in_waiting(self) -> int:
        with self._cond:
            return len(self._rx)

    def read(self, size: int = 1) -> bytes:
        with self._cond:
            if not self._rx:
                self._cond.wait(self.timeout)
            data = bytes(self._rx[:size])
            del self._rx[:size]
            return data

    def write(self, data: bytes, /) -> int:
        with self._cond:
            for cmd in self._commands.feed(data):
                self.received.append(cmd)
                op = cmd[0]
                if op == oi.Opcode.START:
                    self.mode = oi.OIMode.PASSIVE
                elif op == oi.Opcode.SAFE:
                    self.mode = oi.OIMode.SAFE
                elif op == oi.Opcode.FULL:
                    self.mode = oi.OIMode.FULL
                elif op == oi.Opcode.SENSORS and cmd[1] == 35:
                    self._rx.append(int(self.mode))
                elif op == oi.Opcode.STREAM:
                    self._queue_frame()
            self._cond.notify_all()
        return len(data)

    def flush(self) -> None:
        if self._pulled:
            raise termios.error(5, "Input/output error")

    def reset_input_buffer(self) -> None:
        with self._cond:
            self._rx.clear()

    def cancel_read(self) -> None:
        with self._cond:
            self._cond.notify_all()

    def close(self) -> None:
        self.cancel_read()

    # --- for the test --------------------------------------------------------------------

    def send_frame(self) -> None:
        """Send one valid frame (``frame_values``, packet 35 = the mode) now."""
        with self._cond:
            self._queue_frame()
            self._cond.notify_all()

    def pull_cable(self) -> None:
        """From now on ``flush`` fails as on a tty whose device has gone."""
        self._pulled = True

    def drives(self) -> list[bytes]:
        """The Drive Direct (145) commands received, in order."""
        return [c for c in self.received if c[0] == oi.Opcode.DRIVE_DIRECT]

    def _queue_frame(self) -> None:
        self._rx += oi.encode_frame({**self.frame_values, 35: int(self.mode)})
