"""The results directory of a sweep, and how it is written so that it survives anything.

Layout of ``--out DIR``::

    DIR/manifest.json            provenance; its grid digest guards against mixing grids
    DIR/grid.yaml                the grid as run (canonical); worlds/ holds its worlds
    DIR/learners/CCCC-LLL.csv    one finished learner (cell CCCC, learner LLL)
    DIR/libraries/CCCC-LLL.npz   its final case library (with --save-libraries)
    DIR/partial/CCCC-LLL.ckpt    a learner under way: its rows and state as of its last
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
import math
import os
import re
import zlib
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
CHECKPOINT_VERSION = 2
CHECKPOINT_SUFFIX = ".ckpt"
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
        """Keep ``key``'s checkpoint: the CSV data ``lines`` of its finished trials and
        ``state`` (the learner after the last of them).

        Two slots per learner (``NAME.a.ckpt``, ``NAME.b.ckpt``), written in turn in
        place: a JSON header line (format, experience, columns, the sizes of what
        follows, their CRC-32, the dead ends' corner), then the rows (UTF-8), the library
        (a :func:`~sins.cbr.library.library_snapshot`) and the dead ends' cells (int16)
        and times (float32). A write cut short leaves its slot failing its CRC and the
        other slot, one trial older, whole.
        (In place, without the rename and flush of :func:`~sins.fileio.atomic_open`: a
        sweep replaces a checkpoint after every trial of every learner.)"""
        rows = "".join(lines).encode("utf-8")
        library = state.library or b""
        kept = state.kept if state.kept is not None and state.kept.origin is not None else None
        cells = b"" if kept is None else np.ascontiguousarray(kept.cells, np.int16).tobytes()
        times = b"" if kept is None else np.ascontiguousarray(kept.time, np.float32).tobytes()
        payload = rows + library + cells + times
        header = {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "experience": state.experience,
            "columns": ",".join(columns),
            "sizes": [len(rows), len(library), len(cells), len(times)],
            "crc32": zlib.crc32(payload),
            "origin": None if kept is None or kept.origin is None else kept.origin.tolist(),
        }
        head = (json.dumps(header, separators=(",", ":")) + "\n").encode("utf-8")
        name = f"{learner_name(*key)}.{'ab'[state.experience % 2]}{CHECKPOINT_SUFFIX}"
        slot = self.partial / name
        self.partial.mkdir(parents=True, exist_ok=True)
        data = head + payload
        fd = os.open(slot, os.O_WRONLY | os.O_CREAT, 0o644)
        try:
            os.pwrite(fd, data, 0)
            os.ftruncate(fd, len(data))
        finally:
            os.close(fd)

    def drop_checkpoint(self, key: tuple[int, int]) -> None:
        for slot in "ab":
            with contextlib.suppress(FileNotFoundError):
                (self.partial / f"{learner_name(*key)}.{slot}{CHECKPOINT_SUFFIX}").unlink()

    def checkpoints(
        self, columns: Sequence[str], trials: int
    ) -> tuple[dict[tuple[int, int], tuple[list[str], Checkpoint]], list[str]]:
        """Every learner's newest whole checkpoint (its rows' CSV data lines, its state),
        and a note for each learner none of whose slots is whole (torn, foreign, another
        grid's): that learner starts again."""
        out: dict[tuple[int, int], tuple[list[str], Checkpoint]] = {}
        notes: list[str] = []
        if not self.partial.is_dir():
            return out, notes
        slots: dict[tuple[int, int], list[Path]] = {}
        for path in sorted(self.partial.glob(f"*{CHECKPOINT_SUFFIX}")):
            match = re.match(r"^(\d{4,})-(\d{3,})\.[ab]\.ckpt$", path.name)
            if match:
                slots.setdefault((int(match.group(1)), int(match.group(2))), []).append(path)
        for key, paths in slots.items():
            found, why = [], []
            for path in paths:
                try:
                    found.append(_read_checkpoint(path, columns, trials))
                except InputError as err:
                    why.append(str(err))
            if found:
                out[key] = max(found, key=lambda held: held[1].experience)
            else:
                notes.append(f"{why[0]}: learner {learner_name(*key)} starts again")
                self.drop_checkpoint(key)
        return out, notes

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
        return InputError(f"{path}: {why}")

    check_regular_file(path, "a sweep checkpoint", MAX_CHECKPOINT_BYTES)
    data = path.read_bytes()
    end = data.find(b"\n", 0, 4096)
    try:
        header = json.loads(data[:end]) if end > 0 else None
    except ValueError:
        header = None
    if not isinstance(header, dict) or header.get("format") != CHECKPOINT_FORMAT:
        raise bad("not a sweep checkpoint")
    if header.get("version") != CHECKPOINT_VERSION:
        raise bad(f"a checkpoint of version {header.get('version')!r}, not of this sins")
    if header.get("columns") != ",".join(columns):
        raise bad("a checkpoint of another grid (its columns differ)")
    sizes, experience, origin = header.get("sizes"), header.get("experience"), header.get("origin")
    if (not isinstance(sizes, list) or len(sizes) != 4
            or not all(isinstance(s, int) and s >= 0 for s in sizes)
            or end + 1 + sum(sizes) > len(data)
            or zlib.crc32(data[end + 1 : end + 1 + sum(sizes)]) != header.get("crc32")):
        raise bad("a checkpoint cut short, or edited (its parts fail their check)")
    if not isinstance(experience, int) or not 1 <= experience <= trials:
        raise bad(f"experience {experience!r} outside 1..{trials}")
    at = end + 1
    parts = []
    for size in sizes:
        parts.append(data[at : at + size])
        at += size
    try:
        lines = parts[0].decode("utf-8").splitlines(keepends=True)
    except UnicodeDecodeError:
        raise bad("its rows are not UTF-8 text") from None
    if len(lines) != experience:
        raise bad(f"{len(lines)} rows for {experience} trials of experience")
    kept = None
    if origin is not None:
        cells_bytes, time_bytes = parts[2], parts[3]
        if (not isinstance(origin, list) or len(origin) != 2
                or not all(isinstance(v, float) and math.isfinite(v) for v in origin)
                or len(cells_bytes) % 4 or len(time_bytes) != len(cells_bytes)
                or len(cells_bytes) // 4 > MAX_PAST_CELLS):
            raise bad("its dead ends are malformed")
        cells = np.frombuffer(cells_bytes, dtype=np.int16).reshape(-1, 2).copy()
        time = np.frombuffer(time_bytes, dtype=np.float32).copy()
        if time.shape[0] != cells.shape[0] or not np.all(np.isfinite(time)):
            raise bad("its dead ends are malformed")
        kept = DeadEnds(np.array(origin, dtype=np.float64), cells, time)
    state = Checkpoint(experience, parts[1] or None, kept)
    return lines, state
