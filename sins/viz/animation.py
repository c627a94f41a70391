"""An animated trial: the robot, its sonar echoes and the three schema vectors.

``TraceRecorder`` is a step observer (composition: the agent loop knows nothing of
it); ``render_gif`` draws what it recorded, subsampled to at most ``max_frames``, and
reports each rendered frame to an optional ``progress`` callback.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from numpy.typing import NDArray
from PIL import Image

from sins.body import Percept
from sins.errors import InputError, param
from sins.fileio import atomic_write_bytes
from sins.navigator import SchemaOutput
from sins.params import SchemaParams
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
        self.vectors.append(np.stack([out.avoid, out.goal, out.noise, out.velocity]))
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
    fig = Figure(figsize=(6, 6 * world.height / world.width + 0.9), dpi=DPI,
                 layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_world(ax, world)
    arena = Rectangle((0.0, 0.0), world.width, world.height, transform=ax.transData,
                      fill=False, visible=False)
    ax.add_patch(arena)
    fig.suptitle("red avoid · green goal · purple noise · black sum (schema vectors)",
                 fontsize=8)
    poses = np.asarray(trace.poses)
    (trail,) = ax.plot([], [], color="tab:blue", lw=1, animated=True)
    body = Circle(tuple(poses[0]), robot_radius, color="tab:blue", alpha=0.6, animated=True)
    ax.add_patch(body)
    (rays,) = ax.plot([], [], color="tab:orange", lw=0.5, alpha=0.7, animated=True)
    colours = ("tab:red", "tab:green", "tab:purple", "black")
    arrows = [ax.plot([], [], color=c, lw=2, animated=True)[0] for c in colours]
    for line in (rays, *arrows):
        line.set_clip_path(arena)
    label = ax.set_title(" ", fontsize=8)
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
        go, gg, gn, pn = trace.params[i]
        label.set_text(f"t = {trace.times[i]:.1f} s   Go={go:.2f} Gg={gg:.2f} Gn={gn:.2f} "
                       f"Pn={pn:.0f}")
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
