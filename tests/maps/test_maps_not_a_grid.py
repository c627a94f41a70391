"""An image that is not an occupancy grid — a chart, a photograph — is refused with what
it is, not imported as walls (issue 31)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from sins.errors import InputError
from sins.maps.ros import read_map


def _map(tmp_path: Path, pixels: np.ndarray, mode: str = "trinary") -> Path:
    Image.fromarray(pixels).save(tmp_path / "map.png")
    (tmp_path / "map.yaml").write_text(
        f"image: map.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n"
    )
    return tmp_path / "map.yaml"


def test_three_grey_levels_are_a_map(tmp_path: Path) -> None:
    pixels = np.full((40, 40), 254, np.uint8)
    pixels[:5] = 0
    pixels[-5:] = 205
    assert read_map(_map(tmp_path, pixels)).values.shape == (40, 40)


def test_a_colour_picture_is_refused(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    pixels = np.full((40, 40, 3), 255, np.uint8)
    pixels[10:30, 10:30] = rng.integers(0, 255, (20, 20, 3), dtype=np.uint8)
    with pytest.raises(InputError, match=r"map.png: a colour image of \d+ shades, not an"):
        read_map(_map(tmp_path, pixels))
    few = np.full((40, 40, 3), 255, np.uint8)
    few[:10] = [255, 0, 0]  # a hand-painted map: a few colours read as shades, as nav2 does
    assert read_map(_map(tmp_path, few)).values.shape == (40, 40)


def test_a_grey_chart_is_refused_unless_read_as_graded(tmp_path: Path) -> None:
    gradient = np.tile(np.arange(256, dtype=np.uint8), (20, 1))
    with pytest.raises(InputError, match=r"an image of 256 shades, not an occupancy grid of three"):
        read_map(_map(tmp_path, gradient))
    assert read_map(_map(tmp_path, gradient, mode="scale")).values.shape == (20, 256)
