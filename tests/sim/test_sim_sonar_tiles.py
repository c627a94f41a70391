"""The ray caster's wall tables, built by compiled loops from each cell's tile, against the
numpy reference over every segment: the same pairs (ray, segment), the same bounds, in the
same order, bit for bit, whatever the tile size, the cell size and the tiles' budget."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sins.sim.sonar as sonar
from sins.maps.importer import import_map
from sins.maps.warehouse import WAREHOUSE_CORNER, save_map, warehouse_grid
from sins.sim.sonar import RayCaster, cast_rays, ring_directions, strip_candidates
from sins.sim.world import World

NO_CIRCLES = np.empty((0, 3))
RING = ring_directions(24)[1]


def reference_cell(caster: RayCaster, cell: int) -> tuple[np.ndarray, np.ndarray]:
    """A wall cell's table as numpy builds it from the strip test over every segment:
    pairs by ray then ascending bound (a stable sort), ``px, py, ex, ey, bound``."""
    size, _, ny = caster._grids[1]
    lo = np.array(divmod(cell, int(ny)), dtype=np.float64) * size
    dirs, segs = caster.directions, caster.segments
    near = strip_candidates(lo, size, dirs, segs, caster.max_range, sonar._STRIP_MARGIN)
    ray, seg = np.nonzero(near)
    ux, uy = dirs[ray, 0], dirs[ray, 1]
    x0, y0, x1, y1 = (segs[seg, k] for k in range(4))
    half = 0.5 * size + sonar._STRIP_MARGIN
    cx, cy = lo[0] + 0.5 * size, lo[1] + 0.5 * size
    near_end = np.minimum(ux * x0 + uy * y0, ux * x1 + uy * y1)
    bound = near_end - (ux * cx + uy * cy) - half * (np.abs(ux) + np.abs(uy))
    bound -= sonar._BOUND_MARGIN
    ex, ey = x1 - x0, y1 - y0
    bound = np.where(np.abs(ux * ey - uy * ex) >= sonar._NEAR_PARALLEL * np.hypot(ex, ey),
                     bound, -np.inf)  # fmt: skip
    order = np.lexsort((bound, ray))
    items = np.column_stack([x0, y0, ex, ey, bound])[order]
    span = np.zeros((1, dirs.shape[0], 2), dtype=np.intp)
    span[0, :, 1] = np.bincount(ray, minlength=dirs.shape[0])
    span[0, 1:, 0] = np.cumsum(span[0, :-1, 1])
    return items, span


def assert_tables_are_the_reference(caster: RayCaster, cells) -> None:
    for cell in cells:
        items, span = caster._wall_cell(int(cell))
        want_items, want_span = reference_cell(caster, int(cell))
        np.testing.assert_array_equal(items, want_items)
        np.testing.assert_array_equal(span, want_span)


def random_segments(rng: np.random.Generator, width: float, height: float) -> np.ndarray:
    n = int(rng.integers(1, 300))
    a = rng.uniform([0, 0], [width, height], (n, 2))
    step = rng.choice([0.05, 0.5, 5.0], n)[:, None] * rng.normal(size=(n, 2))
    kind = rng.integers(0, 4, n)
    step[kind == 1, 1] = 0.0  # horizontal, as imported walls are
    step[kind == 2, 0] = 0.0  # vertical
    step[kind == 3] = 0.0  # a point
    return np.hstack([a, np.clip(a + step, [0, 0], [width, height])])


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.sampled_from([8, 24, 37]),
    heading=st.floats(0.0, 2 * math.pi),
    max_range=st.floats(0.3, 12.0),
    wall_cell=st.floats(0.05, 3.0),
    tile=st.sampled_from([1, 2, 3, 8]),
)
def test_cell_tables_are_the_reference_on_random_segments(
    seed, count, heading, max_range, wall_cell, tile
):
    rng = np.random.default_rng(seed)
    width, height = rng.uniform(2.0, 20.0, size=2)
    segs = random_segments(rng, width, height)
    _, dirs = ring_directions(count, heading)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sonar, "WALL_TILE_CELLS", tile)
        mp.setattr(sonar, "EAGER_WALL_CELLS", 0)
        caster = RayCaster(width, height, NO_CIRCLES, segs, dirs, max_range, wall_cell=wall_cell)
        cells = int(caster._grids[1, 1] * caster._grids[1, 2])
        assert_tables_are_the_reference(caster, rng.choice(cells, min(cells, 40), replace=False))


@pytest.fixture(scope="module")
def warehouse(tmp_path_factory: pytest.TempPathFactory) -> World:
    directory = tmp_path_factory.mktemp("warehouse")
    blocked = warehouse_grid()
    path = save_map(blocked, directory / "warehouse.yaml", 0.05)
    rows, cols = blocked.shape
    c = WAREHOUSE_CORNER
    return import_map(path, (c, c), (cols * 0.05 - c, rows * 0.05 - c))


def test_cell_tables_are_the_reference_in_a_warehouse_map(warehouse: World) -> None:
    caster = RayCaster(warehouse.width, warehouse.height, NO_CIRCLES,
                       warehouse.segments()[4:], RING, 8.34)  # fmt: skip
    ny = int(caster._grids[1, 2])
    # Two whole tiles (every cell of them) and cells scattered over the map.
    tiles = [(ix, iy) for ix in range(16, 24) for iy in range(24, 32)]
    tiles += [(ix, iy) for ix in range(40, 48) for iy in range(0, 8)]
    scattered = np.random.default_rng(1).choice(caster._w_slot.shape[0] - 1, 60, replace=False)
    assert_tables_are_the_reference(caster, [ix * ny + iy for ix, iy in tiles])
    assert_tables_are_the_reference(caster, scattered)


def test_ranges_do_not_depend_on_the_tiles_or_their_budget(warehouse: World, monkeypatch):
    """One cell a tile, the default tiles, and a budget of a tile or two (tiles dropped
    and rebuilt as origins move on): the same bits, and the reference's to rounding."""
    segs = np.ascontiguousarray(warehouse.segments()[4:])
    origins = np.random.default_rng(2).uniform(0.5, [warehouse.width - 0.5,
                                                     warehouse.height - 0.5], (200, 2))  # fmt: skip

    def caster() -> RayCaster:
        return RayCaster(warehouse.width, warehouse.height, NO_CIRCLES, segs, RING, 8.34)

    default = caster()
    expected = default.cast_many(origins)
    monkeypatch.setattr(sonar, "WALL_TILE_CELLS", 1)
    np.testing.assert_array_equal(caster().cast_many(origins), expected)
    monkeypatch.setattr(sonar, "WALL_TILE_CELLS", 8)
    tile_bytes = max(t.nbytes for t in default._tiles.values())
    monkeypatch.setattr(sonar, "MAX_WALL_TILE_BYTES", 2 * tile_bytes)
    tight = caster()
    for part in np.array_split(np.arange(200), 20):
        np.testing.assert_array_equal(tight.cast_many(origins[part]), expected[part])
        assert tight._tile_bytes <= 2 * tile_bytes or len(tight._tiles) == 1
    assert len(default._tiles) > 2  # the budget did bind
    everything = warehouse.segments()
    for origin, row in zip(origins[:20], expected[:20], strict=True):
        np.testing.assert_allclose(row, cast_rays(origin, RING, NO_CIRCLES, everything, 8.34),
                                   rtol=0, atol=1e-9)  # fmt: skip


def test_the_table_kernels_compile_once(warehouse: World) -> None:
    caster = RayCaster(warehouse.width, warehouse.height, NO_CIRCLES,
                       warehouse.segments()[4:], RING, 8.34)  # fmt: skip
    caster.cast_many(np.array([[1.0, 1.0], [7.0, 10.0], [13.0, 20.0]]))
    assert len(sonar._tile_kernel.signatures) == 1
    assert len(sonar._cell_kernel.signatures) == 1
