"""World generators: random clutter, a box canyon, and the paper's laboratory room.

Clutter worlds place non-overlapping circles until their area covers the requested
fraction of the arena (paper 5.2: "15 % of available space is occupied by obstacles"),
keep discs around the start and goal free, and are checked for solvability on an
occupancy grid inflated by the robot's radius. Every random draw comes from
``numpy.random.default_rng(SeedSequence([seed, attempt]))``: same seed ⇒ same world.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np
from numpy.typing import NDArray

from sins.config import MAX_ROBOT_RADIUS, MAX_SEED, ROBOT_RADIUS, check_number
from sins.errors import InputError, param
from sins.sim.world import MAX_ARENA_SIZE, MAX_OBSTACLES, World

FT = 0.3048
"""One foot in metres."""

CLUTTER_TOLERANCE = 0.005
"""Generated clutter is within half a percentage point of the request."""

# Limits (docs/reliability.md, *Limits*): what a generator request may ask for.
MAX_CLUTTER = 0.6
"""Clutter (covered fraction) must be in (0, MAX_CLUTTER)."""
MIN_OBSTACLE_RADIUS = 0.05
"""Smallest obstacle radius a generator draws, metres."""
MAX_GAP = 10.0
"""Largest gap between generated obstacles, metres."""
MAX_GRID_CELLS = 4_000_000
"""Most cells of the occupancy grid of the solvability check (a 200 × 200 m arena at
0.1 m): about 150 MB of working memory."""


def occupancy_grid(
    world: World, inflate: float, resolution: float = 0.1
) -> tuple[NDArray[np.bool_], float]:
    """Boolean grid ``(ny, nx)`` of cells whose centre is within ``inflate`` of anything solid.

    Returns the grid and its cell size. Cell ``(j, i)`` has centre
    ``((i + 0.5) * res, (j + 0.5) * res)``.
    """
    check_number(resolution, "grid resolution", 0.0, None, low_open=True, unit="m")
    cells = np.ceil(world.width / resolution) * np.ceil(world.height / resolution)
    if not cells <= MAX_GRID_CELLS:
        raise InputError(
            f"a {world.width:g} x {world.height:g} m arena at {resolution:g} m needs a grid of "
            f"{cells:.3g} cells, more than the limit of {MAX_GRID_CELLS:,}"
        )
    nx = max(1, int(np.ceil(world.width / resolution)))
    ny = max(1, int(np.ceil(world.height / resolution)))
    xs = (np.arange(nx) + 0.5) * resolution
    ys = (np.arange(ny) + 0.5) * resolution
    gx, gy = np.meshgrid(xs, ys)
    blocked = (gx < inflate) | (gy < inflate)
    blocked |= (gx > world.width - inflate) | (gy > world.height - inflate)
    for x, y, r in world.circles:
        # Only the cells of the disc's bounding box can be inside it.
        reach = r + inflate
        i0, i1 = np.searchsorted(xs, [x - reach, x + reach])
        j0, j1 = np.searchsorted(ys, [y - reach, y + reach])
        dx2 = (xs[i0:i1] - x) ** 2
        dy2 = (ys[j0:j1] - y) ** 2
        blocked[j0:j1, i0:i1] |= dy2[:, None] + dx2[None, :] < reach**2
    for seg in world.segments()[4:]:
        # Only the cells of the segment's bounding box can be near it (a map has thousands).
        x0, y0, x1, y1 = seg
        i0, i1 = np.searchsorted(xs, [min(x0, x1) - inflate, max(x0, x1) + inflate])
        j0, j1 = np.searchsorted(ys, [min(y0, y1) - inflate, max(y0, y1) + inflate])
        near = _segment_distance(gx[j0:j1, i0:i1], gy[j0:j1, i0:i1], seg) < inflate
        blocked[j0:j1, i0:i1] |= near
    return blocked, resolution


def _segment_distance(
    gx: NDArray[np.float64], gy: NDArray[np.float64], seg: NDArray[np.float64]
) -> NDArray[np.float64]:
    x0, y0, x1, y1 = seg
    dx, dy = x1 - x0, y1 - y0
    length2 = dx * dx + dy * dy
    t = np.clip(((gx - x0) * dx + (gy - y0) * dy) / length2, 0.0, 1.0) if length2 else 0.0
    return np.hypot(gx - (x0 + t * dx), gy - (y0 + t * dy))


def is_solvable(world: World, robot_radius: float, resolution: float = 0.1) -> bool:
    """Whether a disc of ``robot_radius`` can get from start to goal (4-connected grid).

    The grid is inflated by the radius plus half a cell, so a "yes" is conservative.
    """
    blocked, res = occupancy_grid(world, robot_radius + 0.5 * resolution, resolution)
    si, sj = (int(v / res) for v in world.start)
    gi, gj = (int(v / res) for v in world.goal)
    ny, nx = blocked.shape
    si, gi = min(si, nx - 1), min(gi, nx - 1)
    sj, gj = min(sj, ny - 1), min(gj, ny - 1)
    return bool(_reachable(~blocked, sj, si, False)[gj, gi])


PASSAGE_CHECK_CELLS = 1_000_000
"""Most cells of the grid of :func:`may_pass` (0.05 m cells up to a 50 × 50 m arena,
coarser beyond): tens of milliseconds, once per run."""


def may_pass(world: World, robot_radius: float, goal_tolerance: float) -> bool:
    """Whether a disc of ``robot_radius`` might get from the start to within
    ``goal_tolerance`` of the goal: ``False`` only when it certainly cannot.

    The optimistic counterpart of :func:`is_solvable` (whose conservative "no" can be
    wrong for a passage that is just wide enough, as in an imported map): a cell is
    blocked only when its centre is nearer than the radius less half the cell's diagonal
    to anything solid, so every position a disc can take lies in a free cell, and the
    cells along any path it can follow are 8-connected."""
    resolution = max(0.05, math.sqrt(world.area / PASSAGE_CHECK_CELLS))
    slack = resolution * math.sqrt(0.5)
    blocked, res = occupancy_grid(world, max(0.0, robot_radius - slack), resolution)
    ny, nx = blocked.shape
    si = min(int(world.start[0] / res), nx - 1)
    sj = min(int(world.start[1] / res), ny - 1)
    if blocked[sj, si]:  # the start cell blocked: the grid cannot tell
        return True
    reached = _reachable(~blocked, sj, si, True)
    reach = goal_tolerance + slack
    (i0, i1), (j0, j1) = (
        (max(0, int((c - reach) / res)), min(n, int((c + reach) / res) + 1))
        for c, n in zip(world.goal, (nx, ny), strict=True)
    )
    xs = (np.arange(i0, i1) + 0.5) * res
    ys = (np.arange(j0, j1) + 0.5) * res
    near_goal = np.hypot(xs[None, :] - world.goal[0], ys[:, None] - world.goal[1]) <= reach
    return bool(np.any(reached[j0:j1, i0:i1][near_goal]))


# Compiled rather than scipy.ndimage.label (the same components): importing scipy.ndimage
# costs a third of a second, and every `sins run` checks its world (check_passable).
@numba.njit(cache=True)
def _reachable(
    free: NDArray[np.bool_], row: int, column: int, corners: bool
) -> NDArray[np.bool_]:  # pragma: no cover - compiled
    """The cells of ``free`` ``(ny, nx)`` connected to cell ``(row, column)`` through free
    cells, each to its 4 side neighbours (and its 4 corner neighbours with ``corners``);
    none when that cell is not free."""
    ny, nx = free.shape
    seen = np.zeros((ny, nx), dtype=np.bool_)
    if not free[row, column]:
        return seen
    todo = np.empty(ny * nx, dtype=np.int64)  # each cell is pushed once, when first seen
    todo[0] = row * nx + column
    seen[row, column] = True
    top = 1
    while top > 0:
        top -= 1
        j, i = divmod(todo[top], nx)
        for dj in range(-1, 2):
            for di in range(-1, 2):
                if (dj == 0 and di == 0) or (dj != 0 and di != 0 and not corners):
                    continue
                jj, ii = j + dj, i + di
                if 0 <= jj < ny and 0 <= ii < nx and free[jj, ii] and not seen[jj, ii]:
                    seen[jj, ii] = True
                    todo[top] = jj * nx + ii
                    top += 1
    return seen


def check_passable(world: World, robot_radius: float, goal_tolerance: float) -> None:
    """Refuse a world the robot cannot cross (:func:`may_pass`): every trial would run
    to its time limit and say nothing of why. A world imported for at least this radius
    was checked when it was imported (by the map's own, finer grid)."""
    meta = world.map
    if meta is not None and robot_radius <= meta.robot_radius:
        return
    if may_pass(world, robot_radius, goal_tolerance):
        return
    imported = "" if meta is None else f" (the map was imported for {meta.robot_radius:g} m)"
    raise InputError(
        f"{world.name}: a robot of radius {robot_radius:g} m cannot pass from the start to "
        f"the goal in this world; the configuration's robot.radius sets the radius{imported}"
    )


def _place_clutter(
    rng: np.random.Generator,
    width: float,
    height: float,
    target_area: float,
    r_min: float,
    r_max: float,
    keep_free: NDArray[np.float64],
    free_radius: float,
    min_gap: float,
    max_tries: int,
    reject: Callable[[float, float, float], bool] | None = None,
) -> NDArray[np.float64]:
    """Random sequential addition of discs at least ``min_gap`` apart until
    ``target_area`` is covered. ``reject(x, y, r)`` may refuse a disc (a trap's walls)."""
    placed: list[tuple[float, float, float]] = []
    centres = np.empty((0, 2))
    radii = np.empty(0)
    covered = 0.0
    tries = 0
    misses = 0
    while covered < target_area - 1e-12 and tries < max_tries and misses < max_tries // 10:
        tries += 1
        misses += 1
        remaining = target_area - covered
        r = float(rng.uniform(r_min, r_max))
        if np.pi * r * r > remaining:
            # The last disc is sized to land on the target (at least r_min).
            r = max(r_min, float(np.sqrt(remaining / np.pi)))
        x = float(rng.uniform(r, width - r))
        y = float(rng.uniform(r, height - r))
        if np.any(np.hypot(keep_free[:, 0] - x, keep_free[:, 1] - y) < free_radius + r):
            continue
        if radii.size and np.any(
            np.hypot(centres[:, 0] - x, centres[:, 1] - y) < radii + r + min_gap
        ):
            continue
        if reject is not None and reject(x, y, r):
            continue
        misses = 0
        placed.append((x, y, r))
        centres = np.vstack([centres, [x, y]])
        radii = np.append(radii, r)
        covered += np.pi * r * r
    return np.asarray(placed, dtype=np.float64).reshape(-1, 3)


def check_clutter_request(
    clutter: float,
    seed: int,
    width: float,
    height: float,
    r_min: float,
    r_max: float,
    min_gap: float,
    robot_radius: float,
) -> None:
    """Refuse, with one line stating the limit, a clutter request outside the limits or
    one that would need more than :data:`MAX_OBSTACLES` obstacles."""
    check_number(clutter, "clutter", 0.0, MAX_CLUTTER, low_open=True, high_open=True)
    check_number(seed, "seed", 0, MAX_SEED, integer=True)
    check_number(width, "width", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(height, "height", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(r_min, "r_min", MIN_OBSTACLE_RADIUS, MAX_ARENA_SIZE, unit="m")
    check_number(r_max, "r_max", MIN_OBSTACLE_RADIUS, MAX_ARENA_SIZE, unit="m")
    check_number(min_gap, "min_gap", 0.0, MAX_GAP, unit="m")
    check_number(robot_radius, "robot_radius", 0.0, MAX_ROBOT_RADIUS, low_open=True, unit="m")
    if r_min > r_max:
        raise InputError(f"radius range must satisfy r_min <= r_max, got [{r_min}, {r_max}]")
    if 2 * r_max >= min(width, height):
        raise InputError(f"r_max {r_max} does not fit in a {width} x {height} arena")
    mean_area = np.pi * (r_min**2 + r_min * r_max + r_max**2) / 3  # E[pi r^2], r ~ U
    needed = clutter * width * height / mean_area
    if needed > MAX_OBSTACLES:
        raise InputError(
            f"clutter {clutter:g} of a {width:g} x {height:g} m arena with radii in "
            f"[{r_min:g}, {r_max:g}] m needs about {needed:,.0f} obstacles, more than the "
            f"limit of {MAX_OBSTACLES:,}; use larger obstacles or a smaller arena"
        )


def generate_clutter(
    clutter: float,
    seed: int,
    *,
    width: float = 30.0,
    height: float = 30.0,
    start: tuple[float, float] = (3.0, 3.0),
    goal: tuple[float, float] = (27.0, 27.0),
    r_min: float = 0.4,
    r_max: float = 1.2,
    free_radius: float = 1.5,
    min_gap: float = 1.0,
    robot_radius: float = ROBOT_RADIUS,
    attempts: int = 50,
) -> World:
    """A random world whose disjoint circles cover ``clutter`` of the arena (±0.5 pp).

    Obstacles are at least ``min_gap`` apart (edge to edge): the default 1 m lets the
    0.68 m robot pass between any two with 16 cm to spare on each side, so pockets are
    formed by arrangements of obstacles, not by slits narrower than the robot.

    Raises ``InputError`` for a request outside the limits (:func:`check_clutter_request`),
    or when no solvable world at that clutter was found in ``attempts`` derived seeds.
    """
    check_clutter_request(clutter, seed, width, height, r_min, r_max, min_gap, robot_radius)
    target_area = clutter * width * height
    keep_free = np.array([start, goal], dtype=np.float64)
    reached = 0.0
    blocked = 0
    gap = min_gap
    for attempt in range(attempts):
        while True:
            rng = np.random.default_rng(np.random.SeedSequence([seed, attempt]))
            circles = _place_clutter(
                rng, width, height, target_area, r_min, r_max, keep_free, free_radius, gap, 20_000
            )
            covered = float(np.pi * np.sum(circles[:, 2] ** 2)) / (width * height)
            reached = max(reached, covered)
            if covered >= clutter - CLUTTER_TOLERANCE or gap == 0.0:
                break
            # Jammed below the target: dense clutter cannot keep the full gap. Narrow it
            # (the world's metadata records the gap used) and place again.
            # In 10 % steps while the robot (0.68 m) still fits through, then in halves.
            gap = round(gap * 0.9, 4) if gap > 0.7 else (gap / 2 if gap > 0.1 else 0.0)
        if abs(covered - clutter) > CLUTTER_TOLERANCE:
            continue
        world = World(
            width=width,
            height=height,
            start=keep_free[0].copy(),
            goal=keep_free[1].copy(),
            circles=circles,
            kind="clutter",
            clutter=clutter,
            seed=seed,
            generator={
                "attempt": attempt,
                "r_min": r_min,
                "r_max": r_max,
                "free_radius": free_radius,
                "min_gap": gap,
                "robot_radius": robot_radius,
            },
        )
        if is_solvable(world, robot_radius):
            return world
        blocked += 1
    why = (
        f"{blocked} reached it but left no path for a robot of radius {robot_radius} m"
        if blocked
        else f"the best covered only {reached:.3f}"
    )
    raise InputError(
        f"clutter {clutter:.3f} is unreachable: no solvable world in {attempts} attempts "
        f"({why}); lower {param('clutter')} or the radius range"
    )


def generate_box_canyon(
    *,
    width: float = 30.0,
    height: float = 30.0,
    canyon_width: float = 8.0,
    canyon_depth: float = 6.0,
) -> World:
    """A U-shaped trap between start and goal, open towards the start.

    A robot heading straight for the goal drives into the U and sits at its back wall,
    where goal attraction and obstacle repulsion cancel: the local minimum reactive
    navigators are known for.
    """
    check_number(width, "width", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(height, "height", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    if width < canyon_width + 4.0 or height < canyon_depth + 12.0:
        raise InputError(
            f"a {canyon_width:g} x {canyon_depth:g} m box canyon needs an arena of at least "
            f"{canyon_width + 4:g} x {canyon_depth + 12:g} m, got {width:g} x {height:g}"
        )
    cx = width / 2
    bottom = height * 0.4
    top = bottom + canyon_depth
    half = canyon_width / 2
    wall = np.array(
        [[cx - half, bottom], [cx - half, top], [cx + half, top], [cx + half, bottom]],
        dtype=np.float64,
    )
    return World(
        width=width,
        height=height,
        start=np.array([cx, 3.0]),
        goal=np.array([cx, height - 3.0]),
        circles=np.empty((0, 3)),
        walls=(wall,),
        kind="box-canyon",
        generator={"canyon_width": canyon_width, "canyon_depth": canyon_depth},
    )


def generate_lab() -> World:
    """The paper's real-robot room (5.8, Fig. 8): 25 × 14 ft of free space, two 55-gallon
    drums of 2 ft diameter and one 2.5 ft Denning robot as obstacles.

    The paper gives no coordinates; these are read off the Fig. 8 schematic (robot at the
    bottom, goal near the top, the three obstacles between them).
    """
    width, height = 14 * FT, 25 * FT
    circles = np.array(
        [
            [0.35 * width, 0.38 * height, 1.0 * FT],
            [0.70 * width, 0.55 * height, 1.0 * FT],
            [0.40 * width, 0.72 * height, 1.25 * FT],
        ]
    )
    return World(
        width=width,
        height=height,
        start=np.array([0.5 * width, 0.08 * height]),
        goal=np.array([0.5 * width, 0.92 * height]),
        circles=circles,
        kind="lab",
        generator={"source": "Ram & Santamaria 1997, section 5.8, Fig. 8"},
    )
