"""The synthetic warehouse map (sins.maps.warehouse): the same seed, the same map; written
as map_server reads it; imported, thousands of short walls between free corners."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sins.maps.importer import import_map
from sins.maps.ros import FREE, OCCUPIED, read_map
from sins.maps.warehouse import (
    WAREHOUSE_CORNER,
    WAREHOUSE_RESOLUTION,
    WAREHOUSE_SHAPE,
    save_map,
    warehouse_grid,
)


def test_a_seed_is_a_map():
    a = warehouse_grid(seed=3)
    assert a.shape == WAREHOUSE_SHAPE and a.dtype == bool
    np.testing.assert_array_equal(a, warehouse_grid(seed=3))
    assert (a != warehouse_grid(seed=4)).any()
    assert 0.02 < a.mean() < 0.15  # mostly free aisles


def test_a_saved_map_reads_back_as_its_grid(tmp_path: Path):
    blocked = warehouse_grid((60, 90), 0.1, seed=1)
    path = save_map(blocked, tmp_path / "w.yaml", 0.1, origin=(-2.0, 3.5))
    occupancy = read_map(path)
    assert occupancy.resolution == 0.1 and occupancy.origin == (-2.0, 3.5)
    np.testing.assert_array_equal(occupancy.values, np.where(blocked, OCCUPIED, FREE))


def test_the_warehouse_imports_as_thousands_of_short_walls(tmp_path: Path):
    rows, cols = WAREHOUSE_SHAPE
    res, c = WAREHOUSE_RESOLUTION, WAREHOUSE_CORNER
    for seed in (0, 1):
        path = save_map(warehouse_grid(seed=seed), tmp_path / f"w{seed}.yaml", res)
        world = import_map(path, (c, c), (cols * res - c, rows * res - c), robot_radius=0.4)
        segments = world.segments()[4:]
        lengths = np.hypot(*(segments[:, 2:] - segments[:, :2]).T)
        assert len(segments) > 2000 and np.median(lengths) <= 0.1
        assert world.kind == "map" and 13.5 < world.width < 14.3 and 20.5 < world.height < 21.15
