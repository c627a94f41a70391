"""Mixed worlds: a sparse start, a dense band, an open field and a canyon before the goal.

The situation the paper's introduction describes, where no fixed gains suit the whole way
("in a free space … focus on moving towards the goal … in a cluttered space, slow down").
From the bottom of the arena to its top, across the start–goal line:

* **sparse** — clutter covering ``sparse_clutter`` (5 %) of the strip from the bottom edge
  to :data:`SPARSE_RUN` beyond the start;
* **band** — a strip ``band_depth`` (6 m) deep across the whole width, clutter covering
  ``band_clutter`` (25 %) of it: every way to the goal crosses it;
* **field** — nothing, from the band to :data:`~sins.sim.traps.CLEARANCE` before the
  canyon (at least :data:`MIN_FIELD`);
* **canyon** — a rectangular U ``canyon_width`` × ``canyon_depth`` (8 × 6 m, the box
  canyon's) whose axis lies along the start–goal line, its back wall :data:`GOAL_GAP`
  before the goal and its opening towards the start, its centre up to a fifth of its width
  beside the line: a robot heading straight for the goal drives into it.

The arena is :data:`WIDTH` × :data:`HEIGHT` (30 × 40 m); start and goal are 3 m from the
bottom and top edges at random points of the middle 40 % of the width, as in trap worlds,
so the line is 34 m long (the clutter worlds' diagonal is 33.9 m) and leans up to ±19°.
Discs are wholly inside their strip and at least ``min_gap`` (1 m) apart everywhere, across
the strips' edges too. With that gap, discs of the clutter worlds' radii (0.4–1.2 m) jam
near 20 % cover; the default radii here, 0.8–1.6 m, reach the band's 25 %.

Every random draw comes from ``numpy.random.default_rng(SeedSequence([seed, attempt]))``:
same seed ⇒ same world. A world is returned only when both strips hold their clutter
(±0.5 pp) and a disc of the robot's radius can reach the goal
(:func:`~sins.sim.generate.is_solvable`); the strips' bounds, the canyon and the attempt
are written into ``meta.generator``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.config import MAX_ROBOT_RADIUS, ROBOT_RADIUS, check_number
from sins.errors import InputError, param
from sins.sim.generate import (
    CLUTTER_TOLERANCE,
    MAX_CLUTTER,
    _place_clutter,
    check_clutter_request,
    is_solvable,
)
from sins.sim.traps import (
    CLEARANCE,
    MAX_OFFSET,
    Trap,
    _end,
    _placement_ok,
    trap_polyline,
)
from sins.sim.world import MAX_ARENA_SIZE, World

WIDTH = 30.0
"""Default arena width, metres."""
HEIGHT = 40.0
"""Default arena height, metres: room for a 34 m line with a field of 10 m or more."""
R_MIN = 0.8
"""Default smallest obstacle radius, metres."""
R_MAX = 1.6
"""Default largest obstacle radius, metres."""
SPARSE_CLUTTER = 0.05
"""Default cover of the sparse strip."""
BAND_CLUTTER = 0.25
"""Default cover of the dense band."""
BAND_DEPTH = 6.0
"""Default depth of the dense band, metres."""
CANYON_WIDTH = 8.0
"""Default width of the canyon, metres (the box canyon's)."""
CANYON_DEPTH = 6.0
"""Default depth of the canyon, metres (the box canyon's)."""

SPARSE_RUN = 6.0
"""How far the sparse strip reaches beyond the start (where the band begins), metres."""
GOAL_GAP = 3.0
"""Distance from the canyon's back wall to the goal, along the line, metres."""
MIN_FIELD = 5.0
"""Least depth of the open field, metres."""
_LEAN = 0.4
"""Start and goal are at most this fraction of the width apart across the arena."""


def _lowest_canyon_point(
    width: float, height: float, canyon_width: float, canyon_depth: float
) -> float:
    """The lowest ``y`` (m) the canyon's wall can reach, over every lean of the line and
    offset of the canyon the generator draws."""
    end = _end(height)
    along = height - 2 * end
    lean = math.atan2(_LEAN * width, along)
    back = GOAL_GAP + canyon_depth
    side = (0.5 + MAX_OFFSET) * canyon_width
    return height - end - back * math.cos(lean) - side * math.sin(lean)


def check_mixed_request(
    seed: int,
    sparse_clutter: float,
    band_clutter: float,
    band_depth: float,
    canyon_width: float,
    canyon_depth: float,
    width: float,
    height: float,
    r_min: float,
    r_max: float,
    min_gap: float,
    robot_radius: float,
) -> None:
    """Refuse, with one line, a mixed-world request outside the limits or whose strips and
    canyon do not fit in the arena. (That a path exists is checked on each world.)"""
    # The arena and the robot first: the checks below compute with them.
    check_number(width, "width", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(height, "height", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(robot_radius, "robot_radius", 0.0, MAX_ROBOT_RADIUS, low_open=True, unit="m")
    check_number(sparse_clutter, "sparse clutter", 0.0, MAX_CLUTTER, high_open=True)
    check_number(band_clutter, "band clutter", 0.0, MAX_CLUTTER, low_open=True, high_open=True)
    check_number(band_depth, "band depth", 0.0, MAX_ARENA_SIZE, low_open=True, unit="m")
    check_number(canyon_width, "canyon width", 2 * robot_radius + 0.3, MAX_ARENA_SIZE, unit="m")
    check_number(canyon_depth, "canyon depth", 0.5, MAX_ARENA_SIZE, unit="m")
    band_area = band_clutter * width * band_depth
    sparse_area = sparse_clutter * width * (_end(height) + SPARSE_RUN)
    # Bounds the seed, radii and gap, and the obstacles of both strips together.
    check_clutter_request(
        (band_area + sparse_area) / (width * height),
        seed,
        width,
        height,
        r_min,
        r_max,
        min_gap,
        robot_radius,
    )
    if 2 * r_max >= band_depth:
        raise InputError(
            f"a {band_depth:g} m band does not hold obstacles of radius up to {r_max:g} m; "
            f"raise {param('band_depth')} above {2 * r_max:g} m or lower {param('r_max')}"
        )
    room = width - 2 * CLEARANCE
    if canyon_width > room:
        raise InputError(
            f"a {canyon_width:g} m wide canyon does not fit across a {width:g} m arena with a "
            f"way around it (at most {room:g} m); lower {param('canyon_width')}"
        )
    band_top = _end(height) + SPARSE_RUN + band_depth
    field = _lowest_canyon_point(width, height, canyon_width, canyon_depth) - CLEARANCE - band_top
    if field < MIN_FIELD:
        raise InputError(
            f"a {band_depth:g} m band and a canyon {canyon_width:g} m wide and "
            f"{canyon_depth:g} m deep leave a field of {max(field, 0.0):.3g} m in a "
            f"{height:g} m tall arena (at least {MIN_FIELD:g} m); lower {param('band_depth')} "
            f"or {param('canyon_depth')}, or raise {param('height')}"
        )


def _draw_canyon(
    rng: np.random.Generator,
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    canyon_width: float,
    canyon_depth: float,
) -> tuple[Trap, NDArray[np.float64]]:
    """The canyon (a trap of kind ``canyon``) and its wall ``(4, 2)``: axis along the line,
    back wall :data:`GOAL_GAP` before the goal, centre beside the line by up to
    :data:`~sins.sim.traps.MAX_OFFSET` of its width."""
    span = goal - start
    u = span / float(np.hypot(*span))
    n = np.array([-u[1], u[0]])
    offset = float(rng.uniform(-MAX_OFFSET, MAX_OFFSET)) * canyon_width
    centre = goal - (GOAL_GAP + canyon_depth / 2) * u + offset * n
    trap = Trap("canyon", canyon_width, canyon_depth, 0.0, (float(centre[0]), float(centre[1])))
    return trap, trap_polyline(trap, u)


def _clear_of(
    discs: NDArray[np.float64], min_gap: float
) -> Callable[[float, float, float], bool]:
    """The placement's veto: a disc nearer than ``min_gap`` to any of ``discs`` ``(M, 3)``."""

    def reject(x: float, y: float, r: float) -> bool:
        gaps = np.hypot(discs[:, 0] - x, discs[:, 1] - y) - discs[:, 2] - r
        return bool(np.any(gaps < min_gap))

    return reject


def _cover(circles: NDArray[np.float64], area: float) -> float:
    return float(np.pi * np.sum(circles[:, 2] ** 2)) / area


def _strips(
    rng: np.random.Generator,
    start: NDArray[np.float64],
    width: float,
    band: tuple[float, float],
    band_clutter: float,
    sparse_clutter: float,
    radii: tuple[float, float],
    free_radius: float,
    min_gap: float,
) -> tuple[NDArray[np.float64], float, float]:
    """Clutter of the band (``band`` = its lower and upper ``y``, m) and of the sparse strip
    below it, each disc wholly inside its strip: the discs ``(M, 3)`` and the two strips'
    covers (band, sparse)."""
    low, high = band
    depth = high - low
    # Each strip is placed in its own frame: the band's starts at y = low, the sparse
    # strip's at the arena's bottom edge.
    in_band = _place_clutter(
        rng, width, depth, band_clutter * width * depth, *radii, np.empty((0, 2)),
        free_radius, min_gap, 20_000,
    )
    in_band[:, 1] += low
    band_cover = _cover(in_band, width * depth)
    sparse = np.empty((0, 3))
    if sparse_clutter > 0:
        sparse = _place_clutter(
            rng, width, low, sparse_clutter * width * low, *radii, start[None],
            free_radius, min_gap, 20_000, _clear_of(in_band, min_gap),
        )
    sparse_cover = _cover(sparse, width * low)
    return np.vstack([sparse, in_band]), band_cover, sparse_cover


def generate_mixed(
    seed: int,
    *,
    sparse_clutter: float = SPARSE_CLUTTER,
    band_clutter: float = BAND_CLUTTER,
    band_depth: float = BAND_DEPTH,
    canyon_width: float = CANYON_WIDTH,
    canyon_depth: float = CANYON_DEPTH,
    width: float = WIDTH,
    height: float = HEIGHT,
    r_min: float = R_MIN,
    r_max: float = R_MAX,
    free_radius: float = 1.5,
    min_gap: float = 1.0,
    robot_radius: float = ROBOT_RADIUS,
    attempts: int = 50,
) -> World:
    """A solvable mixed world: sparse clutter at the start, a dense band across the arena,
    an open field and a canyon before the goal (the module's docstring has the layout).

    ``sparse_clutter`` (in [0, 0.6); 0 for none) and ``band_clutter`` (in (0, 0.6)) are
    the covered fractions of the two strips (±0.5 pp); ``band_depth``, ``canyon_width``
    and ``canyon_depth`` are in metres. Discs are drawn with radii in
    ``[r_min, r_max]`` and kept ``min_gap`` apart (never narrowed: a band that cannot hold
    its clutter at that gap is refused, not made of slits).

    Raises ``InputError`` for a request outside the limits or that does not fit
    (:func:`check_mixed_request`), or when none of ``attempts`` derived seeds gave strips
    at their clutter, a canyon that fits, and a path to the goal.
    """
    check_mixed_request(
        seed, sparse_clutter, band_clutter, band_depth, canyon_width, canyon_depth,
        width, height, r_min, r_max, min_gap, robot_radius,
    )
    check_number(attempts, "attempts", 1, 10_000, integer=True)
    end = _end(height)
    band = (end + SPARSE_RUN, end + SPARSE_RUN + band_depth)
    nearest = {"band": math.inf, "sparse": math.inf}
    misfits = unsolvable = 0
    jammed = {"band": 0, "sparse": 0}
    for attempt in range(attempts):
        rng = np.random.default_rng(np.random.SeedSequence([seed, attempt]))
        start = np.array([float(rng.uniform(0.5 - _LEAN / 2, 0.5 + _LEAN / 2)) * width, end])
        goal = np.array(
            [float(rng.uniform(0.5 - _LEAN / 2, 0.5 + _LEAN / 2)) * width, height - end]
        )
        trap, wall = _draw_canyon(rng, start, goal, canyon_width, canyon_depth)
        if not _placement_ok([trap], [wall], start, goal, width, height):
            misfits += 1
            continue
        circles, band_cover, sparse_cover = _strips(
            rng, start, width, band, band_clutter, sparse_clutter, (r_min, r_max),
            free_radius, min_gap,
        )
        for strip, got, want in (("band", band_cover, band_clutter),
                                 ("sparse", sparse_cover, sparse_clutter)):
            if abs(got - want) < abs(nearest[strip] - want):
                nearest[strip] = got
        if abs(band_cover - band_clutter) > CLUTTER_TOLERANCE:
            jammed["band"] += 1
            continue
        if abs(sparse_cover - sparse_clutter) > CLUTTER_TOLERANCE:
            jammed["sparse"] += 1
            continue
        field_top = float(wall[:, 1].min()) - CLEARANCE
        world = World(
            width=width,
            height=height,
            start=start,
            goal=goal,
            circles=circles,
            walls=(wall,),
            kind="mixed",
            seed=seed,
            generator=_meta(
                attempt, band, field_top, height, trap, sparse_clutter, band_clutter,
                r_min, r_max, free_radius, min_gap, robot_radius,
            ),
        )
        if is_solvable(world, robot_radius):
            return world
        unsolvable += 1
    wanted = {"band": band_clutter, "sparse": sparse_clutter}
    raise InputError(_failure(attempts, misfits, unsolvable, jammed, nearest, wanted, min_gap,
                              robot_radius))


def _meta(
    attempt: int,
    band: tuple[float, float],
    field_top: float,
    height: float,
    trap: Trap,
    sparse_clutter: float,
    band_clutter: float,
    r_min: float,
    r_max: float,
    free_radius: float,
    min_gap: float,
    robot_radius: float,
) -> dict[str, Any]:
    """A mixed world's ``meta.generator``: the strips as ``[low, high]`` in ``y`` (m)."""

    def r(v: float) -> float:
        return round(float(v), 4)

    return {
        "attempt": attempt,
        "sparse_clutter": r(sparse_clutter),
        "band_clutter": r(band_clutter),
        "regions": {
            "sparse": [0.0, r(band[0])],
            "band": [r(band[0]), r(band[1])],
            "field": [r(band[1]), r(field_top)],
            "canyon": [r(field_top), r(height)],
        },
        "canyon": trap.meta(),
        "r_min": r_min,
        "r_max": r_max,
        "free_radius": free_radius,
        "min_gap": min_gap,
        "robot_radius": robot_radius,
    }


def _failure(
    attempts: int,
    misfits: int,
    unsolvable: int,
    jammed: dict[str, int],
    nearest: dict[str, float],
    wanted: dict[str, float],
    min_gap: float,
    robot_radius: float,
) -> str:
    """Why no mixed world was found, and what to change: one line. ``jammed``, ``nearest``
    and ``wanted`` hold, per strip (``band``, ``sparse``), the attempts whose cover missed
    the request, the cover that came nearest to it and the request."""
    strip = max(jammed, key=lambda k: jammed[k])
    if jammed[strip] and jammed[strip] >= unsolvable:
        name = "band" if strip == "band" else "sparse start"
        why = (
            f"the {name}'s cover came no nearer than {nearest[strip]:.3f} to {wanted[strip]:g} "
            f"with a {min_gap:g} m gap; lower {param(strip + '_clutter')} or {param('min_gap')}, "
            f"or use larger obstacles ({param('r_min')}, {param('r_max')})"
        )
    elif unsolvable:
        why = (
            f"{unsolvable} left no path for a robot of radius {robot_radius:g} m; lower "
            f"{param('band_clutter')} or raise {param('min_gap')}"
        )
    else:
        why = f"{misfits} canyons did not fit in the arena; lower {param('canyon_width')}"
    return f"no mixed world found in {attempts} attempts ({why})"
