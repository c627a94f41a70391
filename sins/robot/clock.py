"""Clocks for pacing the robot's control loop.

The body runs one control step every ``dt`` seconds *of robot time*. On a real Create 2
robot time is wall time. The emulator can run faster than real time (``--speedup K``:
K robot seconds per wall second), so the controller must read its time from a clock
running at the same rate. Control logic reads only these clocks, never ``time.time()``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol, runtime_checkable


@runtime_checkable
class Clock(Protocol):
    """A monotonic source of robot time, seconds."""

    def now(self) -> float:
        """Robot seconds since the clock was created."""
        ...

    def sleep_until(self, t: float) -> None:
        """Block until ``now() >= t`` (returns at once if that is already so)."""
        ...


class WallClock:
    """Robot time = wall time × ``speedup`` since construction (``speedup=1`` for a real robot).

    Args:
        speedup: robot seconds per wall second.
        monotonic: wall time, seconds (default ``time.monotonic``; tests pass a fake one).
        sleep: sleeps that many wall seconds (default ``time.sleep``; a fake one with a fake
            ``monotonic`` should advance it).
    """

    def __init__(
        self,
        speedup: float = 1.0,
        *,
        monotonic: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not speedup > 0:
            raise ValueError("speedup must be > 0")
        self.speedup = float(speedup)
        self._monotonic = monotonic
        self._sleep = sleep
        self._t0 = monotonic()

    def now(self) -> float:
        """Robot seconds since construction."""
        return (self._monotonic() - self._t0) * self.speedup

    def sleep_until(self, t: float) -> None:
        """Sleep the wall time that ``t - now()`` robot seconds take."""
        remaining = (t - self.now()) / self.speedup
        if remaining > 0:
            self._sleep(remaining)
