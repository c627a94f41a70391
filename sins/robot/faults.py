"""Faults the Create 2 emulator can inject, and their ``KIND@TIME[:DURATION]`` spelling.

Times and durations are robot (emulated) seconds since the emulator started.

========== ============================================================================
kind       effect
========== ============================================================================
garbage    40 random bytes (with stray 19s) between two frames
text       a burst of the firmware's ASCII chatter between two frames
checksum   frames in the window have one data byte flipped (checksum no longer adds up)
drop       the first frame in the window is cut in half, the rest are not sent
stall      no frames at all in the window (commands are still obeyed)
wheeldrop  the left wheel drop switch is pressed for the window (forever if no duration)
cliff      the front-left cliff sensor fires for the window (forever if no duration)
disconnect the pseudo-terminal is closed: the serial link is gone
========== ============================================================================
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from sins.errors import InputError


class FaultKind(enum.Enum):
    """What goes wrong."""

    GARBAGE = "garbage"
    TEXT = "text"
    CHECKSUM = "checksum"
    DROP = "drop"
    STALL = "stall"
    WHEEL_DROP = "wheeldrop"
    CLIFF = "cliff"
    DISCONNECT = "disconnect"


DEFAULT_DURATION: dict[FaultKind, float] = {
    FaultKind.CHECKSUM: 0.0,
    FaultKind.DROP: 0.0,
    FaultKind.STALL: 0.5,
}
"""Window length (robot seconds) when a spec gives none; 0 means a single frame."""


@dataclass(frozen=True)
class Fault:
    """One scheduled fault.

    Attributes:
        kind: what goes wrong.
        at: robot seconds since the emulator started.
        duration: window length, robot seconds (0: one frame / forever for switches).
    """

    kind: FaultKind
    at: float
    duration: float = 0.0

    def active(self, t: float) -> bool:
        """True while ``t`` lies in the window ``[at, at + duration]``."""
        return self.at <= t <= self.at + self.duration


_FAULT_PATTERN = re.compile(r"^\s*([a-z_]+)\s*@\s*([0-9.]+)\s*(?::\s*([0-9.]+))?\s*$")


def parse_fault(spec: str) -> Fault:
    """Parse ``KIND@TIME[:DURATION]``, e.g. ``stall@5:0.5`` or ``disconnect@30``.

    Raises:
        InputError: unknown kind or malformed numbers.
    """
    m = _FAULT_PATTERN.match(spec.lower())
    kinds = ", ".join(k.value for k in FaultKind)
    if m is None:
        raise InputError(f"bad fault {spec!r}: expected KIND@TIME[:DURATION], KIND one of {kinds}")
    name, at, duration = m.group(1), m.group(2), m.group(3)
    try:
        kind = FaultKind(name.replace("_", ""))
    except ValueError:
        raise InputError(f"unknown fault kind {name!r}: one of {kinds}") from None
    try:
        t = float(at)
        d = float(duration) if duration is not None else DEFAULT_DURATION.get(kind, 0.0)
    except ValueError:
        raise InputError(f"bad fault {spec!r}: TIME and DURATION are seconds") from None
    return Fault(kind, t, d)
