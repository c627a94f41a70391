"""Figures of robot trials from odometry: one path per trial, and the study-3 summary.

Paths are drawn in the robot's start frame (+x ahead, +y left, metres) with the start,
the goal and its tolerance circle (paper Fig. 10); the summary adds time and virtual
collisions per trial (paper Fig. 9). A real robot has no map, so its figures say "no
map"; when the room is known (the emulator's, :class:`RoomMap`) its walls and obstacles
are drawn in the same frame. Path panels keep the room's aspect ratio. PNG via
matplotlib's Agg backend, written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from sins.robot.emuworld import EmuWorld
from sins.viz.plots import save_figure, set_trial_ticks

LEGEND_TRIALS = 8
"""Up to this many paths are named in a legend; more are coloured by a trial colour bar."""
PANEL_HEIGHT = 6.0
"""Height of a path panel, inches; its width follows the room's aspect ratio."""


@dataclass(frozen=True)
class RoomMap:
    """A room's walls and obstacles in the robot's start frame, metres.

    Attributes:
        segments: ``(K, 4)`` wall segments ``x0, y0, x1, y1``.
        circles: ``(M, 3)`` obstacles ``x, y, r``.
        source: what the map is (shown in titles), e.g. ``"emulator's room"``.
    """

    segments: NDArray[np.float64] = field(repr=False)
    circles: NDArray[np.float64] = field(repr=False)
    source: str = "emulator's room"

    @classmethod
    def from_emu_world(cls, room: EmuWorld, source: str = "emulator's room") -> RoomMap:
        """``room`` (world frame) moved into the frame of a robot put on its start, facing
        its start heading: the frame odometry reports."""
        c, s = math.cos(room.start_heading), math.sin(room.start_heading)
        rot = np.array([[c, s], [-s, c]])  # world → start frame
        origin = np.asarray(room.start, dtype=np.float64)

        def move(xy: NDArray[np.float64]) -> NDArray[np.float64]:
            return (xy.reshape(-1, 2) - origin) @ rot.T

        segs = room.segments()
        moved = np.hstack([move(segs[:, :2]), move(segs[:, 2:])]).reshape(-1, 4)
        circles = np.asarray(room.obstacles, dtype=np.float64).reshape(-1, 3)
        circles = np.hstack([move(circles[:, :2]), circles[:, 2:]]).reshape(-1, 3)
        return cls(moved, circles, source)

    def points(self) -> NDArray[np.float64]:
        """``(N, 2)``: every wall end and the bounding box corners of every obstacle."""
        ends = self.segments.reshape(-1, 2)
        c = self.circles
        boxes = np.vstack([c[:, :2] - c[:, 2:3], c[:, :2] + c[:, 2:3]]) if len(c) else ends[:0]
        return np.vstack([ends, boxes])


def _draw_room(ax: Axes, room: RoomMap | None) -> None:
    if room is None:
        return
    for x0, y0, x1, y1 in room.segments:
        ax.plot([x0, x1], [y0, y1], color="black", lw=2.5, solid_capstyle="butt")
    for x, y, r in room.circles:
        ax.add_patch(Circle((float(x), float(y)), float(r), color="0.25"))


def _draw_frame(ax: Axes, goal: NDArray[np.float64], tolerance: float) -> None:
    ax.plot(0.0, 0.0, marker="s", color="tab:green", ms=8, ls="none", label="start")
    ax.add_patch(
        Circle((float(goal[0]), float(goal[1])), tolerance, fill=False, ec="tab:red", lw=2)
    )
    ax.plot(
        float(goal[0]), float(goal[1]), marker="x", color="tab:red", ms=8, ls="none",
        label=f"goal (±{tolerance:g} m)",
    )
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m, start frame: +x ahead)")
    ax.set_ylabel("y (m, +y left)")
    ax.grid(alpha=0.3)


def _legend_beside(ax: Axes) -> None:
    """The legend right of the path panel, outside it: inside, wherever ``loc="best"`` put
    it, it hid a wall or an obstacle of the room (the figure grows to hold it)."""
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def _extent(
    points: Sequence[NDArray[np.float64]], margin: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    allp = np.concatenate([p.reshape(-1, 2) for p in points])
    return allp.min(axis=0) - margin, allp.max(axis=0) + margin


def _fit(ax: Axes, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
    ax.set_xlim(float(lo[0]), float(hi[0]))
    ax.set_ylim(float(lo[1]), float(hi[1]))


def _panel_width(lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """Inches of a path panel ``PANEL_HEIGHT`` high showing ``lo``..``hi`` at equal scale."""
    width, height = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    return float(np.clip(PANEL_HEIGHT * width / max(height, 1e-9), 3.0, 14.0))


def _map_note(room: RoomMap | None) -> str:
    return "no map: odometry only" if room is None else f"odometry over the {room.source}"


def _path_extent(
    paths: Sequence[NDArray[np.float64]],
    goal: NDArray[np.float64],
    tolerance: float,
    room: RoomMap | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    points = [*paths, np.zeros((1, 2)), goal.reshape(1, 2)]
    if room is not None:
        points.append(room.points())
    return _extent(points, margin=tolerance + 0.3 if room is None else 0.2)


def plot_trial_path(
    path_xy: NDArray[np.float64],
    goal: NDArray[np.float64],
    tolerance: float,
    out: Path,
    title: str,
    room: RoomMap | None = None,
) -> None:
    """One trial's odometry path ``(N, 2)`` (m, start frame) to a PNG, over ``room`` when
    it is known; the title gets "no map" otherwise."""
    lo, hi = _path_extent([path_xy], goal, tolerance, room)
    fig, ax = plt.subplots(figsize=(_panel_width(lo, hi) + 0.8, PANEL_HEIGHT))
    _draw_room(ax, room)
    _draw_frame(ax, goal, tolerance)
    if len(path_xy):
        ax.plot(path_xy[:, 0], path_xy[:, 1], color="tab:blue", lw=1.2, label="path")
    _fit(ax, lo, hi)
    _legend_beside(ax)
    ax.set_title(f"{title}\n({_map_note(room)})", fontsize=10)
    save_figure(fig, out)


def _trials_text(shown: Sequence[int], every: Sequence[int]) -> str:
    """``all 7 trials``, or which of them are drawn when some are not (e.g. earlier runs')."""
    if list(shown) == sorted(set(every)):
        return f"all {len(shown)} trial{'s' if len(shown) != 1 else ''}"
    if shown == list(range(shown[0], shown[-1] + 1)):
        which = f"trials {shown[0]}–{shown[-1]}" if len(shown) > 1 else f"trial {shown[0]}"
    else:
        which = "trials " + ", ".join(str(n) for n in shown)
    return f"{which} of {len(set(every))} (this run; earlier paths in paths/)"


def plot_study(
    paths: Mapping[int, NDArray[np.float64]],
    experiences: Sequence[int],
    times: Sequence[float],
    virtual_collisions: Sequence[int],
    goal: NDArray[np.float64],
    tolerance: float,
    out: Path,
    room: RoomMap | None = None,
) -> None:
    """The study-3 summary: every path in ``paths`` (keyed by experience; paper Fig. 10),
    over ``room`` when known, beside time and virtual collisions per trial (Fig. 9) for
    every trial in ``experiences``. The path panel keeps the room's aspect ratio; its
    title says which trials it draws when ``paths`` lacks some of ``experiences``."""
    shown = sorted(paths)
    lo, hi = _path_extent([paths[n] for n in shown], goal, tolerance, room)
    width = _panel_width(lo, hi)
    fig = plt.figure(figsize=(width + 6.5, PANEL_HEIGHT + 0.8), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[width, 5.0])
    ax = fig.add_subplot(grid[:, 0])
    _draw_room(ax, room)
    _draw_frame(ax, goal, tolerance)
    cmap = plt.get_cmap("viridis")
    first, last = (shown[0], shown[-1]) if shown else (1, 1)
    norm = Normalize(vmin=first, vmax=max(last, first + 1))
    for n in shown:
        p = paths[n]
        label = f"trial {n}" if len(shown) <= LEGEND_TRIALS else None
        ax.plot(p[:, 0], p[:, 1], color=cmap(norm(n)), lw=1.1, alpha=0.85, label=label)
    if len(shown) > LEGEND_TRIALS:
        # below the panel: its right side holds the legend
        bar = fig.colorbar(ScalarMappable(norm, cmap), ax=ax, shrink=0.8, aspect=40,
                           location="bottom")
        bar.set_label("trial (experience)")
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
    _fit(ax, lo, hi)
    _legend_beside(ax)
    what = _trials_text(shown, experiences) if shown else "no paths"
    ax.set_title(f"paths of {what}\n({_map_note(room)})", fontsize=10)
    x = np.asarray(experiences)
    for row, values, label, colour in (
        (0, times, "time (s)", "tab:blue"),
        (1, virtual_collisions, "virtual collisions", "tab:orange"),
    ):
        panel = fig.add_subplot(grid[row, 1])
        panel.plot(x, values, marker="o", color=colour)
        panel.set_xlabel("trial (experience)")
        panel.set_ylabel(label)
        panel.set_title(f"{label.split(' (')[0]} per trial")
        panel.grid(alpha=0.3)
        set_trial_ticks(panel.xaxis, list(experiences))
        if row == 1:  # a count: from 0, whole numbers even when every trial had the same
            panel.set_ylim(0, max(1.0, float(max(values, default=0))) * 1.1)
            panel.yaxis.set_major_locator(MaxNLocator(integer=True))
    save_figure(fig, out)
