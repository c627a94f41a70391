"""What a tuner holds: the settings it tried and the time each took, and its file.

The file is a small ``.npz`` (``sins run --learner tpe --library tuner.npz``; never
pickled): ``format`` ``"sins-tuner"``, ``version``, ``kind`` (``tpe``, ``cmaes``), the
tuner's ``settings`` (JSON), the configuration's ``ranges`` and starting ``params``, the
``seed`` of its optimiser and, per finished trial, the ``tried`` setting (normalised to
[0, 1] by the ranges) and its ``times``. A file of another kind, other settings, ranges
or start is refused with one line naming what differs: the tuner's proposals would not
be the ones it made.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.errors import InputError
from sins.fileio import atomic_write_bytes, npz_bytes, read_npz

FORMAT = "sins-tuner"
VERSION = 1
MAX_TUNER_TRIALS = 100_000
"""Trials a tuner's history may hold (a file claiming more is refused)."""
MAX_TUNER_FILE_BYTES = 64 * MAX_TUNER_TRIALS + (1 << 16)
WHAT = "a tuner file (.npz)"


@dataclass
class TunerHistory:
    """The settings a tuner tried and their times, with what its proposals depend on."""

    kind: str
    settings: dict[str, Any]
    """The tuner's settings (its ``learner:`` section) as JSON values."""
    ranges: NDArray[np.float64]
    """The gains' ranges ``(4, 2)``."""
    start: NDArray[np.float64]
    """The first setting (normalised ``(4,)``): the configuration's ``params``."""
    seed: int | None = None
    """The optimiser's seed, drawn from the first trial's random stream."""
    tried: list[NDArray[np.float64]] = field(default_factory=list)
    """Each finished trial's setting, normalised ``(4,)``."""
    times: list[float] = field(default_factory=list)
    """Each finished trial's time (s; the time limit when it did not reach the goal)."""

    @property
    def trials(self) -> int:
        return len(self.times)

    def record(self, unit: NDArray[np.float64], time: float) -> None:
        """A finished trial: ``unit`` took ``time`` s."""
        if not math.isfinite(time) or time < 0.0:
            raise ValueError(f"a trial time of {time!r} s")
        self.tried.append(np.array(unit, dtype=np.float64))
        self.times.append(float(time))

    def arrays(self) -> dict[str, Any]:
        """The file's members."""
        return {
            "format": np.array(FORMAT),
            "version": np.array(VERSION, dtype=np.int64),
            "kind": np.array(self.kind),
            "settings": np.array(json.dumps(self.settings, sort_keys=True)),
            "ranges": np.asarray(self.ranges, dtype=np.float64),
            "start": np.asarray(self.start, dtype=np.float64),
            "seed": np.array(-1 if self.seed is None else self.seed, dtype=np.int64),
            "tried": np.array(self.tried, dtype=np.float64).reshape(-1, 4),
            "times": np.array(self.times, dtype=np.float64),
        }

    def to_bytes(self) -> bytes:
        """The file's bytes (byte-stable)."""
        return npz_bytes(self.arrays())

    def save(self, path: Path) -> None:
        """Write the file to ``path`` atomically."""
        atomic_write_bytes(path, self.to_bytes())

    def check_matches(self, other: TunerHistory, path: Path) -> None:
        """Refuse ``self`` (read from ``path``) for a tuner built as ``other``."""
        if self.kind != other.kind:
            raise InputError(f"{path}: a {self.kind} tuner's file, not a {other.kind} tuner's")
        for key in sorted(set(self.settings) | set(other.settings)):
            if self.settings.get(key) != other.settings.get(key):
                raise InputError(
                    f"{path}: made with learner.{key}: {self.settings.get(key)!r}, "
                    f"not {other.settings.get(key)!r} (start a new file, or set it back)"
                )
        if not np.array_equal(self.ranges, other.ranges):
            raise InputError(f"{path}: made with other gain ranges than this configuration's")
        if not np.array_equal(self.start, other.start):
            raise InputError(f"{path}: made with other starting params than this configuration's")


def read_history(path: Path, data: bytes | None = None) -> TunerHistory:
    """The history in the tuner file ``path`` (or its bytes ``data``); a one-line
    :class:`InputError` for anything that is not one, or is of a newer version."""
    arrays = read_npz(path, WHAT, MAX_TUNER_FILE_BYTES, data)

    def member(name: str, kind: str, shape: tuple[int, ...] | None = None) -> NDArray[Any]:
        if name not in arrays:
            raise InputError(f"{path}: not {WHAT} (no '{name}')")
        value = arrays[name]
        if value.dtype.kind not in kind or (shape is not None and value.shape != shape):
            raise InputError(f"{path}: '{name}' has dtype {value.dtype}, shape {value.shape}")
        return value

    if "format" not in arrays or str(member("format", "U", ())) != FORMAT:
        raise InputError(f"{path}: not {WHAT}")
    version = int(member("version", "iu", ()))
    if version > VERSION:
        raise InputError(f"{path}: a version-{version} tuner file; this sins reads up to {VERSION}")
    if version < 1:
        raise InputError(f"{path}: version {version} of a tuner file does not exist")
    try:
        settings = json.loads(str(member("settings", "U", ())))
    except json.JSONDecodeError:
        raise InputError(f"{path}: its settings are not JSON") from None
    if not isinstance(settings, dict):
        raise InputError(f"{path}: its settings are not a mapping")
    tried = member("tried", "f")
    times = member("times", "f")
    if tried.ndim != 2 or tried.shape[1:] != (4,) or times.shape != (tried.shape[0],):
        raise InputError(f"{path}: 'tried' and 'times' disagree ({tried.shape}, {times.shape})")
    if tried.shape[0] > MAX_TUNER_TRIALS:
        raise InputError(f"{path}: more than {MAX_TUNER_TRIALS} trials")
    if not (np.all(np.isfinite(tried)) and np.all((tried >= 0.0) & (tried <= 1.0))):
        raise InputError(f"{path}: a tried setting outside [0, 1]")
    if not (np.all(np.isfinite(times)) and np.all(times >= 0.0)):
        raise InputError(f"{path}: a trial time that is negative or not finite")
    ranges = member("ranges", "f", (4, 2))
    start = member("start", "f", (4,))
    if not (np.all(np.isfinite(ranges)) and np.all(np.isfinite(start))):
        raise InputError(f"{path}: its ranges or start are not finite")
    seed = int(member("seed", "iu", ()))
    if seed < -1 or (seed == -1 and tried.shape[0] > 0):
        raise InputError(f"{path}: its seed is {seed}")
    return TunerHistory(
        kind=str(member("kind", "U", ())),
        settings=settings,
        ranges=ranges.astype(np.float64),
        start=start.astype(np.float64),
        seed=None if seed == -1 else seed,
        tried=[row.copy() for row in tried.astype(np.float64)],
        times=[float(t) for t in times],
    )
