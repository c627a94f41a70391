"""AVOID-PAST, the fourth motor schema (not in the paper; Balch & Arkin 1993): the spatial
memory of where a robot has been, and the dead ends a learner keeps from trial to trial
(docs/design.md, *Traps*)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from sins.config import AvoidPastConfig

MAX_PAST_BYTES = 512 * 2**20
"""Most bytes of avoid-past memory one batch of robots may take."""


@numba.njit(cache=True)
def _past_kernel(
    grid: NDArray[np.float32],
    span: NDArray[np.int16],
    origin: NDArray[np.float64],
    fresh: NDArray[np.bool_],
    position: NDArray[np.float64],
    goal: NDArray[np.float64],
    live: NDArray[np.bool_],
    cell: float,
    radius: float,
    saturation: float,
    gain: float,
    goal_fade: float,
    dt: float,
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    side = grid.shape[1]
    reach = math.ceil(radius / cell)
    for i in range(grid.shape[0]):
        out[i, 0] = out[i, 1] = 0.0
        if not live[i]:
            continue
        px, py = position[i, 0], position[i, 1]
        if fresh[i]:
            grid[i, :, :] = np.float32(0.0)
            span[i, :, 0] = side
            span[i, :, 1] = -1
            origin[i, 0] = px - 0.5 * side * cell
            origin[i, 1] = py - 0.5 * side * cell
            fresh[i] = False
        ci = math.floor((px - origin[i, 0]) / cell)
        cj = math.floor((py - origin[i, 1]) / cell)
        x = y = 0.0
        for a in range(max(0, ci - reach), min(side, ci + reach + 1)):
            # Only the row's visited columns: the cells outside them hold no time.
            low, high = max(cj - reach, span[i, a, 0]), min(cj + reach, span[i, a, 1])
            if low > high:
                continue
            dx = px - (origin[i, 0] + (a + 0.5) * cell)
            for b in range(low, high + 1):
                t = np.float64(grid[i, a, b])
                if t == 0.0:
                    continue
                dy = py - (origin[i, 1] + (b + 0.5) * cell)
                d = math.sqrt(dx * dx + dy * dy)
                if d >= radius or d < 1e-9:
                    continue
                w = t * (1.0 - d / radius) / d
                x += w * dx
                y += w * dy
        norm = math.sqrt(x * x + y * y)
        if norm > 0.0:
            scale = gain / max(norm, saturation)
            if goal_fade > 0.0:
                gx, gy = goal[i, 0] - px, goal[i, 1] - py
                scale *= min(1.0, math.sqrt(gx * gx + gy * gy) / goal_fade)
            out[i, 0], out[i, 1] = x * scale, y * scale
        if 0 <= ci < side and 0 <= cj < side:
            grid[i, ci, cj] += np.float32(dt)
            span[i, ci, 0] = min(span[i, ci, 0], cj)
            span[i, ci, 1] = max(span[i, ci, 1], cj)


@dataclass
class DeadEnds:
    """What one learner's avoid-past memory keeps from trial to trial with
    ``navigator.avoid_past.keep: dead-ends`` (:class:`~sins.config.AvoidPastConfig`):
    the time spent off the route of its trials so far, cell by cell.

    At the end of a trial, the trial's route — its path with every loop cut out, in the
    order the cells were entered (:func:`route_cells`) — is wiped from the memory, and
    what remains is kept: time in the dead ends the robot entered and backed out of, and
    in the loops it drove. The next trial begins with it (:meth:`PastMemory.recall`), so
    it is pushed away from those places before it enters them. Cells are in the memory's
    grid, centred where the learner's first trial began (its odometry: trials must start
    from the same place). Empty (``origin`` ``None``) before the first trial ends."""

    origin: NDArray[np.float64] | None = None
    """``(2,)`` odometry of the grid's corner (m)."""
    cells: NDArray[np.int16] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int16))
    """``(m, 2)`` row and column of every cell holding time."""
    time: NDArray[np.float32] = field(default_factory=lambda: np.zeros(0, dtype=np.float32))
    """``(m,)`` seconds held in each."""
    learning: bool = True
    """Whether the end of a trial updates them (``False`` while the case library that
    holds them is frozen, SINS' ``learner.memory: frozen``; not stored)."""


@numba.njit(cache=True)
def _erase_loops(
    path: NDArray[np.float64],
    ox: float,
    oy: float,
    cell: float,
    side: int,
    out: NDArray[np.int64],
    where: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """Loop erasure of the cells ``path`` ``(rows, ≥2)`` goes through, on the grid of
    ``cell`` m cells with its corner at ``(ox, oy)``, into ``out`` as keys ``row · side +
    column``; returns how many. A point's cell is ``floor((x - ox) / cell)`` (off the
    grid: skipped). ``where`` ``(side²,)`` is scratch, all -1 on
    entry and left so (only the route's entries are touched)."""
    n = 0
    for k in range(path.shape[0]):
        fa = np.floor((path[k, 0] - ox) / cell)
        fb = np.floor((path[k, 1] - oy) / cell)
        if not (0.0 <= fa < side and 0.0 <= fb < side):  # off the grid (NaN too)
            continue
        key = int(fa) * side + int(fb)
        if n > 0 and out[n - 1] == key:
            continue
        at = where[key]
        if at >= 0:  # back on the route: the loop since it is cut out
            for q in range(at + 1, n):
                where[out[q]] = -1
            n = at + 1
        else:
            where[key] = n
            out[n] = key
            n += 1
    for k in range(n):
        where[out[k]] = -1
    return n


def _route_keys(
    path: NDArray[np.float64],
    origin: NDArray[np.float64],
    cell: float,
    side: int,
    where: NDArray[np.int64],
) -> NDArray[np.int64]:
    """:func:`route_cells` as keys ``row · side + column``, with ``where`` the scratch of
    :func:`_erase_loops`."""
    path = np.ascontiguousarray(path, dtype=np.float64)  # one signature: (rows, ≥2) C
    out = np.empty(path.shape[0], dtype=np.int64)
    n = _erase_loops(path, float(origin[0]), float(origin[1]), cell, side, out, where)
    return out[:n]


def route_cells(
    path: NDArray[np.float64], origin: NDArray[np.float64], cell: float, side: int
) -> NDArray[np.int64]:
    """The ``(m, 2)`` cells (row, column) of a ``side`` × ``side`` grid of ``cell`` m
    cells with its corner at ``origin`` that ``path`` ``(rows, 2)`` goes through once its
    loops are cut out (loop erasure: each time the path comes back to a cell on the route
    so far, the route since that cell is dropped). Points off the grid are skipped."""
    keys = _route_keys(path, origin, cell, side, np.full(side * side, -1, dtype=np.int64))
    return np.stack([keys // side, keys % side], axis=1)


@numba.njit(cache=True)
def _off_route(
    grid: NDArray[np.float32],
    span: NDArray[np.int16],
    route: NDArray[np.int64],
    wiped: NDArray[np.bool_],
) -> tuple[NDArray[np.int16], NDArray[np.float32]]:  # pragma: no cover - compiled
    """The cells of ``grid`` ``(side, side)`` holding time once the ``route``'s (keys
    ``row · side + column``) are wiped, in row-major order (``np.argwhere``'s), and their
    times: ``(m, 2)`` int16 and ``(m,)`` float32. Only each row's visited columns
    (``span``, :func:`_spans`) are read: the others hold no time. ``wiped``
    ``(side, side)`` is scratch, all ``False`` on entry and left so."""
    side = grid.shape[1]
    for key in route:
        wiped[key // side, key % side] = True
    m = 0
    for a in range(grid.shape[0]):
        for b in range(span[a, 0], span[a, 1] + 1):
            if grid[a, b] != np.float32(0.0) and not wiped[a, b]:
                m += 1
    cells = np.empty((m, 2), dtype=np.int16)
    time = np.empty(m, dtype=np.float32)
    k = 0
    for a in range(grid.shape[0]):
        for b in range(span[a, 0], span[a, 1] + 1):
            if grid[a, b] != np.float32(0.0) and not wiped[a, b]:
                cells[k, 0], cells[k, 1] = a, b
                time[k] = grid[a, b]
                k += 1
    for key in route:
        wiped[key // side, key % side] = False
    return cells, time


@numba.njit(cache=True)
def _spans(grid: NDArray[np.float32], span: NDArray[np.int16]) -> None:  # pragma: no cover
    """Each row's lowest and highest column holding time into ``span`` ``(side, 2)``
    (``(side, -1)`` for an empty row)."""
    side = grid.shape[1]
    for a in range(grid.shape[0]):
        low, high = side, -1
        for b in range(side):
            if grid[a, b] != np.float32(0.0):
                if high < 0:
                    low = b
                high = b
        span[a, 0], span[a, 1] = low, high


class PastMemory:
    """The AVOID-PAST schema's spatial memory for ``size`` robots (Balch & Arkin 1993;
    :class:`~sins.config.AvoidPastConfig`; not in the paper).

    Each robot remembers, per square cell of a grid centred where its trial began, the
    time it has spent there. Its vector points away from the time spent near it: the sum,
    over the cells within ``radius``, of each cell's time × ``(1 - d / radius)`` along the
    unit vector from the cell's centre to the robot; its length is ``gain`` × that sum's
    length / ``saturation``, at most ``gain``, and times ``d_goal / goal_fade`` nearer the
    goal than ``goal_fade`` (the goal is never the past). Positions are odometry, as the
    goal's direction is. A robot's memory is cleared when its trial begins (:meth:`reset`).
    """

    def __init__(self, config: AvoidPastConfig, size: int, dt: float) -> None:
        self.config, self.dt = config, dt
        side = config.side
        need = self.nbytes(config, size)
        if need > MAX_PAST_BYTES:
            raise ValueError(
                f"avoid-past memory for {size} robots of {side}×{side} cells needs "
                f"{need / 2**20:.0f} MiB; at most {MAX_PAST_BYTES // 2**20} MiB (fewer robots, "
                "a larger navigator.avoid_past.cell or a smaller extent)"
            )
        self.grid = np.zeros((size, side, side), dtype=np.float32)
        """``(size, side, side)`` seconds spent in each cell this trial."""
        self._span = np.empty((size, side, 2), dtype=np.int16)
        """``(size, side, 2)`` the lowest and highest column with time in each row (the
        kernel scans only those; empty rows hold ``(side, -1)``)."""
        self.origin = np.zeros((size, 2))
        self._fresh = np.ones(size, dtype=np.bool_)
        self.vector = np.zeros((size, 2))
        """``(size, 2)`` the schema's vectors at the last :meth:`advance` (units of v_max)."""
        self._where: NDArray[np.int64] | None = None
        """:meth:`keep`'s loop-erasure scratch (:func:`_erase_loops`), made at its first use."""
        self._wiped = np.zeros((0, 0), dtype=np.bool_)
        """:meth:`keep`'s route scratch (:func:`_off_route`), made with :attr:`_where`."""

    @staticmethod
    def nbytes(config: AvoidPastConfig, size: int) -> int:
        """Bytes of memory for ``size`` robots: 4 a cell (seconds, float32), and 4 a row
        (its lowest and highest visited column, int16: the kernel scans only those)."""
        side = config.side
        return size * side * (side + 1) * 4

    def reset(self, robot: int) -> None:
        """A new trial for ``robot``: its memory is cleared, and centred where its next
        :meth:`advance` finds it."""
        self._fresh[robot] = True

    def refresh(self, robot: int) -> None:
        """Re-read ``robot``'s visited columns from :attr:`grid` after writing it directly
        (:meth:`advance` keeps them itself)."""
        _spans(self.grid[robot], self._span[robot])

    def recall(self, robot: int, kept: DeadEnds) -> None:
        """Begin ``robot``'s trial (after :meth:`reset`) with what ``kept`` holds of its
        earlier trials, if anything (its first trial's memory begins empty)."""
        if kept.origin is None:
            return
        grid = self.grid[robot]
        grid[:] = 0.0
        grid[kept.cells[:, 0], kept.cells[:, 1]] = kept.time
        self.origin[robot] = kept.origin
        self._fresh[robot] = False
        self.refresh(robot)

    def keep(self, robot: int, path: NDArray[np.float64], kept: DeadEnds) -> None:
        """End ``robot``'s trial: keep in ``kept`` the memory off the trial's route (the
        ``(rows, ≥2)`` odometry ``path`` with its loops cut out, :func:`route_cells`)."""
        if self._fresh[robot] or not kept.learning:  # never stepped, or frozen
            return
        side = self.grid.shape[1]
        if self._where is None:
            self._where = np.full(side * side, -1, dtype=np.int64)
            self._wiped = np.zeros((side, side), dtype=np.bool_)
        route = _route_keys(path, self.origin[robot], self.config.cell, side, self._where)
        kept.origin = self.origin[robot].copy()
        kept.cells, kept.time = _off_route(self.grid[robot], self._span[robot], route,
                                           self._wiped)

    def advance(
        self, position: NDArray[np.float64], goal: NDArray[np.float64], live: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """One step of every live robot at ``position`` ``(size, ≥2)`` going to ``goal``
        ``(size, 2)`` (m): the vectors from the memory so far (:attr:`vector`), then this
        step's time added to it."""
        c = self.config
        _past_kernel(
            self.grid,
            self._span,
            self.origin,
            self._fresh,
            np.ascontiguousarray(position, dtype=np.float64),  # columns 0, 1 are read
            goal,
            live,
            c.cell,
            c.radius,
            c.saturation,
            c.gain,
            c.goal_fade,
            self.dt,
            self.vector,
        )
        return self.vector

