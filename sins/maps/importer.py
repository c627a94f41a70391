"""A ``map_server`` map, a start and a goal, as a sins world (``sins world import``).

1. The map is read as ``map_server`` reads it (:func:`sins.maps.ros.read_map`); occupied
   cells are obstacles, and so are unknown cells unless ``unknown="free"``.
2. The world is the smallest rectangle of cells holding every free cell: beyond it the
   map is all obstacle, so the arena's wall stands where that obstacle begins and the
   free space is unchanged. World coordinates are map coordinates less the rectangle's
   bottom-left corner (``meta.map.offset``).
3. The obstacles' outline becomes axis-aligned walls (:mod:`sins.maps.geometry`).
4. Start and goal (map coordinates) must lie in the map, in free cells, with room for
   the robot, and be joined by a path it fits along (:func:`_path_exists`: a "yes" is
   conservative, by under 1 cm on a 0.05 m map whose free part spans up to 250 × 250
   cells, by at most 1.21 cells on the largest maps).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from sins.config import MAX_ROBOT_RADIUS, ROBOT_RADIUS, check_number, parse_yaml
from sins.errors import InputError, param
from sins.maps.geometry import walls_from_grid
from sins.maps.ros import OccupancyMap, read_map
from sins.sim.generate import MAX_GRID_CELLS
from sins.sim.simbody import WALL_RADIUS
from sins.sim.world import (
    MAX_ARENA_SIZE,
    MapMeta,
    World,
    save_world,
    world_from_dict,
    world_to_yaml,
)

Unknown = Literal["occupied", "free"]


def blocked_cells(occupancy: OccupancyMap, unknown: Unknown) -> NDArray[np.bool_]:
    """``(rows, cols)`` cells the robot cannot enter: occupied, and unknown unless
    ``unknown == "free"``."""
    occupied, unknown_cells = occupancy.classes()
    return occupied | unknown_cells if unknown == "occupied" else occupied.copy()


def _crop(blocked: NDArray[np.bool_], source: str, res: float) -> tuple[int, int, int, int]:
    """``(col0, row0, cols, rows)`` of the smallest rectangle holding every free cell."""
    free_rows = np.flatnonzero(~blocked.all(axis=1))
    free_cols = np.flatnonzero(~blocked.all(axis=0))
    if free_rows.size == 0:
        raise InputError(f"{source}: the map has no free cell")
    r0, r1 = int(free_rows[0]), int(free_rows[-1]) + 1
    c0, c1 = int(free_cols[0]), int(free_cols[-1]) + 1
    cols, rows = c1 - c0, r1 - r0
    if max(cols, rows) * res > MAX_ARENA_SIZE:
        raise InputError(
            f"{source}: its free space spans {cols * res:g} x {rows * res:g} m, more than the "
            f"arena limit of {MAX_ARENA_SIZE:g} m a side"
        )
    if cols * rows > MAX_GRID_CELLS:
        raise InputError(
            f"{source}: its free space spans {cols} x {rows} cells, more than the limit of "
            f"{MAX_GRID_CELLS:,} cells"
        )
    return c0, r0, cols, rows


def _clearance_at(
    point: NDArray[np.float64], blocked: NDArray[np.bool_], res: float, reach: float
) -> float:
    """Distance (m) from ``point`` (grid frame) to the nearest blocked cell or the grid's
    border, looked for within ``reach``; ``reach`` if none is nearer."""
    rows, cols = blocked.shape
    best = min(point[0], point[1], cols * res - point[0], rows * res - point[1], reach)
    i0 = max(0, math.floor((point[0] - reach) / res))
    i1 = min(cols, math.ceil((point[0] + reach) / res))
    j0 = max(0, math.floor((point[1] - reach) / res))
    j1 = min(rows, math.ceil((point[1] + reach) / res))
    jj, ii = np.nonzero(blocked[j0:j1, i0:i1])
    if ii.size:
        # distance from the point to each blocked square [i, i+1] x [j, j+1] (times res)
        lo_x, lo_y = (ii + i0) * res, (jj + j0) * res
        dx = np.maximum(np.maximum(lo_x - point[0], point[0] - (lo_x + res)), 0.0)
        dy = np.maximum(np.maximum(lo_y - point[1], point[1] - (lo_y + res)), 0.0)
        best = min(best, float(np.hypot(dx, dy).min()))
    return float(best)


def _check_point(
    label: str,
    xy: tuple[float, float],
    occupancy: OccupancyMap,
    blocked: NDArray[np.bool_],
    crop: tuple[int, int, int, int],
    clearance: float,
) -> NDArray[np.float64]:
    """``xy`` (map frame) in the world frame, after checking it is in the map, in a free
    cell and at least ``clearance`` from every obstacle."""
    source, res = str(occupancy.source), occupancy.resolution
    rows, cols = occupancy.shape
    ox, oy = occupancy.origin
    x, y = (check_number(v, f"{label} {'xy'[k]}", unit="m") for k, v in enumerate(xy))
    x1, y1 = ox + cols * res, oy + rows * res
    if not (ox < x < x1 and oy < y < y1):
        raise InputError(
            f"{source}: {param(label)} ({x:g}, {y:g}) is outside the map, which spans "
            f"[{ox:g}, {x1:g}] x [{oy:g}, {y1:g}] m"
        )
    i, j = min(int((x - ox) / res), cols - 1), min(int((y - oy) / res), rows - 1)
    if blocked[j, i]:
        what = "an occupied cell" if occupancy.values[j, i] == 100 else "an unknown cell"
        hint = (
            ""
            if occupancy.values[j, i] == 100
            else f" (unknown cells are obstacles unless {param('unknown')} free)"
        )
        raise InputError(f"{source}: {param(label)} ({x:g}, {y:g}) is in {what}{hint}")
    c0, r0, ccols, crows = crop
    # rounded as the world file will hold it, so that the point checked is the one saved
    local = np.round(np.array([x - ox - c0 * res, y - oy - r0 * res]), 4)
    sub = blocked[r0 : r0 + crows, c0 : c0 + ccols]
    gap = _clearance_at(local, sub, res, clearance)
    if gap < clearance:
        raise InputError(
            f"{source}: the robot (radius {clearance - WALL_RADIUS:g} m) does not fit at the "
            f"{label} ({x:g}, {y:g}): an obstacle is {gap:.3f} m away"
        )
    return local


MAX_PATH_SUPERSAMPLING = 8
"""The path check splits each map cell into up to this many sub-cells a side."""


def path_check_step(cells: int, res: float) -> float:
    """The sub-cell size (m) of the path check for a grid of ``cells`` map cells: the map's
    cells split ``k`` ways a side, ``k`` the largest of 1..:data:`MAX_PATH_SUPERSAMPLING`
    keeping the grid within :data:`~sins.sim.generate.MAX_GRID_CELLS`."""
    k = max(1, min(MAX_PATH_SUPERSAMPLING, math.isqrt(MAX_GRID_CELLS // max(1, cells))))
    return res / k


def path_slack(step: float) -> float:
    """How much more than the robot's clearance the path check demands (m): half a
    sub-cell's diagonal (its centre to the nearest obstacle point) plus half a sub-cell
    (between two neighbouring centres)."""
    return step * (math.sqrt(0.5) + 0.5)


def _path_exists(
    sub: NDArray[np.bool_],
    res: float,
    clearance: float,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
) -> bool:
    """Whether the points ``a`` and ``b`` (grid frame, m) are joined by a path that keeps
    ``clearance`` from every blocked cell and the grid's border.

    On a grid of sub-cells (:func:`path_check_step`), a sub-cell centre is kept when its
    distance to the nearest blocked sub-cell centre (a Euclidean distance transform) less
    :func:`path_slack` is at least ``clearance``; then every point of the straight moves
    between 4-connected kept centres keeps ``clearance`` (a "yes" is conservative)."""
    step = path_check_step(sub.size, res)
    k = round(res / step)
    fine = np.repeat(np.repeat(sub, k, axis=0), k, axis=1) if k > 1 else sub
    padded = np.pad(~fine, 1, constant_values=False)  # the arena wall around the grid
    centre_gap = ndimage.distance_transform_edt(padded) * step
    fits = (centre_gap - path_slack(step) >= clearance)[1:-1, 1:-1]
    labels, _ = ndimage.label(fits)
    rows, cols = fine.shape
    ai, aj = min(int(a[0] / step), cols - 1), min(int(a[1] / step), rows - 1)
    bi, bj = min(int(b[0] / step), cols - 1), min(int(b[1] / step), rows - 1)
    la, lb = labels[aj, ai], labels[bj, bi]
    return bool(la != 0 and la == lb)


def relative_source(map_yaml: Path, output: Path | None) -> str:
    """How a world written to ``output`` names the file it was imported from: relative to
    ``output``'s folder (so the pair can move together), or as given without ``output``."""
    if output is None:
        return str(map_yaml)
    try:
        return os.path.relpath(map_yaml.resolve(), output.resolve().parent)
    except ValueError:  # another drive (Windows)
        return str(map_yaml.resolve())


def import_map(
    map_yaml: str | os.PathLike[str],
    start: tuple[float, float],
    goal: tuple[float, float],
    *,
    unknown: Unknown = "occupied",
    robot_radius: float = ROBOT_RADIUS,
    output: str | os.PathLike[str] | None = None,
) -> World:
    """The world of a ``map_server`` map (see the module docstring), written to ``output``
    (atomically) if given.

    Args:
        map_yaml: the map's YAML file.
        start, goal: ``(x, y)`` in the map frame (m), as ROS tools show them.
        unknown: ``"occupied"`` (unknown cells are obstacles) or ``"free"``.
        robot_radius: the robot the start, goal and path are checked for (m).
        output: a world file to write; ``meta.map.source`` is then relative to its folder.

    Returns:
        The validated world (``kind: map``), as loading the written file gives it.

    Raises:
        InputError: a bad map (:func:`sins.maps.ros.read_map`), a map beyond the world
            limits, a start or goal outside the map, in an obstacle or without room for
            the robot, or no path between them; nothing is written.
    """
    if unknown not in ("occupied", "free"):
        raise InputError(f"{param('unknown')} must be occupied or free, got {unknown!r}")
    check_number(
        robot_radius, param("robot_radius"), 0.0, MAX_ROBOT_RADIUS, low_open=True, unit="m"
    )
    path = Path(map_yaml)
    occupancy = read_map(path)
    source, res = str(path), occupancy.resolution
    blocked = blocked_cells(occupancy, unknown)
    crop = _crop(blocked, source, res)
    clearance = robot_radius + WALL_RADIUS
    a = _check_point("start", start, occupancy, blocked, crop, clearance)
    b = _check_point("goal", goal, occupancy, blocked, crop, clearance)
    c0, r0, cols, rows = crop
    sub = blocked[r0 : r0 + rows, c0 : c0 + cols]
    if not _path_exists(sub, res, clearance, a, b):
        slack = path_slack(path_check_step(sub.size, res))
        raise InputError(
            f"{source}: no path from the start to the goal for a robot of radius "
            f"{robot_radius:g} m (with {WALL_RADIUS:g} m walls and {slack:.3f} m to spare)"
        )
    walls = walls_from_grid(sub, res, source)
    ox, oy = occupancy.origin
    out = None if output is None else Path(output)
    meta = MapMeta(
        source=relative_source(path, out),
        resolution=res,
        origin=(ox, oy, 0.0),
        offset=(round(ox + c0 * res, 9), round(oy + r0 * res, 9)),
        cells=crop,
        negate=occupancy.negate,
        occupied_thresh=occupancy.occupied_thresh,
        free_thresh=occupancy.free_thresh,
        mode=occupancy.mode,
        unknown=unknown,
        robot_radius=robot_radius,
    )
    draft = World(
        width=cols * res,
        height=rows * res,
        start=a,
        goal=b,
        circles=np.empty((0, 3)),
        walls=walls,
        kind="map",
        map=meta,
        name=path.stem if out is None else out.stem,
    )
    # Serialised and parsed back: the world returned is exactly the one the file holds.
    text = world_to_yaml(draft)
    world = world_from_dict(parse_yaml(text, source), source, name=draft.name)
    if out is not None:
        save_world(world, out)
    return world
