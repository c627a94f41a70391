"""World files: YAML, format version, metres.

A world is a rectangular arena (its boundary is always a wall), a start, a goal,
circular obstacles ``{x, y, r}`` and optional wall polylines::

    format: sins-world
    version: 1
    units: m
    meta: {kind: clutter, clutter: 0.15, seed: 7}
    arena: {width: 30.0, height: 30.0}
    start: [3.0, 3.0]
    goal: [27.0, 27.0]
    obstacles:
    - {x: 10.2, y: 4.1, r: 0.8}
    walls:
    - [[11.0, 12.0], [11.0, 18.0], [19.0, 18.0]]
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, field_validator

from sins.config import parse_model, read_yaml
from sins.errors import InputError
from sins.fileio import atomic_write_text

WORLD_FORMAT = "sins-world"
WORLD_VERSION = 1

# Limits (docs/reliability.md, *Limits*): a world within them is simulated, drawn and
# checked for solvability in bounded memory and time.
MAX_ARENA_SIZE = 200.0
"""Largest arena width or height, metres (the solvability grid is then 2000 × 2000 cells)."""
MAX_OBSTACLES = 10_000
"""Most circular obstacles in a world."""
MAX_WALL_POINTS = 10_000
"""Most wall polyline points in a world, over all walls."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class _Arena(_Strict):
    width: float = Field(gt=0.0, le=MAX_ARENA_SIZE)
    height: float = Field(gt=0.0, le=MAX_ARENA_SIZE)


class _Circle(_Strict):
    x: float
    y: float
    r: float

    @field_validator("r")
    @classmethod
    def _positive(cls, r: float) -> float:
        if r <= 0:
            raise ValueError(f"obstacle radius must be positive, got {r}")
        return r


class MapMeta(_Strict):
    """Where an imported world came from (``meta.map``; see :mod:`sins.maps`).

    ``source`` is the map's YAML file (relative to the world file's folder when it was
    written by ``sins world import``); ``offset`` is the point of the map frame at the
    world's ``(0, 0)`` (m): world = map − offset. ``cells`` is the part of the image the
    world covers: first column and row (from the image's bottom-left), columns, rows.
    """

    source: str = Field(min_length=1, max_length=4096)
    resolution: float = Field(gt=0.0, le=MAX_ARENA_SIZE)
    origin: tuple[float, float, float]
    offset: tuple[float, float]
    cells: tuple[int, int, int, int]
    negate: bool = False
    occupied_thresh: float = Field(ge=0.0, le=1.0)
    free_thresh: float = Field(ge=0.0, le=1.0)
    mode: Literal["trinary", "scale", "raw"] = "trinary"
    unknown: Literal["occupied", "free"] = "occupied"
    robot_radius: float = Field(gt=0.0, le=MAX_ARENA_SIZE)

    @field_validator("cells")
    @classmethod
    def _cells(cls, cells: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
        if min(cells[:2]) < 0 or min(cells[2:]) < 1:
            raise ValueError(f"must be [column, row, columns, rows] >= [0, 0, 1, 1], got {cells}")
        return cells


class _Meta(_Strict):
    kind: str = "custom"
    clutter: float | None = None
    seed: int | None = None
    generator: dict[str, Any] | None = None
    map: MapMeta | None = None


class _WorldFile(_Strict):
    format: str = WORLD_FORMAT
    version: int = WORLD_VERSION
    units: Literal["m"] = "m"
    meta: _Meta = _Meta()
    arena: _Arena
    start: tuple[float, float]
    goal: tuple[float, float]
    obstacles: list[_Circle] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    walls: list[list[tuple[float, float]]] = Field(default_factory=list, max_length=MAX_WALL_POINTS)

    @field_validator("walls")
    @classmethod
    def _wall_points(cls, walls: list[list[tuple[float, float]]]) -> Any:
        points = sum(len(line) for line in walls)
        if points > MAX_WALL_POINTS:
            raise ValueError(f"{points} wall points, more than the limit of {MAX_WALL_POINTS}")
        return walls


@dataclass(frozen=True)
class World:
    """A validated world. Arrays are read-only.

    Attributes:
        width, height: arena size (m); the arena spans ``[0, width] × [0, height]``.
        start, goal: ``(2,)`` positions (m).
        circles: ``(M, 3)`` obstacles as ``x, y, r``.
        walls: polylines, each ``(P, 2)`` with ``P >= 2``.
        kind, clutter, seed: metadata (``clutter`` is the requested covered fraction).
        map: for a world imported from an occupancy-grid map, where it came from.
    """

    width: float
    height: float
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    circles: NDArray[np.float64]
    walls: tuple[NDArray[np.float64], ...] = ()
    kind: str = "custom"
    clutter: float | None = None
    seed: int | None = None
    generator: dict[str, Any] = field(default_factory=dict)
    name: str = "world"
    map: MapMeta | None = None

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def covered_fraction(self) -> float:
        """Fraction of the arena's area covered by circular obstacles (assumed disjoint)."""
        return float(np.pi * np.sum(self.circles[:, 2] ** 2) / self.area)

    def contents(self) -> str:
        """What the arena holds, for a person: ``"72 obstacles, 15.0 % covered"``,
        ``"1 wall of 3 segments"``, both joined by ``", "``, or ``"empty"``."""
        parts = []
        n = int(self.circles.shape[0])
        if n:
            covered = 100 * self.covered_fraction
            parts.append(f"{n} obstacle{'s' * (n != 1)}, {covered:.1f} % covered")
        if self.walls:
            k = len(self.walls)
            segs = sum(len(line) - 1 for line in self.walls)
            parts.append(f"{k} wall{'s' * (k != 1)} of {segs} segment{'s' * (segs != 1)}")
        return ", ".join(parts) or "empty"

    def segments(self) -> NDArray[np.float64]:
        """``(K, 4)`` wall segments ``x0, y0, x1, y1``: the arena boundary, then the walls."""
        w, h = self.width, self.height
        box = np.array([[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]], dtype=np.float64)
        if not self.walls:
            return box
        # Every pair of consecutive points of all the walls end to end, less the pairs that
        # join one wall's last point to the next wall's first (a map has thousands of walls).
        points = np.concatenate(self.walls).reshape(-1, 2)
        pairs = np.hstack([points[:-1], points[1:]])
        last = np.cumsum([len(line) for line in self.walls]) - 1  # each wall's last point
        return np.vstack([box, np.delete(pairs, last[(last >= 0) & (last < len(pairs))], axis=0)])


def _check_geometry(world: World, source: str) -> None:
    for label, point in (("start", world.start), ("goal", world.goal)):
        x, y = point
        if not (0 < x < world.width and 0 < y < world.height):
            raise InputError(f"{source}: {label} {point.tolist()} is outside the arena")
        if len(world.circles):
            dist = np.hypot(world.circles[:, 0] - x, world.circles[:, 1] - y)
            inside = np.flatnonzero(dist < world.circles[:, 2])
            if inside.size:
                i = int(inside[0])
                c = world.circles[i]
                raise InputError(
                    f"{source}: {label} {point.tolist()} is inside obstacle {i} "
                    f"(x={c[0]}, y={c[1]}, r={c[2]})"
                )
    for i, line in enumerate(world.walls):
        if len(line) < 2:
            raise InputError(f"{source}: walls[{i}] needs at least two points")
        outside = (line[:, 0] < 0) | (line[:, 0] > world.width)
        outside |= (line[:, 1] < 0) | (line[:, 1] > world.height)
        if outside.any():
            point = line[int(np.flatnonzero(outside)[0])].tolist()
            raise InputError(f"{source}: walls[{i}] has a point {point} outside the arena")
    for i, (x, y, _) in enumerate(world.circles):
        if not (0 <= x <= world.width and 0 <= y <= world.height):
            raise InputError(f"{source}: obstacle {i} has its centre ({x}, {y}) outside the arena")


def check_goal_tolerance(world: World, tolerance: float) -> None:
    """Refuse a goal tolerance that the start already meets (every trial would be
    "reached" at 0 s): it must be below the start–goal distance."""
    distance = float(np.hypot(*(world.goal - world.start)))
    if not tolerance < distance:
        raise InputError(
            f"{world.name}: goal tolerance {tolerance:g} m must be smaller than the "
            f"start-goal distance {distance:.2f} m"
        )


def world_from_dict(data: Any, source: str, name: str = "world") -> World:
    """Validate a parsed YAML mapping into a :class:`World`."""
    if isinstance(data, dict) and data.get("format", WORLD_FORMAT) != WORLD_FORMAT:
        raise InputError(f"{source}: not a sins world file (format '{data.get('format')}')")
    if isinstance(data, dict) and isinstance(data.get("version"), int):
        if data["version"] > WORLD_VERSION:
            raise InputError(
                f"{source}: world format version {data['version']} is newer than "
                f"this sins supports ({WORLD_VERSION}); upgrade sins"
            )
    wf = parse_model(_WorldFile, data, source)
    if wf.version > WORLD_VERSION:
        raise InputError(
            f"{source}: world format version {wf.version} is newer than this sins supports "
            f"({WORLD_VERSION}); upgrade sins"
        )
    circles = np.array([[c.x, c.y, c.r] for c in wf.obstacles], dtype=np.float64).reshape(-1, 3)
    walls = tuple(np.asarray(line, dtype=np.float64).reshape(-1, 2) for line in wf.walls)
    world = World(
        width=wf.arena.width,
        height=wf.arena.height,
        start=np.asarray(wf.start, dtype=np.float64),
        goal=np.asarray(wf.goal, dtype=np.float64),
        circles=circles,
        walls=walls,
        kind=wf.meta.kind,
        clutter=wf.meta.clutter,
        seed=wf.meta.seed,
        generator=dict(wf.meta.generator or {}),
        name=name,
        map=wf.meta.map,
    )
    _check_geometry(world, source)
    for arr in (world.start, world.goal, world.circles, *world.walls):
        arr.setflags(write=False)
    return world


def world_digest(world: World) -> str:
    """SHA-256 of a world's geometry (float64, full precision) and clutter metadata."""
    h = hashlib.sha256(b"sins-world-digest/1\n")
    head = [world.width, world.height, *world.start, *world.goal]
    h.update(np.asarray(head, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(world.circles, dtype="<f8").tobytes())
    for line in world.walls:
        h.update(b"wall")
        h.update(np.ascontiguousarray(line, dtype="<f8").tobytes())
    h.update(f"kind={world.kind};clutter={world.clutter!r}".encode())
    return h.hexdigest()


def load_world(path: Path) -> World:
    """Load and validate a world file; any problem is a one-line ``InputError``."""
    return world_from_dict(read_yaml(path), str(path), name=path.stem)


def _r(v: float) -> float:
    return round(float(v), 4)


def _map_meta(m: MapMeta) -> dict[str, Any]:
    data: dict[str, Any] = m.model_dump(mode="json")  # tuples as lists, for safe_dump
    return data


def world_to_yaml(world: World) -> str:
    """Serialise deterministically (fixed key order, 4 decimals): same world ⇒ same bytes."""
    meta: dict[str, Any] = {"kind": world.kind}
    if world.clutter is not None:
        meta["clutter"] = _r(world.clutter)
    if world.seed is not None:
        meta["seed"] = int(world.seed)
    if world.generator:
        meta["generator"] = world.generator
    if world.map is not None:
        meta["map"] = _map_meta(world.map)
    doc: dict[str, Any] = {
        "format": WORLD_FORMAT,
        "version": WORLD_VERSION,
        "units": "m",
        "meta": meta,
        "arena": {"width": _r(world.width), "height": _r(world.height)},
        "start": [_r(v) for v in world.start],
        "goal": [_r(v) for v in world.goal],
        "obstacles": [{"x": _r(x), "y": _r(y), "r": _r(r)} for x, y, r in world.circles],
    }
    if world.walls:
        doc["walls"] = [[[_r(x), _r(y)] for x, y in line] for line in world.walls]
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)


def save_world(world: World, path: Path) -> None:
    """Write ``world`` to ``path`` atomically."""
    atomic_write_text(path, world_to_yaml(world))
