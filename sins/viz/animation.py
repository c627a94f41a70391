"""An animated trial: the robot, its sonar echoes and the schema vectors.

``TraceRecorder`` is a step observer (composition: the agent loop knows nothing of
it); ``render_gif`` draws what it recorded, subsampled to at most ``max_frames``, and
reports each rendered frame to an optional ``progress`` callback.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle
from numpy.typing import NDArray
from PIL import Image

from sins.agent.body import Percept
from sins.agent.navigator import SchemaOutput
from sins.agent.params import SchemaParams
from sins.errors import InputError, param
from sins.fileio import atomic_write_bytes
from sins.sim.world import World
from sins.viz.plots import draw_world


class TraceRecorder:
    """Records every step: pose, echoes, schema vectors and parameters."""

    def __init__(self) -> None:
        self.poses: list[NDArray[np.float64]] = []
        self.ranges: list[NDArray[np.float64]] = []
        self.bearings: list[NDArray[np.float64]] = []
        self.vectors: list[NDArray[np.float64]] = []
        self.params: list[NDArray[np.float64]] = []
        self.times: list[float] = []

    def __call__(self, percept: Percept, params: SchemaParams, out: SchemaOutput) -> None:
        self.poses.append(percept.pose[:2].copy())
        self.ranges.append(percept.ranges.copy())
        self.bearings.append(np.asarray(percept.bearings))
        self.vectors.append(np.stack([out.avoid, out.goal, out.noise, out.past, out.velocity]))
        self.params.append(params.as_array())
        self.times.append(percept.time)

    def __len__(self) -> int:
        return len(self.poses)


ProgressCallback = Callable[[int, int], None]
"""``progress(done, total)``: called after each rendered frame (``1 ≤ done ≤ total``)."""

#: Length (m) of a unit schema vector in the drawing.
VECTOR_SCALE = 2.0
FPS = 15
DPI = 90
#: Font size (points) of the frame's title (time and gains) and key; at :data:`DPI`
#: it stays readable in a GIF viewed at its own size.
FONT = 11
#: Longer side of the drawn arena, inches; the figure is sized around it.
ARENA_INCHES = 6.0
#: Space (m) shown around the arena.
MARGIN = 0.3


@dataclass(frozen=True)
class _Layout:
    """Where the arena goes, in inches: the figure is exactly the arena (at its aspect
    ratio) plus the title above, the axis labels and the colour key below — no empty bands
    (a fixed layout: the frames are blitted, so it must not move between them)."""

    narrow: bool
    arena: tuple[float, float]
    left: float = 0.65
    right: float = 0.2
    bottom: float = 0.55

    @property
    def line(self) -> float:
        return FONT * 1.45 / 72.0

    @property
    def top(self) -> float:
        return (2 if self.narrow else 1) * self.line + 0.15

    @property
    def key(self) -> float:
        return (3 if self.narrow else 2) * self.line + 0.05

    @property
    def size(self) -> tuple[float, float]:
        aw, ah = self.arena
        return self.left + aw + self.right, self.key + self.bottom + ah + self.top

    def axes_rect(self) -> tuple[float, float, float, float]:
        """``[left, bottom, width, height]`` of the axes as fractions of the figure."""
        fw, fh = self.size
        aw, ah = self.arena
        return self.left / fw, (self.key + self.bottom) / fh, aw / fw, ah / fh


def _layout(world: World) -> _Layout:
    w, h = world.width + 2 * MARGIN, world.height + 2 * MARGIN
    scale = ARENA_INCHES / max(w, h)
    return _Layout(narrow=world.width < world.height, arena=(w * scale, h * scale))


def _title(t: float, gains: tuple[float, ...], sep: str) -> str:
    """A frame's title: the trial time and the four schema gains (paper 3.1)."""
    go, gg, gn, pn = gains
    return f"t = {t:.1f} s{sep}Go={go:.2f} Gg={gg:.2f} Gn={gn:.2f} Pn={pn:.0f}"


def _frame_image(canvas: FigureCanvasAgg) -> Image.Image:
    """The canvas as a palette image (one byte per pixel: what a GIF frame holds anyway)."""
    rgba = np.asarray(canvas.buffer_rgba())
    return Image.fromarray(rgba[..., :3]).quantize(colors=128, method=Image.Quantize.MEDIANCUT)


def render_gif(
    world: World,
    trace: TraceRecorder,
    path: Path,
    robot_radius: float,
    max_frames: int = 150,
    *,
    progress: ProgressCallback | None = None,
) -> None:
    """Write the recorded trial to an animated GIF at ``path`` (atomically).

    The world is drawn once; each frame redraws only the robot, trail, echoes and vectors
    (blitting) and is reduced to a palette image at once, so memory holds one RGBA canvas
    plus ``≤ max_frames`` one-byte-per-pixel frames. Schema vectors and sonar rays are
    clipped to the arena. ``progress(done, total)`` is called after every frame.
    """
    if path.suffix.lower() != ".gif":
        raise InputError(f"{param('animate')} {path}: the animation is written as a .gif file")
    if not len(trace):
        raise InputError("nothing to animate: the trial took no steps")
    frames = np.unique(np.linspace(0, len(trace) - 1, min(max_frames, len(trace))).astype(int))
    layout = _layout(world)
    fig = Figure(figsize=layout.size, dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes(layout.axes_rect())
    draw_world(ax, world)
    ax.set_xlim(-MARGIN, world.width + MARGIN)
    ax.set_ylim(-MARGIN, world.height + MARGIN)
    ax.tick_params(labelsize=FONT - 1)
    ax.xaxis.label.set_fontsize(FONT)
    ax.yaxis.label.set_fontsize(FONT)
    arena = Rectangle((0.0, 0.0), world.width, world.height, transform=ax.transData,
                      fill=False, visible=False)
    ax.add_patch(arena)
    poses = np.asarray(trace.poses)
    (trail,) = ax.plot([], [], color="tab:blue", lw=1, animated=True)
    body = Circle(tuple(poses[0]), robot_radius, color="tab:blue", alpha=0.6, animated=True)
    ax.add_patch(body)
    (rays,) = ax.plot([], [], color="tab:orange", lw=0.5, alpha=0.7, animated=True)
    colours = ("tab:red", "tab:green", "tab:purple", "tab:brown", "black")
    arrows = [ax.plot([], [], color=c, lw=2, animated=True)[0] for c in colours]
    for line in (rays, *arrows):
        line.set_clip_path(arena)
    # The colour key: a legend below the arena (the world's start/goal entries and these).
    key = [Line2D([], [], color=c, lw=2) for c in colours]
    key.append(Line2D([], [], color="tab:orange", lw=1))
    fig.legend(key, ["avoid", "goal", "noise", "avoid-past", "sum (heading)", "sonar"],
               loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=3 if layout.narrow else 6,
               fontsize=FONT - 1, frameon=False, handlelength=1.5, columnspacing=1.0,
               title="schema vectors", title_fontsize=FONT - 1)
    sep = "\n" if layout.narrow else "   "  # a narrow arena: time and gains on two lines
    label = ax.set_title(" ", fontsize=FONT)
    label.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images: list[Image.Image] = []
    for done, i in enumerate(frames, start=1):
        x, y = poses[i]
        body.center = (x, y)
        trail.set_data(poses[: i + 1, 0], poses[: i + 1, 1])
        r = trace.ranges[i] + robot_radius
        b = trace.bearings[i]
        xs = np.stack([np.full_like(r, x), x + r * np.cos(b), np.full_like(r, np.nan)], 1).ravel()
        ys = np.stack([np.full_like(r, y), y + r * np.sin(b), np.full_like(r, np.nan)], 1).ravel()
        rays.set_data(xs, ys)
        for line, vec in zip(arrows, trace.vectors[i], strict=True):
            line.set_data([x, x + VECTOR_SCALE * vec[0]], [y, y + VECTOR_SCALE * vec[1]])
        label.set_text(_title(trace.times[i], tuple(trace.params[i]), sep))
        canvas.restore_region(background)
        for artist in (trail, rays, body, *arrows):
            ax.draw_artist(artist)
        fig.draw_artist(label)
        images.append(_frame_image(canvas))
        if progress is not None:
            progress(done, len(frames))
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / FPS), loop=0)
    atomic_write_bytes(path, buf.getvalue())
