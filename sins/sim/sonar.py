"""Range sensing by ray casting against circles and segments.

``cast_rays`` is the reference kernel (numpy): every ray of the ring against every
obstacle at once, ``(S, M)`` and ``(S, K)`` arrays, no Python loop; slow, kept for tests.
``RayCaster`` is what the simulator uses: the rings of any number of robots of one world
in one call to a compiled (numba) loop, ``RayCaster.cast_many``. The arena's four
axis-aligned walls are intersected in closed form; each ray is tested only against the
discs and wall segments it can reach from the robot's cell of a uniform grid (one grid
for discs, a finer one for segments: an imported map has thousands of them), those
meeting the strip the ray sweeps from anywhere in the cell, in order of a lower bound on
how near they can be, until the bound passes the nearest hit so far. A disc meets the
strip if its centre is within its radius of it (an exact distance, with a margin far above
the rounding of a hit distance); its bound is the distance from the cell to it. A disc
cell's candidates are stored by *rank* (every ray's first, every ray's second, …), so the
kernel tests a rank of all rays in one branch-free, vectorised loop while many rays are
still open, then the few left ray by ray. A disc holding the origin reads 0 along every
ray: it is every ray's candidate, bound below 0. A wall cell's candidates are found, by
compiled loops too, among those of its *tile* of 8 × 8 cells, themselves found once among
every segment; they are exactly :func:`strip_candidates`' (the numpy reference). The
per-pair arithmetic is the reference kernel's, term for term, written as scalar
expressions: no matrix product, whose rounding depends on the CPU and on the batch, so a
robot's ranges are the same numbers whatever the batch it is cast in and whatever the
machine, and no pruning changes them: every candidate that could be the nearest is tested.
"""

from __future__ import annotations

import math
import threading
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray


def _ray_circles(
    origin: NDArray[np.float64],
    directions: NDArray[np.float64],
    circles: NDArray[np.float64],
    max_range: float,
) -> NDArray[np.float64]:
    if origin.ndim == 1:
        oc = circles[:, :2] - origin  # (M, 2)
        b = directions @ oc.T  # (S, M): projection of each centre on each ray
        c = (oc * oc).sum(axis=1) - circles[:, 2] ** 2  # (M,) > 0 unless inside the disc
    else:  # one origin per ray
        oc = circles[None, :, :2] - origin[:, None, :]  # (S, M, 2)
        b = np.einsum("sd,smd->sm", directions, oc)
        c = (oc * oc).sum(axis=2) - circles[None, :, 2] ** 2
    disc = b * b - c
    # In front (b > 0) and not missed (disc >= 0); from outside a disc the nearer root is
    # then positive. An origin inside a disc (c < 0) reads 0.
    t = np.where((disc >= 0.0) & (b > 0.0), b - np.sqrt(np.abs(disc)), max_range)
    t = np.where(c < 0.0, 0.0, t)
    return t.min(axis=1)


def _ray_segments(
    origin: NDArray[np.float64],
    directions: NDArray[np.float64],
    segments: NDArray[np.float64],
    max_range: float,
) -> NDArray[np.float64]:
    p = segments[:, :2]
    e = segments[:, 2:] - p  # (K, 2)
    # (K, 2) from one origin, (S, K, 2) from one origin per ray
    po = p - origin if origin.ndim == 1 else p[None, :, :] - origin[:, None, :]
    ux, uy = directions[:, 0:1], directions[:, 1:2]  # (S, 1)
    denom = ux * e[:, 1] - uy * e[:, 0]  # cross(u, e): (S, K)
    cross_po_e = po[..., 0] * e[:, 1] - po[..., 1] * e[:, 0]  # (K,) or (S, K)
    cross_po_u = po[..., 0] * uy - po[..., 1] * ux  # (S, K)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = cross_po_e / denom
        s = cross_po_u / denom
    ok = (np.abs(denom) > 1e-12) & (t >= 0.0) & (s >= 0.0) & (s <= 1.0)
    return np.where(ok, t, max_range).min(axis=1)


def cast_rays(
    origin: NDArray[np.float64],
    directions: NDArray[np.float64],
    circles: NDArray[np.float64],
    segments: NDArray[np.float64],
    max_range: float,
) -> NDArray[np.float64]:
    """Distance from ``origin`` along each unit ray to the first surface hit.

    Args:
        origin: ``(2,)`` origin of every ray, or ``(S, 2)``: one origin per ray (m).
        directions: ``(S, 2)`` unit direction vectors.
        circles: ``(M, 3)`` solid discs ``x, y, r``.
        segments: ``(K, 4)`` segments ``x0, y0, x1, y1``.
        max_range: returned where nothing is hit within range.

    Returns:
        ``(S,)`` hit distances in ``[0, max_range]``; 0 when the origin is inside a disc.
    """
    best = np.full(directions.shape[0], float(max_range))
    if circles.shape[0]:
        best = np.minimum(best, _ray_circles(origin, directions, circles, max_range))
    if segments.shape[0]:
        best = np.minimum(best, _ray_segments(origin, directions, segments, max_range))
    return best


def ring_directions(
    count: int, heading: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bearings ``(S,)`` and unit vectors ``(S, 2)`` of ``count`` sensors evenly spaced
    over 360°, the first pointing along ``heading``."""
    bearings = np.asarray(heading + np.arange(count) * (2.0 * np.pi / count), dtype=np.float64)
    return bearings, np.stack([np.cos(bearings), np.sin(bearings)], axis=1)


MAX_WALL_CACHE_BYTES = 256 * 2**20
"""Most memory the per-cell wall candidates of one ``RayCaster`` hold before they are
dropped and rebuilt as the robot moves on."""


def strip_candidates(
    lo: NDArray[np.float64],
    size: float,
    directions: NDArray[np.float64],
    segments: NDArray[np.float64],
    reach: float,
    margin: float = 1e-6,
) -> NDArray[np.bool_]:
    """``(S, K)``: whether segment ``k`` meets the strip swept by ray ``s`` over
    ``[0, reach]`` from any origin in the square ``[lo, lo + size]²`` grown by ``margin``.

    The strip is convex (the square's Minkowski sum with the ray), so the separating-axis
    test on its edge normals (x, y, the ray's normal) and the segment's normal is exact:
    a segment reported ``False`` is more than ``margin`` from every point a ray from the
    square can reach within ``reach``. The reference (numpy, every pair at once) of the
    compiled test the ray caster builds its tables with (``_in_strip``), bit for bit.
    """
    ux, uy = directions[:, 0:1], directions[:, 1:2]  # (S, 1)
    x0, y0, x1, y1 = (segments[:, k] for k in range(4))  # (K,)
    half = 0.5 * size + margin
    cx, cy = float(lo[0]) + 0.5 * size, float(lo[1]) + 0.5 * size
    # Axes x and y: the segment's extent, and the ray's added to the cell's.
    ok = (np.maximum(x0, x1) >= cx - half + np.minimum(0.0, reach * ux)) & (
        np.minimum(x0, x1) <= cx + half + np.maximum(0.0, reach * ux)
    )
    ok &= (np.maximum(y0, y1) >= cy - half + np.minimum(0.0, reach * uy)) & (
        np.minimum(y0, y1) <= cy + half + np.maximum(0.0, reach * uy)
    )
    # The ray's normal n = (-uy, ux): the ray adds no extent along it.
    pa, pb = -uy * x0 + ux * y0, -uy * x1 + ux * y1  # (S, K)
    cn = -uy * cx + ux * cy  # (S, 1)
    hn = half * (np.abs(ux) + np.abs(uy))  # the square's half-extent on n
    ok &= (np.maximum(pa, pb) >= cn - hn) & (np.minimum(pa, pb) <= cn + hn)
    # The segment's normal w = (-(y1 - y0), x1 - x0): the segment is one point on it.
    w0, w1 = -(y1 - y0), x1 - x0
    d = (w0 * x0 + w1 * y0) - (w0 * cx + w1 * cy)  # (K,)
    hw = half * (np.abs(w0) + np.abs(w1))
    uw = reach * (ux * w0 + uy * w1)  # (S, K)
    ok &= (d + hw >= np.minimum(0.0, uw)) & (d - hw <= np.maximum(0.0, uw))
    return np.asarray(ok)


MAX_CIRCLE_CACHE_BYTES = 64 * 2**20
"""Most memory the per-cell disc candidates of one ``RayCaster`` hold before they are
dropped and rebuilt as the robots move on."""

EAGER_WALL_CELLS = 1_000
EAGER_WALL_TERMS = 5_000_000
"""A ``RayCaster`` builds every wall cell when it is made if there are at most
``EAGER_WALL_CELLS`` of them and cells × rays × segments is at most this (a cell costs
40–60 µs, its share of its tile's included: the TurtleBot3 map's 462 cells 20 ms): a robot
then never waits for a cell it enters, and every trial in the world shares the tables.
Other worlds build cells as they are entered (a warehouse map's 4,788 would take 0.3 s; a
trial enters a hundred or so)."""

WALL_TILE_CELLS = 8
"""Wall cells a side of a *tile*. A cell's candidates are looked for only among its tile's:
the pairs (ray, segment) of the strip test from the whole tile, done once per tile over
every segment and shared by its 64 cells. A ray's strip from a 0.25 m cell meets under
1 % of a warehouse map's 2,500 segments, from its 2 m tile some 7 %."""

MAX_WALL_TILE_BYTES = 64 * 2**20
"""Most memory the tiles' pairs of one ``RayCaster`` hold before they are dropped and
rebuilt as the robots move on."""

MAX_CASTER_GRID_CELLS = 1_000_000
"""Most cells of either culling grid of one ``RayCaster``: a cell size too fine for the
arena is coarsened until the grid fits (the answers do not depend on the grid)."""

_STRIP_MARGIN = 1e-6
"""How much the strip test grows a cell (m): the kernel puts an origin in a cell by a
rounded division, so it may lie a few ulps outside it."""

_TILE_MARGIN = 2 * _STRIP_MARGIN
"""How much the strip test grows a tile (m): more than a cell, so that every pair a cell's
test keeps passes its tile's too, whatever the rounding of either (a cell's candidates are
then exactly those of the test over every segment)."""

_BOUND_MARGIN = 1e-6
"""Slack (m) under each candidate wall's lower bound on its hit distance, so that a wall
skipped by its bound can never be the nearest even as the kernel rounds: far above the
rounding of the bound and of the rounded hit distance of a pair at least
``_NEAR_PARALLEL`` from parallel (≲ 1e-9 m in a 200 m arena)."""

_DISC_MARGIN = 1e-4
"""Slack (m) of the disc candidates: a ray keeps a disc whose centre is within ``r`` plus
this of the strip it sweeps from the cell, and a disc's lower bound on its hit distance is
this under the distance from the cell to it. Far above the rounding of a computed hit
distance, which the square root amplifies near a tangent (the rounding of ``disc``, a few
ulps of ``proj²``, ≲ 1e-11 m² at the longest sonar range, 100 m, to ≲ 3e-6 m): a disc
left out, or passed by its bound, can never read nearer than the nearest so far, and a
disc that may hold an origin of the cell is a candidate of every ray, bound below 0."""

_RANK_RAYS = 4
"""The kernel tests a disc cell's candidates a rank (every ray's next) at a time while at
least one ray in this many may still meet a nearer disc, then ray by ray (a dense world's
rays through a gap have many more candidates than the rest)."""

_NEAR_PARALLEL = 1e-4
"""``|cross(u, e)| / |e|`` (the sine of the angle between ray and segment) under which a
pair is never skipped by its bound: so near parallel, the rounded hit distance may
stray from the true one by more than ``_BOUND_MARGIN``, and the kernel must return the
rounded one, as the reference does."""


# ---------------------------------------------------------------- the compiled kernels
#
# No fastmath (it would let LLVM reassociate, contract a*b + c into an FMA and assume no
# NaN, changing the numbers by machine) and no parallel (the machine's cores run one
# worker process each; threads would only compete with them): plain IEEE arithmetic in
# a fixed order, so every robot's ranges are the same bits on every CPU and in every
# batch. Compiled on the first call, not at import; cache=True keeps the machine code on
# disk so later processes load it. Every argument is a C-contiguous writable float64, intp
# or bool array, or a float or int scalar, so there is one signature and one compilation.


@njit(cache=True)
def _grid_cell(ox: float, oy: float, grid: NDArray[np.float64]) -> int:
    """Index of the cell of ``grid`` (``size, nx, ny``) holding ``(ox, oy)``, cells
    numbered ``ix · ny + iy``; ``nx · ny`` (the whole world) for a point off the grid
    (or not finite)."""
    fx = np.floor(ox / grid[0])
    fy = np.floor(oy / grid[0])
    if fx >= 0.0 and fx < grid[1] and fy >= 0.0 and fy < grid[2]:
        return int(fx) * int(grid[2]) + int(fy)
    return int(grid[1]) * int(grid[2])


@njit(cache=True)
def _disc_hit(
    ux: float, uy: float, dx: float, dy: float, r: float, max_range: float
) -> tuple[float, float]:
    """Where ray ``u`` from an origin first meets the disc of centre origin + ``(dx, dy)``
    and radius ``r`` (``max_range`` if it does not, or from inside), and ``c``, which is
    below 0 inside: :func:`cast_rays`' arithmetic, term for term."""
    c = dx * dx + dy * dy - r * r
    proj = ux * dx + uy * dy  # the centre's projection on the ray
    disc = proj * proj - c
    root = np.sqrt(np.abs(disc))
    # In front (proj > 0) and not missed (disc >= 0): from outside the disc (c >= 0) the
    # nearer root is then positive.
    hit = (disc >= 0.0) & (proj > 0.0) & (c >= 0.0)
    return (proj - root if hit else max_range), c


@njit(cache=True)
def _cast_kernel(
    origins: NDArray[np.float64],
    out: NDArray[np.float64],
    todo: NDArray[np.intp],
    count: int,
    cells: NDArray[np.intp],
    rays: NDArray[np.float64],
    max_range: float,
    grids: NDArray[np.float64],
    c_span: NDArray[np.intp],
    c_items: NDArray[np.float64],
    w_slot: NDArray[np.intp],
    w_span: NDArray[np.intp],
    w_items: NDArray[np.float64],
    cos_out: NDArray[np.float64],
) -> int:
    """Cast the rings of origins ``todo[:count]`` into their rows of ``out`` ``(B, S)``.

    ``rays`` ``(6, S)``: ``ux, uy``, the inverses ``1/ux, 1/uy`` and the arena's exit
    coordinates ``x, y`` along each ray. ``grids`` ``(2, 3)``: ``size, nx, ny`` of the
    disc grid and of the wall grid. Discs: cell ``i``'s candidates are the *ranks*
    ``c_span[i, 0]`` … ``+ c_span[i, 1]`` of ``c_items`` ``(R, 4, S)``: rank ``j`` holds
    each ray's ``j``-th candidate, ``x, y, r`` and a lower bound on the hit distance
    (ascending along a ray's ranks; a ray with fewer candidates has NaN discs, bound
    ``inf``); a count of -1 is a cell not built yet. Walls: cell ``i``'s ray ``s`` tests
    rows ``w_span[w_slot[i], s, 0]`` … ``+ w_span[…, 1]`` of ``w_items`` (``px, py, ex,
    ey``, a lower bound on the hit distance, ascending); a slot of -1 is a cell not built
    yet.

    Each origin's two cells go to ``cells[b]``. An origin whose cells are not both built is
    left out; those are moved to the front of ``todo``, and their number is returned.

    ``cos_out``, unless it has no rows, gets the cosine of each ray's angle of incidence
    on the surface it met: ``|cross(u, e)| / |e|`` on a wall segment, ``|u_x|`` or
    ``|u_y|`` on the arena's boundary (whether or not within range), 1 on a disc (a
    cylinder returns an echo from wherever a ray meets it, see
    :meth:`RayCaster.cast_many`) and from inside one. The distances are the same whether
    it is asked for or not.
    """
    n_rays = rays.shape[1]
    pending = 0
    track = cos_out.shape[0] > 0
    edge = np.empty(n_rays if track else 0)  # each ray's distance to the boundary
    for i in range(count):
        b = todo[i]
        ox = origins[b, 0]
        oy = origins[b, 1]
        ci = _grid_cell(ox, oy, grids[0])
        wi = _grid_cell(ox, oy, grids[1])
        cells[b, 0] = ci
        cells[b, 1] = wi
        if c_span[ci, 1] < 0 or w_slot[wi] < 0:
            todo[pending] = b
            pending += 1
            continue
        row = out[b]
        # The arena's walls: along a ray with ux >= 0 the box is left through x = width,
        # otherwise through x = 0; a ray parallel to an axis never leaves through that
        # pair (a huge finite inverse keeps the products free of inf · 0).
        for s in range(n_rays):
            tx = (rays[4, s] - ox) * rays[2, s]
            ty = (rays[5, s] - oy) * rays[3, s]
            t = tx if tx < ty else ty
            row[s] = t if t < max_range else max_range
        if track:  # on the boundary: the angle to the wall left through
            for s in range(n_rays):
                tx = (rays[4, s] - ox) * rays[2, s]
                ty = (rays[5, s] - oy) * rays[3, s]
                cos_out[b, s] = np.abs(rays[0, s]) if tx < ty else np.abs(rays[1, s])
                edge[s] = row[s]
        # Discs, a rank of every ray's candidates at a time (the inner loop has no branch
        # and vectorises) while many rays may still meet a nearer disc, then the rest ray
        # by ray: once a ray's next bound passes its nearest hit so far, no later
        # candidate of it can be nearer. A disc holding the origin (c < 0) is every ray's
        # candidate, bound below 0: it is met by every ray whose range it can change.
        inside = 0
        j = c_span[ci, 0]
        last = j + c_span[ci, 1]
        active = n_rays
        while j < last and active * _RANK_RAYS >= n_rays:
            for s in range(n_rays):
                dx = c_items[j, 0, s] - ox
                dy = c_items[j, 1, s] - oy
                t, c = _disc_hit(rays[0, s], rays[1, s], dx, dy, c_items[j, 2, s], max_range)
                row[s] = t if t < row[s] else row[s]
                inside += c < 0.0
            j += 1
            active = 0
            if j < last:
                for s in range(n_rays):
                    active += c_items[j, 3, s] <= row[s]
        for s in range(n_rays if active else 0):
            for k in range(j, last):
                if c_items[k, 3, s] > row[s]:
                    break
                dx = c_items[k, 0, s] - ox
                dy = c_items[k, 1, s] - oy
                t, c = _disc_hit(rays[0, s], rays[1, s], dx, dy, c_items[k, 2, s], max_range)
                row[s] = t if t < row[s] else row[s]
                inside += c < 0.0
        if track:  # a disc met nearer than the boundary: a cylinder echoes
            for s in range(n_rays):
                cos_out[b, s] = 1.0 if row[s] < edge[s] else cos_out[b, s]
        # Wall segments, nearest-first: once a candidate's lower bound passes the nearest
        # hit so far, no later one can be nearer (the answer is the same as testing all).
        slot = w_slot[wi]
        for s in range(n_rays):
            ux = rays[0, s]
            uy = rays[1, s]
            best = row[s]
            first = w_span[slot, s, 0]
            for j in range(first, first + w_span[slot, s, 1]):
                if w_items[j, 4] > best:
                    break
                ex = w_items[j, 2]
                ey = w_items[j, 3]
                denom = ux * ey - uy * ex  # cross(u, e)
                if np.abs(denom) > 1e-12:
                    po_x = w_items[j, 0] - ox
                    po_y = w_items[j, 1] - oy
                    t = (po_x * ey - po_y * ex) / denom
                    along = (po_x * uy - po_y * ux) / denom  # where on the segment, 0 … 1
                    if t >= 0.0 and along >= 0.0 and along <= 1.0 and t < best:
                        best = t
            if track and best < row[s]:  # a wall met it nearest: which one, found again
                cos_out[b, s] = _wall_incidence(ox, oy, ux, uy, best, first,
                                                w_span[slot, s, 1], w_items)  # fmt: skip
            row[s] = best
        if inside:  # an origin inside a disc reads 0
            for s in range(n_rays):
                row[s] = 0.0 if 0.0 < row[s] else row[s]
                if track and row[s] == 0.0:
                    cos_out[b, s] = 1.0
    return pending


@njit(cache=True)
def _wall_incidence(
    ox: float,
    oy: float,
    ux: float,
    uy: float,
    best: float,
    first: int,
    count: int,
    w_items: NDArray[np.float64],
) -> float:
    """The cosine of the incidence of ray ``u`` from ``(ox, oy)`` on the first of wall rows
    ``first`` … ``first + count - 1`` it meets at ``best``, found by the same arithmetic as
    :func:`_cast_kernel`'s, so the same bits (the kernel keeps no winner of its own: the
    ideal ring's loop stays as lean as it was)."""
    for j in range(first, first + count):
        ex = w_items[j, 2]
        ey = w_items[j, 3]
        denom = ux * ey - uy * ex
        if np.abs(denom) > 1e-12:
            po_x = w_items[j, 0] - ox
            po_y = w_items[j, 1] - oy
            t = (po_x * ey - po_y * ex) / denom
            along = (po_x * uy - po_y * ux) / denom
            if t == best and along >= 0.0 and along <= 1.0:
                return np.abs(denom) / np.sqrt(ex * ex + ey * ey)
    return 1.0  # not reached: the kernel found it among these rows


def segment_terms(segments: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(K, 12)``: what the strip test (:func:`strip_candidates`) needs of each segment,
    in one row (the compiled loops read a segment's terms at once): ``x0, y0, x1, y1``,
    its extent ``x_lo, x_hi, y_lo, y_hi``, its normal ``w0, w1``, its place on the normal
    ``pw`` and a unit square's half-extent on it ``w_half``."""
    x0, y0, x1, y1 = (segments[:, k] for k in range(4))
    w0, w1 = -(y1 - y0), x1 - x0
    lo_hi = (np.minimum(x0, x1), np.maximum(x0, x1), np.minimum(y0, y1), np.maximum(y0, y1))
    normal = (w0, w1, w0 * x0 + w1 * y0, np.abs(w0) + np.abs(w1))
    return np.column_stack([x0, y0, x1, y1, *lo_hi, *normal])


@njit(cache=True)
def _ray_bounds(
    ux: float, uy: float, reach: float, cx: float, cy: float, half: float
) -> tuple[float, float, float, float, float, float]:
    """Ray ``u``'s strip from the square of centre ``(cx, cy)`` and half-side ``half`` on
    the axes x, y (the square's extent, the ray's added) and the ray's normal n = (-uy, ux)
    (the square's: the ray adds none): lows and highs."""
    rx = reach * ux
    ry = reach * uy
    cn = -uy * cx + ux * cy
    hn = half * (np.abs(ux) + np.abs(uy))
    return (
        cx - half + min(0.0, rx), cx + half + max(0.0, rx),
        cy - half + min(0.0, ry), cy + half + max(0.0, ry),
        cn - hn, cn + hn,
    )  # fmt: skip


@njit(cache=True)
def _in_strip(
    t: NDArray[np.float64],
    ux: float,
    uy: float,
    reach: float,
    cx: float,
    cy: float,
    half: float,
    bounds: tuple[float, float, float, float, float, float],
) -> bool:
    """Whether the segment of terms ``t`` (a row of :func:`segment_terms`) meets ray
    ``u``'s strip from the square (``bounds``: :func:`_ray_bounds`): the arithmetic of
    :func:`strip_candidates`, term for term, the ray's normal tested first (it rules out
    the most)."""
    x_min, x_max, y_min, y_max, n_min, n_max = bounds
    pa = -uy * t[0] + ux * t[1]
    pb = -uy * t[2] + ux * t[3]
    if not (max(pa, pb) >= n_min and min(pa, pb) <= n_max):
        return False
    if not (t[5] >= x_min and t[4] <= x_max and t[7] >= y_min and t[6] <= y_max):
        return False
    d = t[10] - (t[8] * cx + t[9] * cy)
    hw = half * t[11]
    uw = reach * (ux * t[8] + uy * t[9])
    return d + hw >= min(0.0, uw) and d - hw <= max(0.0, uw)


@njit(cache=True)
def _tile_kernel(
    directions: NDArray[np.float64],
    terms: NDArray[np.float64],
    reach: float,
    cx: float,
    cy: float,
    half: float,
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The pairs ``(ray, seg)`` of every ray and segment that meet the strip from the
    square of centre ``(cx, cy)`` and half-side ``half``, by ray then segment."""
    n_seg = terms.shape[0]
    ray = np.empty(max(1024, n_seg), dtype=np.intp)
    seg = np.empty_like(ray)
    n = 0
    for s in range(directions.shape[0]):
        ux = directions[s, 0]
        uy = directions[s, 1]
        bounds = _ray_bounds(ux, uy, reach, cx, cy, half)
        if n + n_seg > seg.shape[0]:  # room for all of this ray's
            grown = max(2 * seg.shape[0], n + n_seg)
            ray = np.concatenate((ray[:n], np.empty(grown - n, dtype=np.intp)))
            seg = np.concatenate((seg[:n], np.empty(grown - n, dtype=np.intp)))
        for k in range(n_seg):
            if _in_strip(terms[k], ux, uy, reach, cx, cy, half, bounds):
                ray[n] = s
                seg[n] = k
                n += 1
    return ray[:n].copy(), seg[:n].copy()


@njit(cache=True)
def _cell_kernel(
    directions: NDArray[np.float64],
    terms: NDArray[np.float64],
    reach: float,
    cx: float,
    cy: float,
    half: float,
    ray: NDArray[np.intp],
    seg: NDArray[np.intp],
    near_end: NDArray[np.float64],
    trusted: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """A wall cell's table from its tile's pairs ``(ray[i], seg[i])`` (by ray, then
    segment; ``near_end``, ``trusted``: see ``RayCaster._tile``): the pairs meeting the
    strip from the cell (centre ``(cx, cy)``, half-side ``half``) as ``(C, 5)`` rows
    ``px, py, ex, ey, bound`` (the segment's start and extent, and
    ``RayCaster._wall_cell``'s bound), each ray's by ascending bound (ties in the pairs'
    order, as a stable sort), and ``(1, S, 2)`` each ray's span of the rows."""
    n_rays = directions.shape[0]
    rows = np.empty(ray.shape[0], dtype=np.intp)
    bound = np.empty(ray.shape[0])
    span = np.zeros((1, n_rays, 2), dtype=np.intp)
    n = 0
    s = -1
    ux = uy = 0.0
    bounds = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(ray.shape[0]):
        if ray[i] != s:  # the pairs come by ray
            s = ray[i]
            ux = directions[s, 0]
            uy = directions[s, 1]
            bounds = _ray_bounds(ux, uy, reach, cx, cy, half)
            span[0, s, 0] = n
        k = seg[i]
        if not _in_strip(terms[k], ux, uy, reach, cx, cy, half, bounds):
            continue
        span[0, s, 1] += 1
        b = near_end[i] - (ux * cx + uy * cy) - half * (np.abs(ux) + np.abs(uy)) - _BOUND_MARGIN
        b = b if trusted[i] else -np.inf
        j = n  # insertion among the ray's rows so far (tens of them)
        while j > span[0, s, 0] and bound[j - 1] > b:
            bound[j] = bound[j - 1]
            rows[j] = rows[j - 1]
            j -= 1
        bound[j] = b
        rows[j] = k
        n += 1
    items = np.empty((n, 5))
    for j in range(n):
        t = terms[rows[j]]
        items[j, 0] = t[0]
        items[j, 1] = t[1]
        items[j, 2] = t[2] - t[0]
        items[j, 3] = t[3] - t[1]
        items[j, 4] = bound[j]
    start = 0
    for s in range(n_rays):  # a ray without candidates starts where the next one does
        span[0, s, 0] = start
        start += span[0, s, 1]
    return items, span


@njit(cache=True)
def _box_gap(x: float, y: float, half: float) -> float:
    """Distance from ``(x, y)`` to the square ``|x|, |y| <= half`` (0 inside)."""
    gx = max(np.abs(x) - half, 0.0)
    gy = max(np.abs(y) - half, 0.0)
    return np.sqrt(gx * gx + gy * gy)


@njit(cache=True)
def _point_segment_gap(px: float, py: float, ax: float, ay: float, ex: float, ey: float) -> float:
    """Distance from ``(px, py)`` to the segment from ``(ax, ay)`` along ``(ex, ey)``."""
    length2 = ex * ex + ey * ey
    along = ((px - ax) * ex + (py - ay) * ey) / length2 if length2 > 0.0 else 0.0
    along = min(max(along, 0.0), 1.0)
    dx = ax + along * ex - px
    dy = ay + along * ey - py
    return np.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _strip_gap(ax: float, ay: float, ex: float, ey: float, half: float) -> float:
    """Distance from the segment from ``(ax, ay)`` along ``(ex, ey)`` to the square
    ``|x|, |y| <= half``: 0 if they meet (separating axes x, y and the segment's normal),
    else the least from a vertex of either to the other (two convex polygons)."""
    bx = ax + ex
    by = ay + ey
    across_x = min(ax, bx) <= half and max(ax, bx) >= -half
    across_y = min(ay, by) <= half and max(ay, by) >= -half
    if across_x and across_y and np.abs(ex * ay - ey * ax) <= half * (np.abs(ex) + np.abs(ey)):
        return 0.0
    gap = min(_box_gap(ax, ay, half), _box_gap(bx, by, half))
    for kx in (-half, half):
        for ky in (-half, half):
            gap = min(gap, _point_segment_gap(kx, ky, ax, ay, ex, ey))
    return gap


@njit(cache=True)
def _disc_cell_kernel(
    directions: NDArray[np.float64],
    circles: NDArray[np.float64],
    reach: float,
    cx: float,
    cy: float,
    half: float,
) -> NDArray[np.float64]:
    """A disc cell's ranks ``(R, 4, S)``: rank ``j`` holds ``x, y, r, bound`` of each ray's
    ``j``-th candidate, ``R`` the most any ray has; a ray's candidates are the discs that
    meet its strip over ``[0, reach]`` from the square of centre ``(cx, cy)`` and half-side
    ``half`` grown by ``_DISC_MARGIN`` (the centre within ``r`` plus that of the strip), by
    ascending bound (ties in the discs' order), then NaN discs of bound ``inf``. A disc's
    bound is the distance from the square to its centre, less ``r`` and ``_DISC_MARGIN``:
    no ray from the square can meet the disc nearer."""
    n_rays = directions.shape[0]
    gap = np.empty(circles.shape[0])
    near = np.empty(circles.shape[0], dtype=np.intp)
    n_near = 0
    for k in range(circles.shape[0]):  # those within reach of the square at all
        g = _box_gap(circles[k, 0] - cx, circles[k, 1] - cy, half) - circles[k, 2]
        if g <= reach + _DISC_MARGIN:
            gap[n_near] = g
            near[n_near] = k
            n_near += 1
    order = np.argsort(gap[:n_near], kind="mergesort")  # stable: ties in the discs' order
    ranks = np.full((n_near, 4, n_rays), np.nan)
    ranks[:, 3, :] = np.inf
    depth = 0
    for s in range(n_rays):
        ux = directions[s, 0]
        uy = directions[s, 1]
        ex = -reach * ux  # the strip's centre line, from the disc's centre
        ey = -reach * uy
        h = half * (np.abs(ux) + np.abs(uy))  # the square's half-extent along u and across
        j = 0
        for i in order:
            k = near[i]
            ax = circles[k, 0] - cx
            ay = circles[k, 1] - cy
            # Most discs are clear of the strip's bounding box in the ray's frame by far:
            # skipped at once (with room to spare: the exact test would skip them too).
            clear = circles[k, 2] + 2.0 * _DISC_MARGIN + h
            along = ux * ax + uy * ay
            if np.abs(-uy * ax + ux * ay) > clear or along < -clear or along > reach + clear:
                continue
            if _strip_gap(ax, ay, ex, ey, half) <= circles[k, 2] + _DISC_MARGIN:
                ranks[j, 0, s] = circles[k, 0]
                ranks[j, 1, s] = circles[k, 1]
                ranks[j, 2, s] = circles[k, 2]
                ranks[j, 3, s] = gap[i] - _DISC_MARGIN
                j += 1
        depth = max(depth, j)
    return ranks[:depth].copy()


# ---------------------------------------------------------------- the culling tables


class _Table:
    """Rows of a float64 or intp array appended in blocks, the first ``head`` rows kept
    when the rest is dropped; ``data[:used]`` is the table (capacity grows by doubling,
    never past what ``budget`` bytes of rows need, unless one block does)."""

    def __init__(self, head: NDArray[np.generic]) -> None:
        self.data = np.array(head, copy=True, order="C")
        self.head = self.used = head.shape[0]
        self.row_bytes = math.prod(head.shape[1:]) * head.dtype.itemsize

    @property
    def nbytes(self) -> int:
        """Bytes of the rows appended since the last drop (the head not counted)."""
        return (self.used - self.head) * self.row_bytes

    def append(self, block: NDArray[np.generic], budget: int) -> int:
        """Append ``block``'s rows; return the index of its first row."""
        start, end = self.used, self.used + block.shape[0]
        if end > self.data.shape[0]:
            limit = self.head + budget // max(self.row_bytes, 1)
            size = max(end, min(2 * self.data.shape[0], limit))
            grown = np.empty((size, *self.data.shape[1:]), dtype=self.data.dtype)
            grown[:start] = self.data[:start]
            self.data = grown
        self.data[start:end] = block
        self.used = end
        return start

    def drop(self) -> None:
        """Forget every appended row (the head stays)."""
        self.used = self.head


def _grid(width: float, height: float, size: float) -> NDArray[np.float64]:
    """``size, nx, ny`` of a grid of square cells covering ``[0, width] × [0, height]``
    (edges included), coarsened until it has at most ``MAX_CASTER_GRID_CELLS`` cells."""
    while (math.floor(width / size) + 1) * (math.floor(height / size) + 1) > MAX_CASTER_GRID_CELLS:
        size *= 1.25
    return np.array([size, math.floor(width / size) + 1, math.floor(height / size) + 1])


_Block = tuple[NDArray[Any], ...]
"""A cell's candidate arrays, built before they are stored."""


class _Tile(NamedTuple):
    """The pairs ``(ray[i], seg[i])`` that meet the strip from a tile, by ray then
    segment (``np.nonzero``'s order), with the nearer end's projection on the ray and
    whether the pair is far enough from parallel for its bound to be trusted (see
    :meth:`RayCaster._tile`)."""

    ray: NDArray[np.intp]
    seg: NDArray[np.intp]
    near_end: NDArray[np.float64]
    trusted: NDArray[np.bool_]

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in self)


def _first_seen(ids: NDArray[np.intp]) -> list[int]:
    """The distinct values of ``ids`` in order of first appearance (a dict's keys: a robot
    entering a new cell builds it, and ``np.unique`` costs 15 µs for one value)."""
    return list(dict.fromkeys(ids.tolist()))


_NO_INCIDENCE = np.zeros((0, 0))
"""The kernel's ``cos_out`` when no incidence is asked for (no rows: not written)."""


class RayCaster:
    """``cast_rays`` for one world and one fixed ray fan, for many origins at once.

    The culling tables are built lazily, the first time an origin enters a cell, and are
    dropped and rebuilt when they pass ``MAX_CIRCLE_CACHE_BYTES`` / ``MAX_WALL_CACHE_BYTES``;
    the answers never depend on what is cached, on the grids or on the batch, and are the
    same bits on any CPU (plain IEEE arithmetic, see the kernel).
    Safe to share between threads (one lock) and between the trials of one world.

    Args:
        width, height: the arena ``[0, width] × [0, height]``; its boundary is a wall.
        circles: ``(M, 3)`` discs.
        segments: ``(K, 4)`` further wall segments (not the arena boundary).
        directions: ``(S, 2)`` unit rays.
        max_range: maximum hit distance.
        cell: size of the disc grid's cells (m). A ray's candidates are the discs in the
            strip it sweeps from the cell: from a 0.5 m cell, casting costs some 15 % less
            than from a 1 m cell in the 15 % world (30 % less in a BARN world), and building
            the cells a robot enters some 2.5 times as much, once per world and process
            (measured: ``benchmarks/bench_sonar.py``'s origins).
        wall_cell: size of the wall-segment grid's cells (m). An imported map's outline is
            many short segments (0.05 m in the TurtleBot3 map); from a 0.25 m cell a ray
            has a quarter of the candidates it has from a 1 m cell, and casting costs a
            third (measured: ``benchmarks/bench_sonar.py``).
    """

    def __init__(
        self,
        width: float,
        height: float,
        circles: NDArray[np.float64],
        segments: NDArray[np.float64],
        directions: NDArray[np.float64],
        max_range: float,
        cell: float = 0.5,
        wall_cell: float = 0.25,
    ) -> None:
        self.width, self.height = width, height
        self.circles = np.array(circles, dtype=np.float64, order="C").reshape(-1, 3)
        self.segments = np.array(segments, dtype=np.float64, order="C").reshape(-1, 4)
        self.directions = np.array(directions, dtype=np.float64, order="C").reshape(-1, 2)
        self.max_range = float(max_range)
        self._lock = threading.Lock()
        self._grids = np.stack([_grid(width, height, cell), _grid(width, height, wall_cell)])
        self.cell, self.wall_cell = float(self._grids[0, 0]), float(self._grids[1, 0])
        n_rays, n_segments = self.directions.shape[0], self.segments.shape[0]
        ux, uy = self.directions[:, 0], self.directions[:, 1]
        big = 1e300
        with np.errstate(divide="ignore", over="ignore"):
            inv_ux = np.where(np.abs(ux) > 1e-12, 1.0 / ux, big)
            inv_uy = np.where(np.abs(uy) > 1e-12, 1.0 / uy, big)
        exits = (np.where(inv_ux > 0.0, width, 0.0), np.where(inv_uy > 0.0, height, 0.0))
        self._rays = np.ascontiguousarray(np.stack([ux, uy, inv_ux, inv_uy, *exits]))

        # Discs: one (start, count) of ranks per cell, and a last one for origins off the
        # grid, built like the others when first needed.
        cells = int(self._grids[0, 1] * self._grids[0, 2])
        self._c_span = np.zeros((cells + 1, 2), dtype=np.intp)
        self._c_span[:, 1] = -1 if self.circles.shape[0] else 0
        self._c_items = _Table(np.empty((0, 4, n_rays)))

        # Walls: a slot per cell into a table of per-ray spans; slot 0 (off the grid, or no
        # segments at all) tests every segment, unordered (bound -inf).
        cells = int(self._grids[1, 1] * self._grids[1, 2])
        self._w_slot = np.full(cells + 1, -1 if n_segments else 0, dtype=np.intp)
        self._w_slot[cells] = 0
        whole = np.zeros((1, n_rays, 2), dtype=np.intp)
        whole[0, :, 1] = n_segments
        self._w_span = _Table(whole)
        p = self.segments[:, :2]
        self._seg_columns = np.column_stack([p, self.segments[:, 2:] - p])  # px py ex ey
        self._w_items = _Table(np.column_stack([self._seg_columns, np.full(n_segments, -np.inf)]))
        self._terms = segment_terms(self.segments)
        self._tiles: dict[int, _Tile] = {}
        self._tile_bytes = 0
        self._tiles_y = -(-int(self._grids[1, 2]) // WALL_TILE_CELLS)
        small = cells <= EAGER_WALL_CELLS and cells * n_rays * n_segments <= EAGER_WALL_TERMS
        if n_segments and small:
            for cell in range(cells):
                block = self._wall_cell(cell)
                if not self._walls_fit(block):
                    break  # the rest as they are entered
                self._store_walls(cell, block)

    @property
    def cache_bytes(self) -> tuple[int, int]:
        """Bytes the built disc and wall cells hold now."""
        return self._c_items.nbytes, self._w_items.nbytes + self._w_span.nbytes

    @property
    def built_cells(self) -> tuple[int, int]:
        """How many disc and wall cells an origin can be cast from now without building
        (every cell, when there are no discs or no segments)."""
        return int((self._c_span[:-1, 1] >= 0).sum()), int((self._w_slot[:-1] >= 0).sum())

    def cast(self, origin: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(S,)`` hit distances from ``origin`` ``(2,)``: ``cast_many(origin[None])[0]``."""
        return self.cast_many(np.asarray(origin, dtype=np.float64)[None])[0]

    def cast_many(
        self,
        origins: NDArray[np.float64],
        out: NDArray[np.float64] | None = None,
        incidence: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """``(B, S)`` distances from each origin ``(B, 2)`` along each ray to the first
        surface hit (a disc, a wall segment or the arena's boundary), capped at
        ``max_range``; 0 from inside a disc. As ``cast_rays`` over the whole world (to
        rounding), and each row the same bits whatever the other origins. ``out``, if
        given, is a C-contiguous float64 ``(B, S)`` array written and returned.
        ``incidence``, if given (the same shape and kind), gets the cosine of each ray's
        angle of incidence on the surface it met: on a wall, the angle between the ray
        and the wall's normal (the arena's boundary's where nothing nearer is met, within
        range or not); 1 on a disc (a cylinder sends an echo back from the point a ray
        meets it: a round surface always faces the ray somewhere near) and from inside
        one."""
        origins = np.ascontiguousarray(origins, dtype=np.float64)
        if origins.ndim != 2 or origins.shape[1] != 2:
            raise ValueError(f"origins must be (B, 2), not {origins.shape}")
        if not origins.flags.writeable:  # a read-only array would compile a second kernel
            origins = origins.copy()
        shape = (origins.shape[0], self.directions.shape[0])
        if out is None:
            out = np.empty(shape)
        elif (
            out.shape != shape
            or out.dtype != np.float64
            or not (out.flags.c_contiguous and out.flags.writeable)
        ):
            raise ValueError(f"out must be a writable C-contiguous float64 {shape} array")
        if incidence is None:
            incidence = _NO_INCIDENCE
        elif not (
            incidence.shape == shape
            and incidence.dtype == np.float64
            and incidence.flags.c_contiguous
            and incidence.flags.writeable
        ):
            raise ValueError(f"incidence must be a writable C-contiguous float64 {shape} array")
        todo = np.arange(shape[0], dtype=np.intp)
        cells = np.empty((shape[0], 2), dtype=np.intp)
        return self.cast_into(origins, out, todo, cells, incidence)

    def cast_into(
        self,
        origins: NDArray[np.float64],
        out: NDArray[np.float64],
        todo: NDArray[np.intp],
        cells: NDArray[np.intp],
        incidence: NDArray[np.float64] = _NO_INCIDENCE,
    ) -> NDArray[np.float64]:
        """:meth:`cast_many` into buffers the caller checked and keeps (a simulator casting
        the same robots every step): ``origins`` ``(B, 2)``, ``out`` (and ``incidence``, or
        an empty one) ``(B, S)``, all C-contiguous, writable float64; ``todo``
        ``np.arange(B)`` (intp, overwritten: give it afresh each call) and ``cells``
        ``(B, 2)`` intp scratch."""
        with self._lock:
            pending = self._kernel(origins, out, todo, origins.shape[0], cells, incidence)
            while pending:
                self._build(cells[todo[:pending]])
                pending = self._kernel(origins, out, todo, pending, cells, incidence)
        return out

    def _kernel(
        self,
        origins: NDArray[np.float64],
        out: NDArray[np.float64],
        todo: NDArray[np.intp],
        count: int,
        cells: NDArray[np.intp],
        incidence: NDArray[np.float64],
    ) -> int:
        return int(
            _cast_kernel(
                origins,
                out,
                todo,
                count,
                cells,
                self._rays,
                self.max_range,
                self._grids,
                self._c_span,
                self._c_items.data,
                self._w_slot,
                self._w_span.data,
                self._w_items.data,
                incidence,
            )
        )

    def _build(self, cells: NDArray[np.intp]) -> None:
        """Build the unbuilt cells of the pending origins' ``cells`` ``(P, 2)`` (disc cell,
        wall cell), in order, as many as the budgets allow, the first pending origin's
        always: each round then finishes at least that origin."""
        for column, built, make, fits, store, drop in (
            (0, self._c_built, self._disc_cell, self._discs_fit, self._store_discs,
             self._drop_discs),
            (1, self._w_built, self._wall_cell, self._walls_fit, self._store_walls,
             self._drop_walls),
        ):  # fmt: skip
            added = 0
            for n, cell in enumerate(_first_seen(cells[:, column])):
                if built(cell):
                    added += n == 0  # the first origin's: it must survive this round
                    continue
                block = make(cell)
                if not fits(block):
                    if added:
                        break  # left for a later round
                    drop()
                store(cell, block)
                added += 1

    def _c_built(self, cell: int) -> bool:
        return bool(self._c_span[cell, 1] >= 0)

    def _disc_cell(self, cell: int) -> _Block:
        """``(R, 4, S)``: disc cell ``cell``'s ranks of candidates (:func:`_disc_cell_kernel`):
        each ray's discs that can meet it within range from anywhere in the cell, by
        ascending lower bound on where it can. Off the grid, every disc along every ray,
        unordered (bound -inf)."""
        size, nx, ny = self._grids[0]
        if cell == int(nx * ny):
            every = np.empty((self.circles.shape[0], 4, self.directions.shape[0]))
            every[:, :3, :] = self.circles[:, :, None]
            every[:, 3, :] = -np.inf
            return (every,)
        ix, iy = divmod(cell, int(ny))
        cx, cy = ix * float(size) + 0.5 * size, iy * float(size) + 0.5 * size
        half = 0.5 * size + _STRIP_MARGIN
        return (_disc_cell_kernel(self.directions, self.circles, self.max_range, cx, cy, half),)

    def _discs_fit(self, block: _Block) -> bool:
        return self._c_items.nbytes + block[0].nbytes <= MAX_CIRCLE_CACHE_BYTES

    def _store_discs(self, cell: int, block: _Block) -> None:
        (items,) = block
        start = self._c_items.append(items, MAX_CIRCLE_CACHE_BYTES)
        self._c_span[cell] = (start, items.shape[0])

    def _drop_discs(self) -> None:
        self._c_span[:, 1] = -1
        self._c_items.drop()

    def _w_built(self, cell: int) -> bool:
        return bool(self._w_slot[cell] >= 0)

    def _wall_cell(self, cell: int) -> _Block:
        """For wall cell ``cell``: ``(C, 5)`` candidates ``px, py, ex, ey, bound`` of every
        ray in turn, each ray's by ascending bound, and ``(1, S, 2)`` each ray's span of
        them (``start`` from 0, ``count``). The pairs (ray, segment) meeting the strip from
        the cell (:func:`strip_candidates`, the same pairs in the same order), among those
        from its tile; a pair's bound is a lower bound on where the ray from anywhere in the
        cell can hit the segment: the nearer end's projection on the ray less the cell's
        farthest, ``-inf`` for a pair too near parallel to trust its rounding."""
        size, _, ny = self._grids[1]
        ix, iy = divmod(cell, int(ny))
        tile = self._tile(ix // WALL_TILE_CELLS, iy // WALL_TILE_CELLS)
        cx, cy = ix * float(size) + 0.5 * size, iy * float(size) + 0.5 * size
        half = 0.5 * size + _STRIP_MARGIN
        return _cell_kernel(self.directions, self._terms, self.max_range, cx, cy, half, *tile)

    def _tile(self, tx: int, ty: int) -> _Tile:
        """Tile ``(tx, ty)``'s pairs, made on first use (every tile is dropped when they
        pass ``MAX_WALL_TILE_BYTES``). The ray's projection of the nearer end and whether
        the pair is far from parallel do not depend on the cell, so they are the tile's."""
        key = tx * self._tiles_y + ty
        tile = self._tiles.get(key)
        if tile is not None:
            return tile
        size = float(self._grids[1, 0]) * WALL_TILE_CELLS
        cx, cy, half = (tx + 0.5) * size, (ty + 0.5) * size, 0.5 * size + _TILE_MARGIN
        ray, seg = _tile_kernel(self.directions, self._terms, self.max_range, cx, cy, half)
        ux, uy = self.directions[ray, 0], self.directions[ray, 1]
        x0, y0, x1, y1 = (self.segments[seg, k] for k in range(4))
        ex, ey = x1 - x0, y1 - y0
        tile = _Tile(
            ray,
            seg,
            np.minimum(ux * x0 + uy * y0, ux * x1 + uy * y1),
            np.abs(ux * ey - uy * ex) >= _NEAR_PARALLEL * np.hypot(ex, ey),
        )
        if self._tile_bytes + tile.nbytes > MAX_WALL_TILE_BYTES:
            self._tiles.clear()
            self._tile_bytes = 0
        self._tiles[key] = tile
        self._tile_bytes += tile.nbytes
        return tile

    def _walls_fit(self, block: _Block) -> bool:
        size = sum(a.nbytes for a in block)
        return self.cache_bytes[1] + size <= MAX_WALL_CACHE_BYTES

    def _store_walls(self, cell: int, block: _Block) -> None:
        items, span = block
        start = self._w_items.append(items, MAX_WALL_CACHE_BYTES)
        self._w_slot[cell] = self._w_span.append(span + np.array([start, 0]), MAX_WALL_CACHE_BYTES)

    def _drop_walls(self) -> None:
        self._w_slot[:-1] = -1
        self._w_span.drop()
        self._w_items.drop()
