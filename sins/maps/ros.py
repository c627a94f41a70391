"""A ROS ``map_server`` map — a YAML file and its image — read as ``map_server`` reads it.

The YAML (``map_saver``'s output)::

    image: map.pgm                  # relative to the YAML file, or absolute
    resolution: 0.05                # m per pixel
    origin: [-10.0, -10.0, 0.0]     # x, y (m) of the image's bottom-left pixel, yaw (rad)
    negate: 0                       # 1: black is free, white is occupied
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary                   # or scale, raw (optional; trinary by default)

Each pixel becomes an occupancy value exactly as ROS 2's ``nav2_map_server``
(``map_io.cpp``, ``loadMapFromFile``) computes it: the mean of its R, G, B channels (and,
in trinary mode only, its alpha) as a shade in [0, 1]; ``occ = 1 − shade`` (``shade``
with ``negate``); trinary: ``occ > occupied_thresh`` → 100, ``occ < free_thresh`` → 0,
else −1 (unknown); scale: a pixel that is not opaque → −1, then the same thresholds with
the band between them graded ``rint((occ − free) / (occupied − free) · 100)``; raw:
``round(255 · shade)`` if it is in [0, 100], else −1 (negate does not apply). The image's
top row is the map's last row: row 0 of :attr:`OccupancyMap.values` is the bottom of
the image, at ``origin``.

A value then means what Nav2's static costmap layer makes of it with its defaults
(``lethal_threshold: 100``, ``trinary_costmap: true``): 100 is an obstacle, −1 is
unknown, anything else is free (:meth:`OccupancyMap.classes`).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from sins.config import parse_model, read_yaml
from sins.errors import InputError
from sins.fileio import check_regular_file

# Limits (docs/reliability.md, *Limits*): what a map may cost to read.
MAX_MAP_IMAGE_BYTES = 64 * 2**20
"""Largest map image file, bytes."""
MAX_MAP_PIXELS = 16_000_000
"""Most pixels of a map image (4000 × 4000, a gmapping map of its default size), checked
from the image's header before it is decoded."""
MIN_MAP_RESOLUTION = 0.001
"""Finest map resolution, m per pixel."""
MAX_MAP_RESOLUTION = 10.0
"""Coarsest map resolution, m per pixel."""
MAX_MAP_ORIGIN = 1e6
"""Largest ``|x|``, ``|y|`` of a map's origin, m."""
MAP_FORMATS = ("PNG", "PPM", "BMP", "JPEG")
"""Image formats a map may be in (Pillow's names; PPM covers PGM and PBM)."""

OCCUPIED = 100
FREE = 0
UNKNOWN = -1

MapMode = Literal["trinary", "scale", "raw"]


class _MapYaml(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    image: str = Field(min_length=1, max_length=4096)
    resolution: float = Field(ge=MIN_MAP_RESOLUTION, le=MAX_MAP_RESOLUTION)
    origin: tuple[float, float, float]
    negate: int = 0
    occupied_thresh: float = Field(ge=0.0, le=1.0)
    free_thresh: float = Field(ge=0.0, le=1.0)
    mode: MapMode = "trinary"

    @field_validator("negate", mode="before")
    @classmethod
    def _flag(cls, value: Any) -> int:
        # map_server reads negate as an int, or failing that as a bool
        if value in (0, 1) and not isinstance(value, float):
            return int(value)
        raise ValueError(f"must be 0 or 1 (or false, true), got {value!r}")

    @field_validator("origin")
    @classmethod
    def _origin(cls, origin: tuple[float, float, float]) -> tuple[float, float, float]:
        if max(abs(origin[0]), abs(origin[1])) > MAX_MAP_ORIGIN:
            raise ValueError(f"x and y must be within ±{MAX_MAP_ORIGIN:g} m, got {list(origin)}")
        if abs(origin[2]) > 1e-9:
            # A rotated map would make every wall oblique to the arena; nothing in sins
            # (nor much of ROS: the wiki says "many parts of the system currently ignore
            # yaw") handles it.
            raise ValueError(
                f"yaw {origin[2]:g} rad is not supported (sins imports unrotated maps only); "
                "rotate the image and set yaw to 0"
            )
        return origin

    @model_validator(mode="after")
    def _thresholds(self) -> _MapYaml:
        if not self.free_thresh < self.occupied_thresh:
            raise ValueError(
                f"free_thresh {self.free_thresh:g} must be below occupied_thresh "
                f"{self.occupied_thresh:g}"
            )
        return self


@dataclass(frozen=True)
class OccupancyMap:
    """A map as ``map_server`` serves it.

    Attributes:
        values: ``(rows, cols)`` int8 occupancy: 0 free … 100 occupied, −1 unknown; row 0
            is the bottom of the image (``nav_msgs/OccupancyGrid`` order).
        resolution: m per cell.
        origin: ``(x, y)`` of the bottom-left corner of cell ``(0, 0)`` in the map frame, m.
        negate, occupied_thresh, free_thresh, mode: the YAML's settings.
        source: the YAML file; image: the image file it names.
    """

    values: NDArray[np.int8]
    resolution: float
    origin: tuple[float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: MapMode
    source: Path
    image: Path

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.values.shape[0]), int(self.values.shape[1]))

    def classes(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(occupied, unknown)`` boolean ``(rows, cols)`` masks; a cell in neither is free."""
        return self.values == OCCUPIED, self.values == UNKNOWN


def open_map_image(path: Path) -> Any:
    """The decoded Pillow image at ``path``, bounded before decoding: the file's size, its
    format, and its pixel count from the header."""
    from PIL import Image, UnidentifiedImageError

    check_regular_file(path, "a map image", MAX_MAP_IMAGE_BYTES)
    with warnings.catch_warnings():
        # Pillow warns (and past twice its own limit, raises) on huge images; both are
        # refusals here, whatever Image.MAX_IMAGE_PIXELS another caller may have set.
        warnings.simplefilter("error", Image.DecompressionBombWarning)
        try:
            image = Image.open(path, formats=MAP_FORMATS)  # lazy: reads the header only
        except (Image.DecompressionBombError, Image.DecompressionBombWarning):
            raise InputError(
                f"{path}: its header claims more pixels than the limit of {MAX_MAP_PIXELS:,} "
                "pixels (refused before decoding)"
            ) from None
        except UnidentifiedImageError:
            raise InputError(
                f"{path}: not an image sins can read (formats: {', '.join(MAP_FORMATS)})"
            ) from None
        except OSError as err:
            raise InputError(f"{path}: cannot read the image ({err})") from None
        try:
            cols, rows = image.size
            if cols < 1 or rows < 1 or cols * rows > MAX_MAP_PIXELS:
                raise InputError(
                    f"{path}: {cols} x {rows} pixels, more than the limit of "
                    f"{MAX_MAP_PIXELS:,} pixels (refused before decoding)"
                )
            if image.mode not in ("1", "L", "LA", "RGB", "RGBA"):
                raise InputError(
                    f"{path}: image mode {image.mode} is not greyscale or RGB(A) (8 bits per "
                    "channel); save the map as a greyscale or RGB image"
                )
            image.load()
        except InputError:
            image.close()
            raise
        except (OSError, ValueError, SyntaxError, Image.DecompressionBombWarning) as err:
            image.close()
            raise InputError(f"{path}: cannot decode the image ({err})") from None
    return image


ROWS_PER_CHUNK = 256
"""Image rows converted to occupancy at a time (bounds the float64 working arrays)."""


def _channels(image: Any) -> NDArray[np.uint8]:
    """The decoded pixels as uint8, ``(rows, cols)`` for 1/L, else ``(rows, cols, C)``."""
    if image.mode == "1":
        image = image.convert("L")
    return np.asarray(image, dtype=np.uint8)


def _pixels(
    a: NDArray[np.uint8], mode: str
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """``(rgb_sum, alpha)`` of pixels ``a`` in ``mode``: the sum of each pixel's R, G, B
    (0..765) and its alpha (0..255, 255 opaque), or ``None`` for an image without alpha."""
    f = a.astype(np.float64)
    if mode in ("1", "L"):
        return 3.0 * f, None
    if mode == "LA":
        return 3.0 * f[..., 0], f[..., 1]
    rgb = f[..., 0] + f[..., 1] + f[..., 2]
    return rgb, (f[..., 3] if mode == "RGBA" else None)


def occupancy_values(
    rgb_sum: NDArray[np.float64],
    alpha: NDArray[np.float64] | None,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    mode: MapMode,
) -> NDArray[np.int8]:
    """Pixel channels to ``map_server`` occupancy values (``(rows, cols)`` int8, image row
    order), as ``nav2_map_server``'s ``loadMapFromFile`` computes them (module docstring)."""
    if mode == "trinary" and alpha is not None:
        # nav2 averages alpha in with the colour channels in trinary mode ("to preserve
        # existing behaviour"): a transparent pixel reads darker.
        shade = (rgb_sum + alpha) / 4.0 / 255.0
    else:
        shade = rgb_sum / 3.0 / 255.0
    occ = shade if negate else 1.0 - shade
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        value = np.floor(shade * 255.0 + 0.5)  # std::round: halves away from zero
        ok = (value >= FREE) & (value <= OCCUPIED)
        out[ok] = value[ok].astype(np.int8)
        return out
    occupied = occ > occupied_thresh
    free = ~occupied & (occ < free_thresh)
    out[occupied] = OCCUPIED
    out[free] = FREE
    if mode == "scale":
        band = ~occupied & ~free
        graded = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        out[band] = graded[band].astype(np.int8)
        if alpha is not None:
            out[alpha != 255.0] = UNKNOWN
    return out


MAX_TRINARY_LEVELS = 64
"""Most shades an image read in ``trinary`` mode may hold: ``map_saver`` writes three
(free, unknown, occupied), a hand-drawn map a few; an image of dozens is a picture (a
chart, a photograph), whatever ``map_server`` would make of it."""


def not_an_occupancy_grid(pixels: NDArray[np.uint8], mode: str, map_mode: str) -> str | None:
    """Why the pixels of an image in ``mode`` are no occupancy grid (``None``: they may be
    one): read as ``trinary``, more shades (the mean of R, G, B, as ``map_server`` reads a
    pixel) than :data:`MAX_TRINARY_LEVELS`."""
    if map_mode != "trinary":
        return None
    if pixels.ndim == 3 and pixels.shape[2] >= 3:
        shades = pixels[..., :3].astype(np.uint16).sum(axis=2)
        kind = "a colour image of"
    else:
        shades = pixels if pixels.ndim == 2 else pixels[..., 0]
        kind = "an image of"
    levels = int(np.unique(shades).size)
    if levels <= MAX_TRINARY_LEVELS:
        return None
    return (
        f"{kind} {levels} shades, not an occupancy grid of three (free, unknown, occupied) "
        "as map_saver writes one; a graded map is read with mode: scale in its YAML"
    )


def _read_yaml(source: Path) -> tuple[_MapYaml, Path]:
    meta = parse_model(_MapYaml, read_yaml(source), str(source))
    image_path = Path(meta.image)
    if not image_path.is_absolute():
        image_path = source.parent / image_path
    return meta, image_path


def map_image_path(path: str | os.PathLike[str]) -> Path:
    """The image file a map's YAML names (checked as :func:`read_map` checks it)."""
    return _read_yaml(Path(path))[1]


def read_map(path: str | os.PathLike[str]) -> OccupancyMap:
    """Read a ``map_server`` map: its YAML, then the image it names (relative to the
    YAML's folder unless absolute).

    Raises ``InputError`` (one line) for a missing or malformed YAML, a key outside its
    range (resolution in [:data:`MIN_MAP_RESOLUTION`, :data:`MAX_MAP_RESOLUTION`] m,
    thresholds in [0, 1] with ``free_thresh < occupied_thresh``, yaw ≠ 0), and a missing,
    unreadable, oversized or non-greyscale/RGB(A) image.
    """
    source = Path(path)
    meta, image_path = _read_yaml(source)
    image = open_map_image(image_path)
    try:
        mode, pixels = image.mode, _channels(image)
    finally:
        image.close()
    why = not_an_occupancy_grid(pixels, mode, meta.mode)
    if why is not None:
        raise InputError(f"{image_path}: {why}")
    values = np.empty(pixels.shape[:2], dtype=np.int8)
    for r0 in range(0, pixels.shape[0], ROWS_PER_CHUNK):
        rgb_sum, alpha = _pixels(pixels[r0 : r0 + ROWS_PER_CHUNK], mode)
        values[r0 : r0 + ROWS_PER_CHUNK] = occupancy_values(
            rgb_sum, alpha, bool(meta.negate), meta.occupied_thresh, meta.free_thresh, meta.mode
        )
    grid = np.ascontiguousarray(values[::-1])
    grid.setflags(write=False)
    return OccupancyMap(
        values=grid,
        resolution=float(meta.resolution),
        origin=(float(meta.origin[0]), float(meta.origin[1])),
        negate=bool(meta.negate),
        occupied_thresh=float(meta.occupied_thresh),
        free_thresh=float(meta.free_thresh),
        mode=meta.mode,
        source=source,
        image=image_path,
    )
