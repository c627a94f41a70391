"""Synthetic occupancy-grid maps in the ``map_server`` format: a warehouse.

A lidar's map of a warehouse is mostly free aisles between rows of shelving, and a row
of shelving is what the scan saw of it at the sensor's height: the uprights and the
loads on the bottom beam, dashes with gaps too narrow for a robot, two faces to a row,
with speckle along every surface and ragged outer walls. Imported
(:mod:`sins.maps.geometry`), it is thousands of short wall segments: the costliest kind
of world for the sonar's tables and for pymunk. :func:`warehouse_grid` draws such a map at
random (the same seed, the same map), :func:`save_map` writes a grid as ``map_saver``
does, for :func:`sins.maps.importer.import_map` (``sins world import``);
``benchmarks/bench_sim.py`` (*A warehouse map*) times trials in one.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray
from scipy import ndimage

from sins.fileio import atomic_write_text

WAREHOUSE_SHAPE = (423, 286)
"""Rows and columns of the default warehouse: a real map's (21.15 × 14.3 m at 0.05 m)."""

WAREHOUSE_RESOLUTION = 0.05
"""m per cell of the default warehouse (``map_saver``'s usual resolution)."""

WAREHOUSE_CORNER = 1.0
"""The start and goal of a warehouse world: this far (m) from the bottom-left and the
top-right corners of the map, in the free aisles along its ends."""


def warehouse_grid(
    shape: tuple[int, int] = WAREHOUSE_SHAPE,
    resolution: float = WAREHOUSE_RESOLUTION,
    seed: int = 0,
) -> NDArray[np.bool_]:
    """``shape`` (rows, columns) blocked cells of a warehouse, row 0 at the bottom.

    Outer walls 0.1–0.2 m thick, ragged; rows of shelving along x, 1.05 m deep (two
    dashed faces) with 1.9 m aisles between them, from 2.5 m above the bottom wall to 2 m
    below the top one, cut by a 2 m cross aisle in the middle and stopping 1.5 m short of
    either side. A face is dashes 0.1–0.3 m long and one or two cells thick, 0.1–0.35 m
    apart (no robot passes). A speckle cell for every 400, each next to a surface. The
    points :data:`WAREHOUSE_CORNER` from the bottom-left and top-right corners are free
    and joined by the aisles for a robot up to 0.6 m across.
    """
    rows, cols = shape
    rng = np.random.default_rng(seed)

    def cells(metres: float) -> int:
        return max(1, round(metres / resolution))

    blocked = np.zeros(shape, dtype=bool)
    # The outer walls, in steps of three cells along each side.
    for side, length in enumerate((cols, cols, rows, rows)):
        thick = np.repeat(rng.integers(cells(0.1), cells(0.2) + 1, -(-length // 3)), 3)[:length]
        for k, t in enumerate(thick.tolist()):
            if side == 0:
                blocked[:t, k] = True
            elif side == 1:
                blocked[rows - t :, k] = True
            elif side == 2:
                blocked[k, :t] = True
            else:
                blocked[k, cols - t :] = True
    # The rows of shelving, each two dashed faces.
    depth, period = cells(1.05), cells(1.05) + cells(1.9)
    ends = cells(1.5)
    mid = (cols // 2 - cells(1.0), cols // 2 + cells(1.0))
    runs = ((ends, mid[0]), (mid[1], cols - ends))
    for y in range(cells(2.5), rows - cells(2.0) - depth, period):
        for face in (y, y + depth - 1):
            for x, stop in runs:
                while x < stop:
                    dash = int(rng.integers(cells(0.1), cells(0.3) + 1))
                    width = int(rng.integers(1, 3))
                    blocked[face : face + width, x : min(x + dash, stop)] = True
                    x += dash + int(rng.integers(cells(0.1), cells(0.35) + 1))
    # Speckle: free cells next to a surface, as a scan leaves them.
    near = np.flatnonzero(ndimage.binary_dilation(blocked, iterations=2) & ~blocked)
    blocked.flat[rng.choice(near, blocked.size // 400, replace=False)] = True
    return blocked


def save_map(
    blocked: NDArray[np.bool_],
    path: str | os.PathLike[str],
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
) -> Path:
    """Write ``blocked`` (row 0 at the bottom) as a ``map_server`` map: the YAML ``path``
    and beside it its image (``.pgm``: occupied black, free 254, as ``map_saver`` writes
    them), the map's bottom-left corner at ``origin`` (m). Returns ``path``."""
    from PIL import Image

    path = Path(path)
    image = path.with_suffix(".pgm")
    pixels = np.where(blocked[::-1], 0, 254).astype(np.uint8)  # the image's top row first
    Image.fromarray(pixels).save(image)
    doc = {
        "image": image.name,
        "resolution": float(resolution),
        "origin": [float(origin[0]), float(origin[1]), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False))
    return path
