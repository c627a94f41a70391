"""What kind of sins file a path is, from a cheap look at it, so that a command given the
wrong kind can say what it was given instead of failing on its contents.

:func:`sniff` reads at most :data:`SNIFF_BYTES` of a file (a YAML file, bounded by
:func:`sins.config.read_yaml`, whole) and never raises: a file it does not recognise is
``None``, and the command's own loader then says what is wrong with it. It only answers a
kind when the file positively is one (a world says ``format: sins-world``; a case library
is a zip archive; …), so a file of the kind a command expects is never refused by it.
"""

from __future__ import annotations

import enum
import re
from pathlib import Path

SNIFF_BYTES = 64 * 2**10
"""How much of a CSV or binary file :func:`sniff` reads (its first line, its magic)."""


class FileKind(enum.Enum):
    """The kinds of file sins reads or writes; the value describes one in a sentence."""

    WORLD = "a world file"
    GRID = "a sweep grid (factors, worlds, learners)"
    SUITE = "a league suite (families, arms)"
    CONFIG = "a configuration file"
    CALIBRATION = "a robot calibration file"
    LIBRARY = "a case library (.npz archive)"
    TRIALS = "a trials.csv of results"
    TRACE = "a learner's trace (.csv)"
    RUN_RESULTS = "a run's output directory"
    SWEEP_RESULTS = "a sweep's results directory"
    MAP = "a ROS map_server map (its YAML)"
    GAZEBO = "a Gazebo world (SDF)"
    IMAGE = "an image"

    @property
    def description(self) -> str:
        return str(self.value)


_MAGIC = {
    b"PK\x03\x04": FileKind.LIBRARY,  # zip: what numpy's .npz is
    b"\x89PNG": FileKind.IMAGE,
    b"GIF8": FileKind.IMAGE,
    b"\xff\xd8\xff": FileKind.IMAGE,
}

_PGM = re.compile(rb"P[25]\s")
"""A PGM image (plain or raw), as map_server maps are saved."""

_YAML_SUFFIXES = (".yaml", ".yml")

_SDF = re.compile(rb"(\xef\xbb\xbf)?\s*(<\?xml[^>]*\?>\s*)?(<!--.*?-->\s*)*<sdf[\s>]", re.DOTALL)
"""An SDF document: its root element ``<sdf``, after an optional XML declaration and
comments."""

GRID_KEYS = frozenset({"factors", "worlds", "learners"})
"""Top-level keys that only a sweep grid file has (a world file has none of them): how
:func:`sniff` knows a grid. Here rather than in :mod:`sins.sweep.grid`, whose import
loads the whole sweep machinery (half a second) for every command that sniffs a file."""


SUITE_KEYS = frozenset({"families", "arms"})
"""Top-level keys a league suite (``sins compare``) has together, and no other file."""


def sniff(path: Path) -> FileKind | None:
    """The kind of ``path`` (a file or a directory), or ``None`` when it is none of
    :class:`FileKind` for sure (missing, unreadable, empty, or unrecognised)."""
    try:
        if path.is_dir():
            return _sniff_directory(path)
        if not path.is_file():
            return None
        with path.open("rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError:
        return None
    for magic, kind in _MAGIC.items():
        if head.startswith(magic):
            return kind
    if _PGM.match(head) or (head.startswith(b"BM") and b"\0" in head[:14]):
        return FileKind.IMAGE
    if _SDF.match(head):
        return FileKind.GAZEBO
    if b"\0" in head:
        return None
    first = head.split(b"\n", 1)[0].decode("utf-8", "replace").strip()
    csv_kind = _sniff_csv_header(first)
    if csv_kind is not None:
        return csv_kind
    if path.suffix.lower() in _YAML_SUFFIXES or b":" in head:
        return _sniff_yaml(path)
    return None


def _sniff_directory(path: Path) -> FileKind | None:
    if (path / "manifest.json").is_file():
        return FileKind.SWEEP_RESULTS
    if (path / "trials.csv").is_file():
        return FileKind.RUN_RESULTS
    return None


def _sniff_csv_header(line: str) -> FileKind | None:
    from sins.cbr.trace import TRACE_COLUMNS

    columns = {c.strip() for c in line.split(",")}
    if len(columns) < 3:
        return None
    if {"experience", "time", "reached"} <= columns:
        return FileKind.TRIALS
    if set(TRACE_COLUMNS[:3]) <= columns:
        return FileKind.TRACE
    return None


def _sniff_yaml(path: Path) -> FileKind | None:
    from sins.config import SinsConfig, read_yaml
    from sins.errors import InputError
    from sins.sim.world import WORLD_FORMAT

    try:
        data = read_yaml(path)
    except InputError:
        return None
    if not isinstance(data, dict) or not data:
        return None
    keys = {str(k) for k in data}
    if data.get("format") == WORLD_FORMAT or {"arena", "start", "goal"} <= keys:
        return FileKind.WORLD
    if SUITE_KEYS <= keys:
        return FileKind.SUITE
    if keys & GRID_KEYS:
        return FileKind.GRID
    if {"image", "resolution"} <= keys:
        return FileKind.MAP
    from sins.robot.calibration import Calibration

    calibration_only = set(Calibration.model_fields) - {"version"}
    if keys & calibration_only and keys <= set(Calibration.model_fields):
        return FileKind.CALIBRATION
    from sins.config.versions import OLD_SECTIONS

    config_keys = set(SinsConfig.model_fields) | {"preset"} | OLD_SECTIONS  # older versions
    if keys - {"version"} and keys <= config_keys:
        return FileKind.CONFIG
    return None
