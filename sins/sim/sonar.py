"""Range sensing by ray casting against circles and segments (pure numpy).

``cast_rays`` is the reference kernel: every ray of the ring against every obstacle at
once, ``(S, M)`` and ``(S, K)`` arrays, no Python loop. ``RayCaster`` gives the same
answers faster for a fixed world: circles are culled to those that can be within range
of the robot's current grid cell, the arena's four axis-aligned walls are intersected in
closed form, and each ray is tested only against the wall segments it can reach from
the robot's current cell of a uniform grid (an imported map has hundreds of them): those
meeting the strip the ray sweeps from anywhere in the cell. The segment arithmetic is
the reference kernel's, term for term, so the distances are identical to it.
"""

from __future__ import annotations

import numpy as np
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


class StripIndex:
    """Which wall segments each ray of a fixed fan can reach, within ``reach``, from
    anywhere in a square cell: the separating-axis test of :func:`strip_candidates`, with
    every term that does not depend on the cell computed once.

    Args:
        directions: ``(S, 2)`` unit rays.
        segments: ``(K, 4)`` segments ``x0, y0, x1, y1``.
        reach: the rays' length.
        margin: the cell is grown by this much (m), so a segment left out is farther than
            ``margin`` from every point a ray from the cell reaches.
    """

    def __init__(
        self,
        directions: NDArray[np.float64],
        segments: NDArray[np.float64],
        reach: float,
        margin: float = 1e-6,
    ) -> None:
        self.margin = margin
        ux, uy = directions[:, 0:1], directions[:, 1:2]  # (S, 1)
        x0, y0, x1, y1 = (segments[:, k] for k in range(4))  # (K,)
        # Axes x and y: the segment's extent, and the ray's added to the cell's.
        self._x = (np.minimum(x0, x1), np.maximum(x0, x1))
        self._y = (np.minimum(y0, y1), np.maximum(y0, y1))
        self._ray_x = (np.minimum(0.0, reach * ux), np.maximum(0.0, reach * ux))
        self._ray_y = (np.minimum(0.0, reach * uy), np.maximum(0.0, reach * uy))
        # The ray's normal n = (-uy, ux): the ray adds no extent along it.
        pa, pb = -uy * x0 + ux * y0, -uy * x1 + ux * y1  # (S, K)
        self._n = (np.minimum(pa, pb), np.maximum(pa, pb))
        self._u = (ux, uy)
        self._n_half = np.abs(ux) + np.abs(uy)  # (S, 1): the unit square's half-extent
        # The segment's normal w = (-(y1 - y0), x1 - x0): the segment is one point on it.
        self._w = (-(y1 - y0), x1 - x0)
        self._pw = self._w[0] * x0 + self._w[1] * y0  # (K,)
        self._w_half = np.abs(self._w[0]) + np.abs(self._w[1])  # (K,)
        uw = reach * (ux * self._w[0] + uy * self._w[1])  # (S, K)
        self._ray_w = (np.minimum(0.0, uw), np.maximum(0.0, uw))

    def candidates(self, lo: NDArray[np.float64], size: float) -> NDArray[np.bool_]:
        """``(S, K)``: whether segment ``k`` meets the strip ray ``s`` sweeps from the
        square ``[lo, lo + size]²`` (grown by the margin)."""
        half = 0.5 * size + self.margin
        cx, cy = float(lo[0]) + 0.5 * size, float(lo[1]) + 0.5 * size
        (x_lo, x_hi), (y_lo, y_hi) = self._x, self._y
        ok = (x_hi >= cx - half + self._ray_x[0]) & (x_lo <= cx + half + self._ray_x[1])
        ok &= (y_hi >= cy - half + self._ray_y[0]) & (y_lo <= cy + half + self._ray_y[1])
        ux, uy = self._u
        cn = -uy * cx + ux * cy  # (S, 1)
        hn = half * self._n_half
        ok &= (self._n[1] >= cn - hn) & (self._n[0] <= cn + hn)
        d = self._pw - (self._w[0] * cx + self._w[1] * cy)  # (K,)
        hw = half * self._w_half
        ok &= (d + hw >= self._ray_w[0]) & (d - hw <= self._ray_w[1])
        return ok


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
    square can reach within ``reach``.
    """
    return StripIndex(directions, segments, reach, margin).candidates(lo, size)


MAX_STRIP_INDEX_TERMS = 2_000_000
"""Most ``(ray, segment)`` pairs whose cell-independent strip terms a ``RayCaster`` keeps
(six float64 arrays of that size: about 100 MB); past it they are recomputed per cell."""


class RayCaster:
    """``cast_rays`` for one world and one fixed ray fan, with culling.

    Args:
        width, height: the arena ``[0, width] × [0, height]``; its boundary is a wall.
        circles: ``(M, 3)`` discs.
        segments: ``(K, 4)`` further wall segments (not the arena boundary).
        directions: ``(S, 2)`` unit rays.
        max_range: maximum hit distance.
        cell: size of the culling grid's cells (m).
        wall_cell: size of the wall-segment grid's cells (m).
    """

    def __init__(
        self,
        width: float,
        height: float,
        circles: NDArray[np.float64],
        segments: NDArray[np.float64],
        directions: NDArray[np.float64],
        max_range: float,
        cell: float = 1.0,
        wall_cell: float = 1.0,
    ) -> None:
        self.width, self.height = width, height
        self.circles = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
        self.segments = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
        self.directions = np.ascontiguousarray(directions, dtype=np.float64)
        self.max_range = float(max_range)
        self.cell = cell
        self._cache: dict[tuple[int, int], tuple[NDArray[np.float64], ...]] = {}
        self.wall_cell = wall_cell
        self._walls: dict[tuple[int, int], tuple[NDArray[np.float64], ...]] = {}
        self._wall_bytes = 0
        # The reference kernel's origin-independent terms, computed as it computes them
        # (e = end - start), as columns with a zero-length pad segment at index K.
        self._strips = (
            StripIndex(self.directions, self.segments, self.max_range)
            if self.directions.shape[0] * self.segments.shape[0] <= MAX_STRIP_INDEX_TERMS
            else None
        )
        p = self.segments[:, :2]
        e = self.segments[:, 2:] - p
        self._seg_columns = tuple(
            np.append(col, 0.0) for col in (p[:, 0], p[:, 1], e[:, 0], e[:, 1])
        )
        # The arena's walls in closed form: along a ray with ux >= 0 the box is left
        # through x = width after (width - ox) / ux, otherwise through x = 0 after
        # (0 - ox) / ux; a ray parallel to an axis never leaves through that pair
        # (a huge finite inverse keeps the products free of inf · 0).
        ux, uy = self.directions[:, 0], self.directions[:, 1]
        big = 1e300
        with np.errstate(divide="ignore", over="ignore"):
            self._inv_ux = np.where(np.abs(ux) > 1e-12, 1.0 / ux, big)
            self._inv_uy = np.where(np.abs(uy) > 1e-12, 1.0 / uy, big)
        self._exit_x = np.where(self._inv_ux > 0.0, width, 0.0)
        self._exit_y = np.where(self._inv_uy > 0.0, height, 0.0)

    def _candidates(self, origin: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Circles that can be within range from the origin's grid cell, with the
        origin-independent parts of the ray/circle equations precomputed:
        ``U·C`` ``(S, M)``, ``|C|² − r²`` ``(M,)`` and ``C`` ``(M, 2)``."""
        key = (int(origin[0] // self.cell), int(origin[1] // self.cell))
        found = self._cache.get(key)
        if found is None:
            centre = (np.array(key, dtype=np.float64) + 0.5) * self.cell
            reach = self.max_range + self.cell * np.sqrt(0.5)
            gap = np.hypot(*(self.circles[:, :2] - centre).T) - self.circles[:, 2]
            near = np.ascontiguousarray(self.circles[gap <= reach])
            xy = np.ascontiguousarray(near[:, :2])
            found = (self.directions @ xy.T, (xy * xy).sum(axis=1) - near[:, 2] ** 2, xy)
            self._cache[key] = found
        return found

    def _wall_candidates(self, origin: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """For the origin's wall-grid cell: ``(S, C)`` start points ``px, py``, edges
        ``ex, ey``, ``cross(u, e)`` and whether that is usable (not parallel, not padding)
        for the segments each ray can reach from the cell (padded with zero-length edges)."""
        key = (int(origin[0] // self.wall_cell), int(origin[1] // self.wall_cell))
        found = self._walls.get(key)
        if found is None:
            lo = np.array(key, dtype=np.float64) * self.wall_cell
            strips = self._strips or StripIndex(self.directions, self.segments, self.max_range)
            near = strips.candidates(lo, self.wall_cell)
            # Each ray's candidates packed to the left of a (S, C) index array; the slots
            # after them point at a zero-length pad segment (index K), which never hits.
            slot = np.cumsum(near, axis=1) - 1
            width = int(slot[:, -1].max(initial=-1)) + 1
            index = np.full((near.shape[0], width), self.segments.shape[0], dtype=np.intp)
            rows, cols = np.nonzero(near)
            index[rows, slot[rows, cols]] = cols
            px, py, ex, ey = (np.take(a, index) for a in self._seg_columns)
            ux, uy = self.directions[:, 0:1], self.directions[:, 1:2]
            denom = ux * ey - uy * ex
            usable = np.abs(denom) > 1e-12  # the reference kernel's test, done once here
            # Unusable slots divide by 1 instead: no division warnings, and no errstate
            # context to enter on every cast (their results are discarded).
            found = (px, py, ex, ey, np.where(usable, denom, 1.0), usable)
            size = sum(a.nbytes for a in found)
            if self._wall_bytes + size > MAX_WALL_CACHE_BYTES:
                self._walls.clear()
                self._wall_bytes = 0
            self._walls[key] = found
            self._wall_bytes += size
        return found

    def _cast_walls(self, origin: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(S,)`` distance to the first wall segment along each ray, ``max_range`` if none
        is hit within it: ``_ray_segments`` over every segment, from the candidates."""
        px, py, ex, ey, denom, usable = self._wall_candidates(origin)
        if px.shape[1] == 0:
            return np.full(self.directions.shape[0], self.max_range)
        ux, uy = self.directions[:, 0:1], self.directions[:, 1:2]
        po_x, po_y = px - origin[0], py - origin[1]
        t = (po_x * ey - po_y * ex) / denom
        s = (po_x * uy - po_y * ux) / denom
        ok = usable & (t >= 0.0) & (s >= 0.0) & (s <= 1.0)
        return np.minimum(np.where(ok, t, self.max_range).min(axis=1), self.max_range)

    def cast(self, origin: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(S,)`` hit distances from ``origin``, as ``cast_rays`` over the whole world."""
        ox, oy = float(origin[0]), float(origin[1])
        tx = (self._exit_x - ox) * self._inv_ux
        ty = (self._exit_y - oy) * self._inv_uy
        best = np.minimum(np.minimum(tx, ty), self.max_range)
        if self.circles.shape[0]:
            uc, c0, xy = self._candidates(origin)
            if xy.shape[0]:
                # Expanded in the origin o: b = U·(C − o), c = |C − o|² − r².
                b = uc - (self.directions @ origin)[:, None]
                c = c0 - 2.0 * (xy @ origin) + (ox * ox + oy * oy)
                disc = b * b - c
                t = np.where((disc >= 0.0) & (b > 0.0), b - np.sqrt(np.abs(disc)), self.max_range)
                if c.min() < 0.0:  # inside a disc: reads 0
                    t[:, c < 0.0] = 0.0
                best = np.minimum(best, t.min(axis=1))
        if self.segments.shape[0]:
            best = np.minimum(best, self._cast_walls(origin))
        return best


def _cast_many(caster: RayCaster, origins: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack([caster.cast(o) for o in origins]) if len(origins) else np.zeros((0, caster.directions.shape[0]))


RayCaster.cast_many = _cast_many  # type: ignore[attr-defined]  # placeholder until the kernel lands
