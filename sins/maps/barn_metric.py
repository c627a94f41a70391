"""The BARN Challenge's metric: the optimal time OT of a world and the score of one run.

The challenge (``Daffan/the-barn-challenge``, ``run.py``) scores a run
``success × OT / clip(AT, 2·OT, 8·OT)`` (:func:`barn_score`), AT the actual time and OT
the length of the world's A* path over 2 m/s. That path is not in the ``.world`` file:
BARN's generator (``dperille/jackal-map-creation``, ``gen_world_ca.py``) saved it beside
it (``path_N.npy``), and the challenge adds the straight legs from the start to its first
point and from its last to the goal. Here it is recomputed from the cylinders
(:func:`barn_optimal_time`), as the generator built it where that is well defined:

* **the grid** (:func:`barn_grid`): the generator's 30 × 30 occupancy ``map[r][c]``,
  cell ``(r, c)`` a cylinder at Gazebo ``x = −4.425 + 0.15 r``, ``y = 5.175 + 0.15 c``
  (its ``WorldWriter``), so ``r`` runs across the corridor and ``c`` along it, towards the
  goal. (The generator leaves out a cylinder whose 8 neighbours are all filled; such a
  cell is unreachable either way.)
* **the C-space** (:func:`barn_cspace`): a cell is free for the Jackal's centre when no
  occupied cell is within 2 cells in either axis (the generator's ``jackal_radius = 2``,
  a 5 × 5 footprint; cells beyond the grid count as free, as there).
* **the path** (:func:`grid_path_length`): the shortest 8-connected path through free
  cells (steps of 1 and √2 cells; a diagonal step between two blocked side cells is not
  allowed, as in the generator), entering at any free cell of the first column ``c = 0``
  and leaving from any of the last, with the straight legs start → entry and exit → goal
  added. Where the generator differs, this takes the shortest: it drew the entry and
  exit rows at random, limited turns to 45° a step and ranked cells near obstacles worse
  (a penalty outside the path length), so its path is never shorter than this one and
  this OT is a lower bound of the challenge's (a run scores a little less here, never
  more). The challenge also places the path's cells 0.15 m and 0.10 m short of the
  cylinders' lattice (its ``path_coord_to_gazebo_coord``); here they are at the lattice,
  which changes only the two straight legs, by centimetres.

``OT = length / BARN_OPTIMAL_SPEED`` (2 m/s).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from sins.config import check_number
from sins.errors import InputError, param

BARN_CELL = 0.15
"""Side of a BARN grid cell, m: a unit cylinder's diameter."""
BARN_CYLINDER_RADIUS = 0.075
"""Radius of BARN's unit cylinders, m."""
BARN_GRID_SHAPE = (30, 30)
"""``(rows r, columns c)`` of BARN's occupancy grid."""
BARN_GRID_ORIGIN = (-4.425, 5.175)
"""Gazebo ``(x, y)`` of cell ``(0, 0)``'s cylinder, m."""
BARN_ROBOT_CELLS = 2
"""Cells the Jackal takes beyond its centre cell, each way (the generator's C-space)."""
BARN_OPTIMAL_SPEED = 2.0
"""m/s: the speed that turns the path's length into the optimal time."""

LATTICE_TOLERANCE = 1e-4
"""How far (m) a cylinder may be from its lattice point and still be on BARN's grid."""


def barn_grid(discs: NDArray[np.float64]) -> NDArray[np.bool_] | None:
    """BARN's occupancy grid of a world's cylinders, or ``None`` if they are not laid out
    as BARN's generator lays them out.

    Args:
        discs: ``(N, 3)`` ``x, y, r`` in the Gazebo frame (m).

    Returns:
        ``(30, 30)`` bool, ``grid[r, c]`` the cell at ``BARN_GRID_ORIGIN + 0.15·(r, c)``;
        ``None`` unless every cylinder has BARN's radius and every one at or beyond the
        grid's first column sits on a lattice point inside the grid (those before it are
        the containment walls around the start, kept out of the grid).
    """
    discs = np.asarray(discs, dtype=np.float64).reshape(-1, 3)
    if discs.size == 0 or np.any(np.abs(discs[:, 2] - BARN_CYLINDER_RADIUS) > LATTICE_TOLERANCE):
        return None
    x0, y0 = BARN_GRID_ORIGIN
    r = (discs[:, 0] - x0) / BARN_CELL
    c = (discs[:, 1] - y0) / BARN_CELL
    inside = c > -0.5
    ri, ci = np.rint(r[inside]), np.rint(c[inside])
    rows, cols = BARN_GRID_SHAPE
    on_lattice = (np.abs(r[inside] - ri) * BARN_CELL <= LATTICE_TOLERANCE) & (
        np.abs(c[inside] - ci) * BARN_CELL <= LATTICE_TOLERANCE
    )
    in_grid = (ri >= 0) & (ri < rows) & (ci >= 0) & (ci < cols)
    if not np.all(on_lattice & in_grid):
        return None
    grid = np.zeros(BARN_GRID_SHAPE, dtype=np.bool_)
    grid[ri.astype(np.intp), ci.astype(np.intp)] = True
    return grid


def barn_cspace(grid: NDArray[np.bool_], robot_cells: int = BARN_ROBOT_CELLS) -> NDArray[np.bool_]:
    """The cells of ``grid`` ``(R, C)`` free for the robot's centre: no occupied cell
    within ``robot_cells`` in either axis (a ``(2k + 1)²`` square footprint)."""
    size = 2 * robot_cells + 1
    near = ndimage.maximum_filter(grid.astype(np.uint8), size=size, mode="constant", cval=0)
    return np.asarray(near == 0)


_STEPS = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0))


def grid_path_length(
    free: NDArray[np.bool_],
    entry: NDArray[np.float64],
    exit_: NDArray[np.float64],
    cell: float,
) -> float:
    """The shortest path's length (m) through the ``free`` cells ``(R, C)``: it costs
    ``entry[r]`` to enter at cell ``(r, 0)``, ``cell`` or ``cell·√2`` per step to one of a
    cell's 8 neighbours (not diagonally between two blocked side cells), and ``exit_[r]``
    to leave from ``(r, C − 1)``; ``inf`` when no free path joins the two columns.

    Dijkstra's algorithm (A* with a zero heuristic: the same path), exact up to floating
    point sums."""
    rows, cols = free.shape
    dist = np.full((rows, cols), math.inf)
    heap: list[tuple[float, int, int]] = []
    for r in range(rows):
        if free[r, 0] and math.isfinite(entry[r]):
            dist[r, 0] = float(entry[r])
            heap.append((float(entry[r]), r, 0))
    heapq.heapify(heap)
    best = math.inf
    diagonal = cell * math.sqrt(2.0)
    while heap:
        d, r, c = heapq.heappop(heap)
        if d > dist[r, c] or d >= best:
            continue
        if c == cols - 1:
            best = min(best, d + float(exit_[r]))
        for dr, dc in _STEPS:
            rr, cc = r + dr, c + dc
            if not (0 <= rr < rows and 0 <= cc < cols and free[rr, cc]):
                continue
            if dr and dc and not free[r + dr, c] and not free[r, c + dc]:
                continue
            nd = d + (diagonal if dr and dc else cell)
            if nd < dist[rr, cc]:
                dist[rr, cc] = nd
                heapq.heappush(heap, (nd, rr, cc))
    return float(best)


def barn_path_length(
    grid: NDArray[np.bool_], start: tuple[float, float], goal: tuple[float, float]
) -> float:
    """The length (m) of the path of the module docstring: start → the grid's first column,
    through the C-space of ``grid`` (:func:`barn_cspace`), its last column → goal; start and
    goal in the Gazebo frame, the start before the grid's first column and the goal beyond
    its last. ``inf`` when the C-space has no path across."""
    (sx, sy), (gx, gy) = start, goal
    x0, y0 = BARN_GRID_ORIGIN
    rows, cols = grid.shape
    first, last = y0, y0 + (cols - 1) * BARN_CELL
    if not (sy < first and gy > last):
        raise InputError(
            f"the BARN path runs from a {param('start')} before the grid (y < {first:g} m) to "
            f"a {param('goal')} beyond it (y > {last:g} m); got y = {sy:g} and {gy:g} m"
        )
    xs = x0 + BARN_CELL * np.arange(rows)
    entry = np.hypot(xs - sx, first - sy)
    exit_ = np.hypot(xs - gx, gy - last)
    return grid_path_length(barn_cspace(grid), entry, exit_, BARN_CELL)


def barn_optimal_time(
    grid: NDArray[np.bool_], start: tuple[float, float], goal: tuple[float, float]
) -> float:
    """The challenge's optimal time OT (s): :func:`barn_path_length` over
    :data:`BARN_OPTIMAL_SPEED`. ``InputError`` when the grid has no path across (a BARN
    world always has one: its generator kept only worlds with a path)."""
    length = barn_path_length(grid, start, goal)
    if not math.isfinite(length):
        raise InputError(
            "no path across the BARN grid for the Jackal (its C-space, 2 cells each way)"
        )
    return length / BARN_OPTIMAL_SPEED


def barn_score(success: bool, actual_time: float, optimal_time: float) -> float:
    """The challenge's score of one run: ``success × OT / clip(AT, 2·OT, 8·OT)``.

    In [0, 0.5]: 0.5 for a success within twice the optimal time, falling as ``OT / AT``
    to 0.125 at eight times it, and 0.125 beyond; 0 for a failure (a collision, or the
    goal not reached within the time limit), whatever ``actual_time``.

    Args:
        success: the run reached the goal (within 1 m) in time without a collision.
        actual_time: AT, the run's time (s), finite, at least 0.
        optimal_time: OT (s), finite, above 0 (:func:`barn_optimal_time`).
    """
    check_number(optimal_time, param("optimal_time"), 0.0, None, low_open=True, unit="s")
    check_number(actual_time, param("actual_time"), 0.0, None, unit="s")
    if not success:
        return 0.0
    clipped = min(max(float(actual_time), 2.0 * optimal_time), 8.0 * optimal_time)
    return float(optimal_time / clipped)
