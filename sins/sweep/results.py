"""The results directory of a sweep, and how it is written so that it survives anything.

Layout of ``--out DIR``::

    DIR/manifest.json            provenance; its grid digest guards against mixing grids
    DIR/grid.yaml                the grid as run (canonical); worlds/ holds its worlds
    DIR/learners/CCCC-LLL.csv    one finished learner (cell CCCC, learner LLL)
    DIR/libraries/CCCC-LLL.npz   its final case library (with --save-libraries)
    DIR/partial/CCCC-LLL.npz     a learner under way: its rows and state as of its last
                                 finished trial (a checkpoint; gone once it finishes)
    DIR/trials.csv, cells.csv    assembled when every learner has finished

Only the parent process writes, each file by temp + fsync + rename: a learner file
exists completely or not at all, so "finished" simply means "its file exists". A
library is renamed into place before its learner file, so a finished learner's library
is never missing. After every trial a worker finishes, the parent replaces that
learner's checkpoint (one file: its rows and what it carries), so an interruption at any
instant — Ctrl-C, SIGTERM, ``kill -9`` — loses only trials still on their way from a
worker, and the same command continues each learner from its last finished trial with
the rows an uninterrupted run gives. A lock file keeps two sweeps out of one directory.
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

import numpy as np

from sins.agent.trials import rows_to_csv
from sins.cbr.library import MAX_LIBRARY_FILE_BYTES
from sins.errors import InputError, RunFailure, param
from sins.fileio import (
    atomic_open,
    atomic_write_bytes,
    atomic_write_text,
    check_regular_file,
    file_lock,
)
from sins.sweep.tasks import Checkpoint, LearnerResult

MANIFEST = "manifest.json"
GRID = "grid.yaml"
TRIALS = "trials.csv"
CELLS = "cells.csv"
LOCK = ".sweep.lock"
_LEARNER = re.compile(r"^(\d{4,})-(\d{3,})\.csv$")
_TEMP = re.compile(r"^\..+\.tmp$")
"""A temp file of ``sins.fileio.atomic_open`` (``.NAME.RANDOM.tmp``), never renamed."""
_SCAFFOLD = frozenset({LOCK, GRID, "worlds", "learners", "libraries", "partial"})
CHECKPOINT_FORMAT = "sins-sweep-checkpoint"
CHECKPOINT_VERSION = 1
MAX_CHECKPOINT_BYTES = MAX_LIBRARY_FILE_BYTES + 64 * 2**20
"""Largest checkpoint file: a library at its largest and 64 MiB of rows."""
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
        self.partial = root / "partial"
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
        for folder in (self.root, self.learners, self.libraries, self.worlds, self.partial):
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

    def write_finished(
        self, key: tuple[int, int], lines: Sequence[str], columns: Sequence[str],
        library: bytes | None = None,
    ) -> Path:
        """Write a finished learner from its rows' CSV data ``lines`` (a checkpoint's,
        then the rest), then drop its checkpoint."""
        name = learner_name(*key)
        if library is not None:
            atomic_write_bytes(self.libraries / f"{name}.npz", library)
        path = self.learners / f"{name}.csv"
        atomic_write_text(path, ",".join(columns) + "\n" + "".join(lines))
        fsync_dir(self.learners)
        self.drop_checkpoint(key)
        return path

    # ------------------------------------------------------------ checkpoints

    def write_checkpoint(
        self, key: tuple[int, int], lines: Sequence[str], columns: Sequence[str],
        state: Checkpoint,
    ) -> None:
        """Replace ``key``'s checkpoint: the CSV data ``lines`` of its finished trials and
        ``state`` (the learner after the last of them)."""
        kept = state.kept
        arrays = {
            "format": np.array(CHECKPOINT_FORMAT),
            "version": np.array(CHECKPOINT_VERSION, dtype=np.int64),
            "experience": np.array(state.experience, dtype=np.int64),
            "header": np.array(",".join(columns)),
            "rows": np.array("".join(lines)),
            "library": np.frombuffer(state.library or b"", dtype=np.uint8),
            "has_kept": np.array(kept is not None and kept.origin is not None),
            "kept_origin": np.zeros(2) if kept is None or kept.origin is None else kept.origin,
            "kept_cells": np.zeros((0, 2), np.int16) if kept is None else kept.cells,
            "kept_time": np.zeros(0, np.float32) if kept is None else kept.time,
        }
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)  # type: ignore[arg-type]
        atomic_write_bytes(self.partial / f"{learner_name(*key)}.npz", buffer.getvalue())

    def drop_checkpoint(self, key: tuple[int, int]) -> None:
        with contextlib.suppress(FileNotFoundError):
            (self.partial / f"{learner_name(*key)}.npz").unlink()

    def checkpoints(
        self, columns: Sequence[str], trials: int
    ) -> dict[tuple[int, int], tuple[list[str], Checkpoint]]:
        """Every learner's checkpoint (its rows' CSV data lines, its state), checked:
        a file that is not one of this grid is refused with one line."""
        out: dict[tuple[int, int], tuple[list[str], Checkpoint]] = {}
        if not self.partial.is_dir():
            return out
        for path in sorted(self.partial.glob("*.npz")):
            match = re.match(r"^(\d{4,})-(\d{3,})\.npz$", path.name)
            if match:
                key = (int(match.group(1)), int(match.group(2)))
                out[key] = _read_checkpoint(path, columns, trials)
        return out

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


def _read_checkpoint(
    path: Path, columns: Sequence[str], trials: int
) -> tuple[list[str], Checkpoint]:
    """A checkpoint file's rows and state; anything amiss is one line (move it away)."""
    from sins.agent.avoid_past import DeadEnds
    from sins.config import MAX_PAST_CELLS

    def bad(why: str) -> InputError:
        return InputError(f"{path}: {why}; move it away and rerun to redo that learner")

    check_regular_file(path, "a sweep checkpoint (.npz)", MAX_CHECKPOINT_BYTES)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except Exception as err:  # a torn or foreign file
        raise bad(f"not a sweep checkpoint ({type(err).__name__})") from None
    try:
        if str(arrays["format"]) != CHECKPOINT_FORMAT or int(arrays["version"]) != 1:
            raise bad("not a sweep checkpoint of this sins")
        if str(arrays["header"]) != ",".join(columns):
            raise bad("a checkpoint of another grid (its columns differ)")
        experience = int(arrays["experience"])
        lines = str(arrays["rows"]).splitlines(keepends=True)
        if not 1 <= experience <= trials or len(lines) != experience:
            raise bad(f"{len(lines)} rows for {experience} trials of experience")
        library = arrays["library"]
        if library.dtype != np.uint8 or library.ndim != 1:
            raise bad("its library is not bytes")
        kept = None
        if bool(arrays["has_kept"]):
            cells, time = arrays["kept_cells"], arrays["kept_time"]
            if (cells.dtype != np.int16 or cells.ndim != 2 or cells.shape[1:] != (2,)
                    or time.dtype != np.float32 or time.shape != (cells.shape[0],)
                    or cells.shape[0] > MAX_PAST_CELLS or arrays["kept_origin"].shape != (2,)
                    or not np.all(np.isfinite(arrays["kept_origin"]))
                    or not np.all(np.isfinite(time))):
                raise bad("its dead ends are malformed")
            kept = DeadEnds(arrays["kept_origin"].astype(np.float64), cells, time)
    except KeyError as err:
        raise bad(f"not a sweep checkpoint (no {err})") from None
    state = Checkpoint(experience, bytes(library.tobytes()) or None, kept)
    return lines, state
