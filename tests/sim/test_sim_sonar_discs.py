"""The ray caster's disc tables: each ray of a cell tests only the discs in the strip it
sweeps, nearest bound first, and stops early; a pruned disc is never one that could have
been the nearest. Checked against the kernel as it was before the pruning (every disc
within range of the cell, every ray), transcribed below, bit for bit, in dense worlds of
mixed radii, from origins inside discs, on their edges, on cell edges and off the grid;
and each table against the geometry it promises."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sins.sim.sonar as sonar
from sins.sim.sonar import RayCaster, _ray_segments, cast_rays, ring_directions

NO_SEGMENTS = np.empty((0, 4))
RING = ring_directions(24)[1]
REFERENCE_ATOL = 1e-9
"""As in ``test_sim_sonar``: ``cast_rays``' matrix products round differently."""


def all_discs_cast(origin, dirs, circles, segments, width, height, max_range):
    """``(S,)``: the kernel before the disc pruning, step for step, as elementwise numpy (no
    matrix product): the arena in closed form; then every disc along every ray, a disc
    holding the origin (c < 0) passed over; then every segment; then 0 wherever positive
    if a disc holds the origin. Each ``row = t if t < row else row`` as ``np.where``."""
    ox, oy = float(origin[0]), float(origin[1])
    ux, uy = dirs[:, 0], dirs[:, 1]
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        inv_ux = np.where(np.abs(ux) > 1e-12, 1.0 / ux, 1e300)
        inv_uy = np.where(np.abs(uy) > 1e-12, 1.0 / uy, 1e300)
        tx = (np.where(inv_ux > 0.0, width, 0.0) - ox) * inv_ux
        ty = (np.where(inv_uy > 0.0, height, 0.0) - oy) * inv_uy
        t = np.where(tx < ty, tx, ty)
        row = np.where(t < max_range, t, max_range)
        inside = False
        if circles.shape[0]:
            dx, dy, r = circles[:, 0] - ox, circles[:, 1] - oy, circles[:, 2]
            c = dx * dx + dy * dy - r * r  # (M,)
            proj = ux[:, None] * dx + uy[:, None] * dy  # (S, M)
            disc = proj * proj - c
            hits = np.where((disc >= 0.0) & (proj > 0.0), proj - np.sqrt(np.abs(disc)), max_range)
            for k in range(circles.shape[0]):
                if c[k] < 0.0:
                    inside = True
                    continue
                row = np.where(hits[:, k] < row, hits[:, k], row)
        if segments.shape[0]:
            walls = _ray_segments(np.array([ox, oy]), dirs, segments, max_range)
            row = np.where(walls < row, walls, row)
    return np.where(0.0 < row, 0.0, row) if inside else row


def dense_world(rng: np.random.Generator, n_max: int = 400):
    """An arena of up to ``n_max`` discs, radii spread over 0.01–3 m (log-uniform), some
    overlapping, a few touching the boundary; and a few wall segments."""
    width, height = rng.uniform(2.0, 25.0, size=2)
    n = int(rng.integers(1, n_max))
    r = np.exp(rng.uniform(math.log(0.01), math.log(3.0), n))
    circles = np.column_stack([rng.uniform(0, width, n), rng.uniform(0, height, n), r])
    k = int(rng.integers(0, 4))
    segs = np.hstack([rng.uniform(0, width, (k, 1)), rng.uniform(0, height, (k, 1)),
                      rng.uniform(0, width, (k, 1)), rng.uniform(0, height, (k, 1))])  # fmt: skip
    return width, height, circles, segs


def awkward_origins(rng, width, height, circles, cell, n):
    """Random origins, and origins at disc centres, just inside, on and just outside disc
    edges, on the disc grid's lines and corners, on the arena's edges, just past them
    (still on the grid) and off the grid."""
    points = [rng.uniform([0.0, 0.0], [width, height], (n, 2))]
    pick = circles[rng.integers(0, circles.shape[0], 12)]
    angle = rng.uniform(0, 2 * math.pi, 12)
    edge = np.column_stack([np.cos(angle), np.sin(angle)])
    points.append(pick[:4, :2])
    for scale in (1.0 - 1e-9, 1.0, 1.0 + 1e-12, 1.0 + 1e-9):
        points.append(pick[:, :2] + edge * (pick[:, 2:3] * scale))
    lines = rng.uniform([0.0, 0.0], [width, height], (8, 2))
    lines[:4, 0] = np.floor(lines[:4, 0] / cell) * cell
    lines[4:, 1] = np.floor(lines[4:, 1] / cell) * cell
    corners = np.floor(rng.uniform([0.0, 0.0], [width, height], (4, 2)) / cell) * cell
    points += [lines, corners, np.array([[0.0, 0.5 * height], [width, height], [width, 0.0]])]
    points.append(np.array([[width + 0.3 * cell, 0.5 * height], [0.5 * width, height + 1e-9]]))
    points.append(np.array([[-0.5, 1.0], [width + 2 * cell + 1, 1.0], [1.0, -3.0], [1e3, -1e3]]))
    return np.vstack(points)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.sampled_from([8, 24, 37]),
    heading=st.floats(0.0, 2 * math.pi),
    max_range=st.floats(0.3, 12.0),
    cell=st.floats(0.1, 3.0),
)
def test_pruned_discs_change_no_bit_of_any_range(seed, count, heading, max_range, cell):
    """Each origin's ranges, cast in one batch, are the all-discs kernel's bit for bit,
    and ``cast_rays``' to rounding; so are they from a coarser and a finer grid."""
    rng = np.random.default_rng(seed)
    width, height, circles, segs = dense_world(rng)
    _, dirs = ring_directions(count, heading)
    origins = awkward_origins(rng, width, height, circles, cell, 40)
    got = RayCaster(width, height, circles, segs, dirs, max_range, cell=cell).cast_many(origins)
    arena = np.array([[0, 0, width, 0], [width, 0, width, height],
                      [width, height, 0, height], [0, height, 0, 0]], dtype=float)  # fmt: skip
    for origin, row in zip(origins, got, strict=True):
        want = all_discs_cast(origin, dirs, circles, segs, width, height, max_range)
        np.testing.assert_array_equal(row, want, err_msg=f"origin {origin.tolist()}")
        inside_arena = 0.0 < origin[0] < width and 0.0 < origin[1] < height
        if inside_arena:  # (on or past its boundary the closed form and a segment differ)
            expected = cast_rays(origin, dirs, circles, np.vstack([arena, segs]), max_range)
            np.testing.assert_allclose(row, expected, rtol=0, atol=REFERENCE_ATOL)
    for other in (0.5 * cell, 2.5 * cell):
        caster = RayCaster(width, height, circles, segs, dirs, max_range, cell=other)
        np.testing.assert_array_equal(caster.cast_many(origins), got)


def test_an_origin_inside_a_disc_reads_zero_on_every_ray_from_every_cell_size():
    """Inside a small disc in a crowd of large ones, at its centre and just inside its
    edge, whatever the cell: every ray reads 0; just outside, none does."""
    circles = np.array([[5.0, 5.0, 0.01], [6.0, 5.0, 0.9], [5.0, 6.2, 1.1], [3.9, 4.0, 0.8]])
    for cell in (0.05, 0.5, 1.0, 7.0):
        caster = RayCaster(10.0, 10.0, circles, NO_SEGMENTS, RING, 8.34, cell=cell)
        inner = caster.cast_many(np.array([[5.0, 5.0], [5.0 + 0.01 * (1 - 1e-9), 5.0]]))
        np.testing.assert_array_equal(inner, np.zeros((2, 24)))
        outer = caster.cast(np.array([5.0 - 0.01 * (1 + 1e-6), 5.0]))
        assert outer.min() > 0.0


def table_rays(caster: RayCaster, cell: int) -> list[np.ndarray]:
    """Each ray's candidates ``(C, 4)`` (``x, y, r, bound``) in the cell's ranks, checking
    that the padding (NaN discs, bound inf) only follows them."""
    (ranks,) = caster._disc_cell(cell)
    out = []
    for s in range(caster.directions.shape[0]):
        column = ranks[:, :, s]
        real = ~np.isnan(column[:, 0])
        n = int(real.sum())
        assert real[:n].all() and np.all(column[n:, 3] == np.inf)
        assert np.all(np.diff(column[:n, 3]) >= 0.0)  # nearest bound first
        out.append(column[:n])
    return out


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.sampled_from([8, 24]),
    max_range=st.floats(0.3, 12.0),
    cell=st.floats(0.1, 3.0),
)
def test_every_disc_a_ray_can_meet_from_the_cell_is_its_candidate(seed, count, max_range, cell):
    """From origins all over a cell (corners and edges included), each disc a ray meets
    within range is that ray's candidate, its bound at most the hit distance; a disc that
    holds an origin is every ray's, bound below 0."""
    rng = np.random.default_rng(seed)
    width, height, circles, _ = dense_world(rng)
    _, dirs = ring_directions(count, rng.uniform(0, 2 * math.pi))
    caster = RayCaster(width, height, circles, NO_SEGMENTS, dirs, max_range, cell=cell)
    size, nx, ny = caster._grids[0]
    for cell_id in rng.integers(0, int(nx * ny), 4):
        ix, iy = divmod(int(cell_id), int(ny))
        lo = np.array([ix, iy]) * size
        corners = lo + size * np.array([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0], [0, 0.5]])
        origins = np.vstack([corners, lo + size * rng.random((30, 2))])
        near = circles[np.hypot(*(circles[:, :2] - lo - 0.5 * size).T) < circles[:, 2] + size]
        if near.shape[0]:  # and some in the discs that overlap the cell
            origins = np.vstack([origins, np.clip(near[:, :2], lo, lo + size)])
        rays = table_rays(caster, int(cell_id))
        keys = [{(x, y, r): b for x, y, r, b in ray.tolist()} for ray in rays]
        for ox, oy in origins:
            dx, dy, r = circles[:, 0] - ox, circles[:, 1] - oy, circles[:, 2]
            c = dx * dx + dy * dy - r * r
            proj = dirs[:, 0:1] * dx + dirs[:, 1:2] * dy
            disc = proj * proj - c
            t = np.where((disc >= 0) & (proj > 0), proj - np.sqrt(np.abs(disc)), np.inf)
            for s, k in zip(*np.nonzero((t <= max_range) | (c < 0.0)), strict=True):
                bound = keys[s].get(tuple(circles[k].tolist()))
                assert bound is not None, (ox, oy, s, circles[k])
                assert bound <= (t[s, k] if c[k] >= 0.0 else 0.0), (ox, oy, s, circles[k])


def test_a_barn_like_world_is_the_all_discs_kernel_bit_for_bit():
    """Hundreds of 0.075 m posts in 8.5 × 17 m (a BARN world's density): rays through gaps
    have dozens of candidates and finish ray by ray."""
    rng = np.random.default_rng(7)
    circles = np.column_stack([rng.uniform(0, 8.5, 340), rng.uniform(0, 17, 340),
                               np.full(340, 0.075)])  # fmt: skip
    caster = RayCaster(8.5, 17.0, circles, NO_SEGMENTS, RING, 8.34)
    origins = awkward_origins(rng, 8.5, 17.0, circles, caster.cell, 300)
    for origin, row in zip(origins, caster.cast_many(origins), strict=True):
        want = all_discs_cast(origin, RING, circles, NO_SEGMENTS, 8.5, 17.0, 8.34)
        np.testing.assert_array_equal(row, want)


@pytest.mark.parametrize("budget", [1, 20_000])
def test_dropped_and_rebuilt_disc_cells_answer_the_same(monkeypatch, budget):
    """Under a budget of one cell or a few, cells (the table for origins off the grid too)
    are dropped and rebuilt mid-batch; the ranges are the all-discs kernel's whatever was
    cached."""
    rng = np.random.default_rng(3)
    width, height, circles, segs = dense_world(rng)
    origins = awkward_origins(rng, width, height, circles, 0.5, 200)
    monkeypatch.setattr(sonar, "MAX_CIRCLE_CACHE_BYTES", budget)
    caster = RayCaster(width, height, circles, segs, RING, 8.34)
    for part in np.array_split(origins, 5):
        for origin, row in zip(part, caster.cast_many(part), strict=True):
            want = all_discs_cast(origin, RING, circles, segs, width, height, 8.34)
            np.testing.assert_array_equal(row, want)
        built = int((caster._c_span[:, 1] >= 0).sum())  # the off-grid table counted
        assert caster.cache_bytes[0] <= budget or built == 1


def test_a_disc_holding_the_origin_is_found_by_the_rays_left_to_test_one_by_one():
    """Past the arena's corner (still on the grid) three quarters of the rays read below 0,
    so after the first rank the kernel goes on ray by ray; the disc holding the origin
    (a rank behind a larger disc over the cell) is found there, and the rays that read
    above 0 read 0."""
    circles = np.array([[10.2, 9.6, 0.5], [10.2, 10.2, 0.05]])
    caster = RayCaster(10.0, 10.0, circles, NO_SEGMENTS, RING, 8.34, cell=0.5)
    origin = np.array([10.2, 10.2])
    row = caster.cast(origin)
    want = all_discs_cast(origin, RING, circles, NO_SEGMENTS, 10.0, 10.0, 8.34)
    np.testing.assert_array_equal(row, want)
    assert (want == 0.0).sum() * sonar._RANK_RAYS < 24 and want.max() == 0.0
