"""A per-control-interval trace of what the SINS learner saw and did.

Every CBR cycle (paper Algorithm 1) produces one :class:`CycleRecord`: which case was
used and where it matched, the outcome ρ of the interval and whether it counted as
good, what learning did to the case (reinforce, explore, create, extend), the gains in
use during the interval and the gains installed for the next one, and the expected
reward the case's table held for the values just used. A researcher reads it to see
*why* a case got better or worse; ``sins trace plot`` draws it.

The learner hands records to any callable (``SinsLearner.on_cycle``); :class:`TraceRecorder`
keeps them as rows and writes ``trace.csv``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sins.agent.params import PARAM_NAMES
from sins.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

ACTIONS = ("none", "reinforce", "explore")
"""What learning did to the case used in the last interval (``none``: no case was in
use yet, or the library is frozen)."""


@dataclass(frozen=True)
class CycleRecord:
    """One control interval, as the learner saw it at the end of the interval.

    ``case``/``position`` are the case used *during* the interval (−1 when none was);
    ``next_case``/``next_position``/``sm`` the retrieval that installs the gains for the
    next interval. Gains are in their physical units; ``expected`` is the mean, over the
    four parameters, of the case's expected reward for the bins of the gains used.
    """

    experience: int
    time: float
    case: int
    position: int
    rho: float
    reward: float
    collisions: int
    good: bool
    action: str
    extended: bool
    expected: float
    next_case: int
    next_position: int
    sm: float
    created: bool
    n_cases: int
    gains_used: tuple[float, float, float, float]
    gains_next: tuple[float, float, float, float]

    def row(self) -> dict[str, Any]:
        """A flat ``trace.csv`` row (gains as ``used_<name>`` / ``next_<name>``)."""
        out = {k: v for k, v in asdict(self).items() if not k.startswith("gains_")}
        for prefix, gains in (("used", self.gains_used), ("next", self.gains_next)):
            for name, value in zip(PARAM_NAMES, gains, strict=True):
                out[f"{prefix}_{name}"] = round(value, 6)
        for key in ("time", "rho", "reward", "expected", "sm"):
            out[key] = round(out[key], 6)
        return out


TRACE_COLUMNS: tuple[str, ...] = (
    *(f.name for f in fields(CycleRecord) if not f.name.startswith("gains_")),
    *(f"used_{n}" for n in PARAM_NAMES),
    *(f"next_{n}" for n in PARAM_NAMES),
)
"""Columns of ``trace.csv``, in order."""


class TraceRecorder:
    """Collects cycle records as rows; pass it as ``SinsLearner.on_cycle``."""

    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []

    def __call__(self, record: CycleRecord) -> None:
        self.rows.append(record.row())


MAX_TRACE_BYTES = 256 * 1024 * 1024
"""The largest ``trace.csv`` :func:`read_trace` accepts (about 1.5 million cycles)."""


def trace_csv(rows: list[dict[str, Any]]) -> str:
    """Rows as ``trace.csv`` text (header first)."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(TRACE_COLUMNS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def read_trace(path: Path) -> pd.DataFrame:
    """Read and check a ``trace.csv``; every problem is one ``InputError`` line."""
    import io

    import pandas as pd

    from sins.fileio import read_regular_file

    # A regular file of bounded size only, read at most once: never /dev/zero or a FIFO.
    data = read_regular_file(path, "a trace (.csv)", MAX_TRACE_BYTES)
    try:
        frame = pd.read_csv(io.BytesIO(data))
    except (OSError, ValueError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: not a readable CSV file ({str(err).splitlines()[0]})") from None
    missing = [c for c in TRACE_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: not a sins trace (missing columns: {', '.join(missing[:5])})")
    if frame.empty:
        raise InputError(f"{path}: holds no cycles")
    numeric = [c for c in TRACE_COLUMNS if c not in ("action", "good", "extended", "created")]
    values = frame[numeric].apply(pd.to_numeric, errors="coerce")
    bad = [c for c in numeric if values[c].isna().any() and c not in ("expected", "sm")]
    if bad:
        raise InputError(f"{path}: column {bad[0]} holds a value that is not a number")
    frame[numeric] = values
    unknown = set(frame["action"].astype(str)) - set(ACTIONS)
    if unknown:
        raise InputError(f"{path}: unknown action {sorted(unknown)[0]!r} in column action")
    return frame
