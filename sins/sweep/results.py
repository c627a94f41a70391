"""The results directory of a sweep, and how it is written so that it survives anything.

Layout of ``--out DIR``::

    DIR/manifest.json            provenance; its grid digest guards against mixing grids
    DIR/grid.yaml                the grid as run (canonical); worlds/ holds its worlds
    DIR/learners/CCCC-LLL.csv    one finished learner (cell CCCC, learner LLL)
    DIR/libraries/CCCC-LLL.npz   its final case library (with --save-libraries)
    DIR/trials.csv, cells.csv    assembled when every learner has finished

Only the parent process writes, one learner at a time, each file by temp + fsync +
rename: a learner file exists completely or not at all, so "finished" simply means "its
file exists". A library is renamed into place before its learner file, so a finished
learner's library is never missing. A lock file keeps two sweeps out of one directory.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from sins.agent.trials import rows_to_csv
from sins.errors import InputError, RunFailure, param
from sins.fileio import atomic_open, atomic_write_bytes, atomic_write_text, file_lock
from sins.sweep.tasks import LearnerResult

MANIFEST = "manifest.json"
GRID = "grid.yaml"
TRIALS = "trials.csv"
CELLS = "cells.csv"
LOCK = ".sweep.lock"
_LEARNER = re.compile(r"^(\d{4,})-(\d{3,})\.csv$")
_TEMP = re.compile(r"^\..+\.tmp$")
"""A temp file of ``sins.fileio.atomic_open`` (``.NAME.RANDOM.tmp``), never renamed."""
_SCAFFOLD = frozenset({LOCK, GRID, "worlds", "learners", "libraries"})
"""What a directory may hold before its manifest exists (an interrupted first start)."""


def learner_name(cell: int, learner: int) -> str:
    """``0003-001``: the stem of a learner's files (sorts as (cell, learner))."""
    return f"{cell:04d}-{learner:03d}"


class ResultsDir:
    """Paths and safe writes under one sweep output directory."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.learners = root / "learners"
        self.libraries = root / "libraries"
        self.worlds = root / "worlds"
        self.manifest = root / MANIFEST
        self.grid = root / GRID
        self.trials = root / TRIALS
        self.cells = root / CELLS

    # ------------------------------------------------------------ state

    def check_usable(self) -> bool:
        """Whether the directory already holds a sweep (``True``: a manifest exists).

        Raises :class:`InputError` when it is a file, or a non-empty directory that is not
        a sweep's, so a typo in ``--out`` cannot litter or mix into unrelated files.
        """
        if self.root.exists() and not self.root.is_dir():
            raise InputError(f"{param('out')} {self.root}: is a file, expected a directory")
        if self.manifest.is_file():
            return True
        if self.root.is_dir():
            foreign = sorted(
                p.name
                for p in self.root.iterdir()
                if p.name not in _SCAFFOLD and not _TEMP.match(p.name)
            )
            if foreign or any(self.learners.glob("*.csv")):
                shown = ", ".join(foreign[:3]) or "learners/"
                raise InputError(
                    f"{param('out')} {self.root}: not empty and not a sweep's results directory "
                    f"(holds {shown}, no {MANIFEST}); choose a new {param('out')}"
                )
        return False

    def read_manifest(self) -> dict[str, Any]:
        try:
            data = json.loads(self.manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise InputError(
                f"{self.manifest}: unreadable ({err}); choose a new {param('out')}"
            ) from None
        if not isinstance(data, dict) or data.get("format") != "sins-sweep-manifest":
            raise InputError(
                f"{self.manifest}: not a sins sweep manifest; choose a new {param('out')}"
            )
        return data

    def write_manifest(self, data: dict[str, Any]) -> None:
        atomic_write_text(self.manifest, json.dumps(data, indent=2, sort_keys=False) + "\n")

    def finished(self) -> set[tuple[int, int]]:
        """``(cell, learner)`` of every learner whose file exists."""
        if not self.learners.is_dir():
            return set()
        out = set()
        for path in self.learners.iterdir():
            match = _LEARNER.match(path.name)
            if match:
                out.add((int(match.group(1)), int(match.group(2))))
        return out

    def remove_stale_temps(self) -> int:
        """Delete temp files an interrupted write left behind (they were never renamed, so
        they are not results). Call under :meth:`lock`. Returns how many were removed."""
        removed = 0
        for folder in (self.root, self.learners, self.libraries, self.worlds):
            if not folder.is_dir():
                continue
            for path in folder.glob(".*.tmp"):
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
                    removed += 1
        return removed

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold an exclusive lock on the directory (``sins.fileio.file_lock`` on
        ``DIR/.sweep.lock``: released by the OS even on kill -9)."""
        self.root.mkdir(parents=True, exist_ok=True)
        busy = (
            f"{param('out')} {self.root}: another sweep is writing there now; wait for it to "
            f"finish or choose another {param('out')}"
        )
        with file_lock(self.root / LOCK, busy):
            yield

    # ------------------------------------------------------------ writes

    def write_learner(self, result: LearnerResult, columns: Sequence[str]) -> Path:
        """Write one finished learner: its library first (if any), then its rows."""
        name = learner_name(result.cell, result.learner)
        if result.library is not None:
            atomic_write_bytes(self.libraries / f"{name}.npz", result.library)
        path = self.learners / f"{name}.csv"
        atomic_write_text(path, rows_to_csv(result.rows, columns))
        fsync_dir(self.learners)
        return path

    def learner_lines(self, key: tuple[int, int], columns: Sequence[str]) -> list[str]:
        """The data lines of a learner file, checked against the expected header."""
        path = self.learners / f"{learner_name(*key)}.csv"
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines(keepends=True)
        header = ",".join(columns) + "\n"
        if not lines or lines[0] != header:
            raise RunFailure(
                f"{path}: not a learner file of this grid (unexpected header); move it away "
                "and rerun to redo that learner"
            )
        return lines[1:]

    def assemble_trials(
        self, keys: Sequence[tuple[int, int]], columns: Sequence[str], trials: int
    ) -> int:
        """Write ``trials.csv``: the header, then every learner's rows in ``keys`` order
        (streamed, verbatim). Returns the number of rows."""
        n = 0
        with atomic_open(self.trials, "wb") as fh:
            fh.write((",".join(columns) + "\n").encode("utf-8"))
            for key in keys:
                lines = self.learner_lines(key, columns)
                if len(lines) != trials:
                    raise RunFailure(
                        f"{self.learners / learner_name(*key)}.csv: {len(lines)} rows, expected "
                        f"{trials}; move it away and rerun to redo that learner"
                    )
                fh.write("".join(lines).encode("utf-8"))
                n += len(lines)
        return n

    def read_learner(self, key: tuple[int, int], columns: Sequence[str]) -> list[dict[str, str]]:
        """A learner's rows as strings (column → text)."""
        lines = self.learner_lines(key, columns)
        return list(csv.DictReader(io.StringIO("".join(lines)), fieldnames=list(columns)))


def write_csv(path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> None:
    """Write rows atomically as CSV with a header."""
    atomic_write_text(path, rows_to_csv(rows, columns))


def fsync_dir(path: Path) -> None:
    """Make renames in ``path`` durable (best effort; not every OS allows it)."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
