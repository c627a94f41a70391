"""A BARN world (a Gazebo ``.world`` of the BARN Challenge) as a sins world.

BARN (Perille, Truong, Xiao & Stone, SSRR 2020) is 300 worlds, each a 30 × 30 grid of
potential unit cylinders (radius 0.075 m, 0.15 m apart) placed by cellular automata,
with containment walls of the same cylinders: the grid's first and last rows run along
both sides of the corridor and a back wall closes it behind the start, so the robot
leaves only forwards, through the grid. In the challenge's (Gazebo) frame the corridor
is ``x ∈ [−4.5, 0]``, ``y ∈ [0, 9.6]``, the grid starts at ``y = 5.1``, and the Jackal
drives from :data:`BARN_START` to :data:`BARN_GOAL`, 10 m ahead and 3.4 m past the grid,
in open ground.

1. The cylinders are read as :func:`sins.maps.gazebo.read_gazebo_world` reads them; each
   becomes a circular obstacle, the containment walls included (they are the only walls
   BARN has).
2. The arena is the smallest rectangle holding every cylinder, the start and the goal,
   grown by :data:`BARN_MARGIN` on every side: Gazebo's ground is open, so the arena's
   wall stands where it changes nothing the protocol measures (it only stops a robot that
   has left the corridor from wandering off). World coordinates are Gazebo coordinates
   less the rectangle's bottom-left corner (``meta.generator.offset``).
3. Start and goal (Gazebo frame; the protocol's by default) must leave the robot room,
   and be joined by a path it fits along (:func:`sins.sim.generate.is_solvable` on a grid
   of :data:`PATH_CHECK_STEP`: a "yes" is conservative, by half a grid cell).
4. ``meta.generator`` records the source, the offset, the robot radius checked, the
   protocol's goal tolerance and time limit, and its optimal time
   (:mod:`sins.maps.barn_metric`) — ``null`` unless the world is on BARN's grid with the
   protocol's start and goal, and the Jackal has a path across it.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.config import MAX_ROBOT_RADIUS, ROBOT_RADIUS, check_number, parse_yaml
from sins.errors import InputError, param
from sins.maps.barn_metric import BARN_OPTIMAL_SPEED, barn_grid, barn_path_length
from sins.maps.gazebo import MAX_GAZEBO_COORD, GazeboCylinders, read_gazebo_world
from sins.maps.importer import relative_source
from sins.sim.generate import MAX_GRID_CELLS, is_solvable
from sins.sim.world import MAX_ARENA_SIZE, World, save_world, world_from_dict, world_to_yaml

BARN_START = (-2.0, 3.0)
"""The challenge's start, Gazebo frame (m); the Jackal faces +y (``INIT_POSITION``)."""
BARN_GOAL = (-2.0, 13.0)
"""The challenge's goal, Gazebo frame (m): 10 m ahead of the start (``GOAL_POSITION``)."""
BARN_GOAL_TOLERANCE = 1.0
"""A run succeeds within this distance of the goal, m."""
BARN_TIME_LIMIT = 100.0
"""A run succeeds only within this time, s (and without a collision)."""
BARN_MARGIN = 2.0
"""Open ground kept around the cylinders, the start and the goal, m."""
PATH_CHECK_STEP = 0.02
"""Cell of the import's path check, m (coarser only if the arena needs more than
:data:`~sins.sim.generate.MAX_GRID_CELLS` cells)."""
_ARENA_ROUNDING = 0.05


def _point(label: str, xy: tuple[float, float]) -> NDArray[np.float64]:
    try:
        x, y = xy
    except (TypeError, ValueError):
        raise InputError(f"{param(label)} must be (x, y) in metres, got {xy!r}") from None
    bound = MAX_GAZEBO_COORD
    for axis, v in (("x", x), ("y", y)):
        check_number(v, f"{param(label)} {axis}", -bound, bound, unit="m")
    return np.array([x, y], dtype=np.float64)


def _arena(
    cylinders: GazeboCylinders, points: list[NDArray[np.float64]]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(lo, size)``: the bottom-left corner (Gazebo frame) and size of the arena, in
    multiples of 5 cm."""
    d = cylinders.discs
    lo = np.minimum(np.min(d[:, :2] - d[:, 2:], axis=0), np.min(points, axis=0)) - BARN_MARGIN
    hi = np.maximum(np.max(d[:, :2] + d[:, 2:], axis=0), np.max(points, axis=0)) + BARN_MARGIN
    lo = np.round(np.floor(lo / _ARENA_ROUNDING + 1e-9) * _ARENA_ROUNDING, 4)
    hi = np.round(np.ceil(hi / _ARENA_ROUNDING - 1e-9) * _ARENA_ROUNDING, 4)
    size = hi - lo
    if size.max() > MAX_ARENA_SIZE:
        raise InputError(
            f"{cylinders.source}: the cylinders, start and goal span {size[0]:g} x "
            f"{size[1]:g} m with the margin, more than the arena limit of "
            f"{MAX_ARENA_SIZE:g} m a side"
        )
    return lo, size


def _check_room(
    label: str, point: NDArray[np.float64], cylinders: GazeboCylinders, robot_radius: float
) -> None:
    """Refuse a start or goal (Gazebo frame) nearer a cylinder than ``robot_radius``."""
    d = cylinders.discs
    gaps = np.hypot(d[:, 0] - point[0], d[:, 1] - point[1]) - d[:, 2]
    k = int(np.argmin(gaps))
    if gaps[k] >= robot_radius:
        return
    where = f"{param(label)} ({point[0]:g}, {point[1]:g})"
    if gaps[k] < 0:
        raise InputError(
            f"{cylinders.source}: {where} is inside the cylinder of model "
            f"{cylinders.models[k]!r}"
        )
    raise InputError(
        f"{cylinders.source}: the robot (radius {robot_radius:g} m) does not fit at the "
        f"{where}: a cylinder is {gaps[k]:.3f} m away"
    )


def _optimal_time(
    cylinders: GazeboCylinders, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> float | None:
    """The protocol's optimal time (s), when it applies (module docstring, 4)."""
    protocol = np.allclose(start, BARN_START) and np.allclose(goal, BARN_GOAL)
    grid = barn_grid(cylinders.discs) if protocol else None
    if grid is None:
        return None
    length = barn_path_length(grid, BARN_START, BARN_GOAL)
    return round(length / BARN_OPTIMAL_SPEED, 4) if math.isfinite(length) else None


def _check_path(world: World, robot_radius: float, source: Path) -> None:
    step = max(PATH_CHECK_STEP, math.sqrt(world.area / MAX_GRID_CELLS) * 1.001)
    if not is_solvable(world, robot_radius, step):
        raise InputError(
            f"{source}: no path from the start to the goal for a robot of radius "
            f"{robot_radius:g} m (checked on a {step:.3g} m grid, {step / 2:.3g} m to spare)"
        )


def import_barn(
    world_file: str | os.PathLike[str],
    start: tuple[float, float] | None = None,
    goal: tuple[float, float] | None = None,
    *,
    robot_radius: float = ROBOT_RADIUS,
    output: str | os.PathLike[str] | None = None,
) -> World:
    """The world of a BARN Gazebo world file (see the module docstring), written to
    ``output`` (atomically) if given.

    Args:
        world_file: the ``.world`` file (SDF).
        start, goal: ``(x, y)`` in the Gazebo frame (m); default :data:`BARN_START`,
            :data:`BARN_GOAL`, the challenge's.
        robot_radius: the robot the start, goal and path are checked for (m).
        output: a world file to write; ``meta.generator.source`` is then relative to its
            folder.

    Returns:
        The validated world (``kind: barn``), as loading the written file gives it: one
        circular obstacle per cylinder, world = Gazebo − ``meta.generator.offset``.

    Raises:
        InputError: a bad file (:func:`sins.maps.gazebo.read_gazebo_world`), a world
            without cylinders or beyond the world limits, a start or goal without room
            for the robot, or no path between them; nothing is written.
    """
    check_number(
        robot_radius, param("robot_radius"), 0.0, MAX_ROBOT_RADIUS, low_open=True, unit="m"
    )
    a = _point("start", BARN_START if start is None else start)
    b = _point("goal", BARN_GOAL if goal is None else goal)
    path = Path(world_file)
    cylinders = read_gazebo_world(path)
    if cylinders.discs.shape[0] == 0:
        raise InputError(f"{path}: no static cylinders in this Gazebo world (nothing to import)")
    lo, size = _arena(cylinders, [a, b])
    for label, point in (("start", a), ("goal", b)):
        _check_room(label, point, cylinders, robot_radius)
    out = None if output is None else Path(output)
    meta: dict[str, Any] = {
        "source": relative_source(path, out),
        "offset": [float(v) for v in lo],
        "cylinders": int(cylinders.discs.shape[0]),
        "robot_radius": float(robot_radius),
        "goal_tolerance": BARN_GOAL_TOLERANCE,
        "time_limit": BARN_TIME_LIMIT,
        "optimal_time": _optimal_time(cylinders, a, b),
    }
    draft = World(
        width=float(size[0]),
        height=float(size[1]),
        start=a - lo,
        goal=b - lo,
        circles=cylinders.discs - np.array([lo[0], lo[1], 0.0]),
        kind="barn",
        generator=meta,
        name=path.stem if out is None else out.stem,
    )
    # Serialised and parsed back: the world checked and returned is the one the file holds.
    world = world_from_dict(parse_yaml(world_to_yaml(draft), str(path)), str(path), draft.name)
    _check_path(world, robot_radius, path)
    if out is not None:
        save_world(world, out)
    return world
