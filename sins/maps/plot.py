"""An imported world drawn over the part of its map image it covers (``sins world show``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from numpy.typing import NDArray

from sins.errors import InputError
from sins.maps.ros import map_image_path, open_map_image
from sins.sim.world import World
from sins.viz.plots import GOAL_MARKER_RADIUS, axis_labels, save_figure


def map_image(world: World, world_file: Path) -> NDArray[np.uint8] | None:
    """The greyscale pixels ``(rows, cols)`` (image order: top row first) of the part of
    the map image ``world`` was imported from, or ``None`` when the map or its image can
    no longer be read or no longer has the size the world was cut from."""
    meta = world.map
    if meta is None:
        return None
    source = Path(meta.source)
    if not source.is_absolute():
        source = world_file.parent / source
    try:
        image = open_map_image(map_image_path(source))
    except InputError:
        return None
    try:
        grey = np.asarray(image.convert("L"), dtype=np.uint8)
    finally:
        image.close()
    c0, r0, cols, rows = meta.cells
    height = grey.shape[0]
    if c0 + cols > grey.shape[1] or r0 + rows > height:
        return None
    return grey[height - r0 - rows : height - r0, c0 : c0 + cols]


def plot_imported_world(world: World, world_file: Path, path: Path) -> bool:
    """Draw ``world`` over its map image to the PNG ``path``: the image in grey, the
    imported walls in blue, the start (green square) and goal (red circle). Returns
    whether the image could be drawn (without it, the walls alone are)."""
    if world.map is None:
        raise ValueError(f"{world.name} is not an imported map")
    meta = world.map
    pixels = map_image(world, world_file)
    aspect = world.height / world.width
    fig, ax = plt.subplots(figsize=(6.5, 6.5 * aspect + 0.8))
    if pixels is not None:
        ax.imshow(
            pixels,
            cmap="gray",
            vmin=0,
            vmax=255,
            extent=(0.0, world.width, 0.0, world.height),
            origin="upper",
            interpolation="nearest",
        )
    ax.add_patch(plt.Rectangle((0, 0), world.width, world.height, fill=False, lw=1.0, ec="black"))
    for line in world.walls:
        ax.plot(line[:, 0], line[:, 1], color="tab:blue", lw=0.8)
    ax.plot(*world.start, marker="s", color="tab:green", ms=9, ls="none")
    marker = min(GOAL_MARKER_RADIUS, 0.05 * max(world.width, world.height))
    ax.add_patch(Circle(tuple(world.goal), marker, fill=False, ec="tab:red", lw=2))
    ax.plot(*world.goal, marker="x", color="tab:red", ms=6, ls="none")
    margin = 0.02 * max(world.width, world.height)
    ax.set_xlim(-margin, world.width + margin)
    ax.set_ylim(-margin, world.height + margin)
    ax.set_aspect("equal")
    xlabel, ylabel = axis_labels(world)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    label = f"{world.name} (map {Path(meta.source).name}, {meta.resolution:g} m/cell)"
    title = " ".join(label.split())
    ax.set_title(title.replace("$", r"\$"))
    handles = [
        Line2D([], [], marker="s", color="tab:green", ls="none", ms=8),
        Line2D([], [], marker="o", mfc="none", mec="tab:red", ls="none", ms=9),
        Line2D([], [], color="tab:blue", lw=1.5),
    ]
    names = ["start", "goal", "walls (imported)"]
    if pixels is not None:
        handles.append(Line2D([], [], marker="s", color="0.5", ls="none", ms=8))
        names.append("map image")
    ax.legend(handles, names, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4,
              fontsize=8, frameon=False)
    save_figure(fig, path)
    return pixels is not None
