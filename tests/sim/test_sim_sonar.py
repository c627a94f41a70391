"""Sonar ray casting against hand-computed hits; ``RayCaster`` (the compiled kernel, many
origins at once) against the reference and against a plain numpy transcription of its
arithmetic, bit for bit; batch-order independence; the lazily built, bounded tables."""

from __future__ import annotations

import functools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sins.sim.sonar as sonar
from sins.sim.sonar import (
    RayCaster,
    _ray_segments,
    cast_rays,
    ring_directions,
    strip_candidates,
)
from sins.sim.world import World, load_world

NO_SEGMENTS = np.empty((0, 4))
NO_CIRCLES = np.empty((0, 3))
ORIGIN = np.array([0.0, 0.0])


def unit(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), math.sin(a)]])


def hit(
    direction_deg: float, circles=NO_CIRCLES, segments=NO_SEGMENTS, origin=ORIGIN, max_range=50.0
):
    out = cast_rays(
        np.asarray(origin, dtype=float),
        unit(direction_deg),
        np.asarray(circles, dtype=float).reshape(-1, 3),
        np.asarray(segments, dtype=float).reshape(-1, 4),
        max_range,
    )
    assert out.shape == (1,)
    return float(out[0])


# ---------------------------------------------------------------- circles


def test_circle_straight_ahead_reads_distance_minus_radius():
    assert hit(0.0, [[5.0, 0.0, 1.0]]) == pytest.approx(4.0, abs=1e-12)
    # A 3-4-5 centre: d = 5, r = 1.5.
    assert hit(math.degrees(math.atan2(4, 3)), [[3.0, 4.0, 1.5]]) == pytest.approx(3.5, abs=1e-12)


def test_circle_off_axis_hit_at_the_chord_entry():
    # Ray along +x, circle at (4, 2) with r = 2.5: (x - 4)^2 + 4 = 6.25 -> x = 2.5.
    assert hit(0.0, [[4.0, 2.0, 2.5]]) == pytest.approx(2.5, abs=1e-12)


def test_tangent_ray_touches_and_a_slightly_farther_circle_is_missed():
    assert hit(0.0, [[5.0, 1.0, 1.0]]) == pytest.approx(5.0, abs=1e-9)
    assert hit(0.0, [[5.0, 1.0 + 1e-6, 1.0]]) == 50.0


def test_circle_behind_the_origin_is_not_hit():
    assert hit(0.0, [[-5.0, 0.0, 1.0]]) == 50.0
    # Behind and off to the side, still behind.
    assert hit(0.0, [[-3.0, 0.5, 1.0]]) == 50.0


def test_origin_inside_a_circle_reads_zero_in_every_direction():
    _, dirs = ring_directions(24)
    out = cast_rays(ORIGIN, dirs, np.array([[0.3, -0.2, 1.0]]), NO_SEGMENTS, 8.0)
    np.testing.assert_array_equal(out, np.zeros(24))


def test_nearest_of_several_circles_wins():
    circles = [[9.0, 0.0, 1.0], [4.0, 0.0, 0.5], [6.0, 0.0, 2.0]]
    assert hit(0.0, circles) == pytest.approx(3.5, abs=1e-12)


def test_max_range_caps_a_far_hit_and_a_miss():
    assert hit(0.0, [[20.0, 0.0, 1.0]], max_range=8.0) == 8.0
    assert hit(90.0, [[20.0, 0.0, 1.0]], max_range=8.0) == 8.0
    assert hit(0.0, [[8.5, 0.0, 1.0]], max_range=8.0) == pytest.approx(7.5)


# ---------------------------------------------------------------- segments


def test_segment_hit_at_a_computed_point():
    # Vertical segment x = 2 from y = -1 to y = 3; the 45° ray meets it at (2, 2).
    assert hit(45.0, segments=[[2.0, -1.0, 2.0, 3.0]]) == pytest.approx(2 * math.sqrt(2), abs=1e-12)
    # Oblique segment from (4, 0) to (0, 4) (the line x + y = 4): the 30° ray meets it at
    # t = 4 / (cos 30° + sin 30°).
    t = 4.0 / (math.cos(math.radians(30)) + math.sin(math.radians(30)))
    assert hit(30.0, segments=[[4.0, 0.0, 0.0, 4.0]]) == pytest.approx(t, abs=1e-12)


def test_segment_end_point_is_hit_and_just_past_it_is_missed():
    assert hit(45.0, segments=[[2.0, 0.0, 2.0, 2.0]]) == pytest.approx(2 * math.sqrt(2), abs=1e-9)
    assert hit(45.0, segments=[[2.0, 0.0, 2.0, 1.999]]) == 50.0


def test_ray_parallel_to_a_segment_misses():
    assert hit(0.0, segments=[[0.0, 1.0, 5.0, 1.0]]) == 50.0
    assert hit(45.0, segments=[[1.0, 0.0, 3.0, 2.0]]) == 50.0


def test_segment_behind_or_beside_the_ray_is_not_hit():
    assert hit(0.0, segments=[[-2.0, -1.0, -2.0, 1.0]]) == 50.0
    # x = 3 from y = -1 to 1; the 30° ray crosses x = 3 at y = 1.73.
    assert hit(30.0, segments=[[3.0, -1.0, 3.0, 1.0]]) == 50.0


def test_segment_max_range_cap_and_circle_segment_mix():
    assert hit(0.0, segments=[[10.0, -1.0, 10.0, 1.0]], max_range=8.0) == 8.0
    both = hit(0.0, circles=[[6.0, 0.0, 1.0]], segments=[[3.0, -1.0, 3.0, 1.0]])
    assert both == pytest.approx(3.0)


def test_arena_boundary_from_the_centre_of_a_square():
    # 10 x 10 arena, origin at the centre: 5 along the axes, 5 sqrt 2 along diagonals.
    segs = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
    bearings, dirs = ring_directions(8)
    out = cast_rays(np.array([5.0, 5.0]), dirs, NO_CIRCLES, segs, 50.0)
    expected = [5.0, 5 * math.sqrt(2)] * 4
    np.testing.assert_allclose(out, expected, atol=1e-9)
    assert bearings.shape == (8,)


# ---------------------------------------------------------------- ring_directions


def test_ring_of_24_sensors_every_15_degrees():
    bearings, dirs = ring_directions(24)
    assert bearings.shape == (24,) and dirs.shape == (24, 2)
    np.testing.assert_allclose(np.degrees(bearings), np.arange(24) * 15.0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(dirs[:, 0], dirs[:, 1]), 1.0, atol=1e-12)
    np.testing.assert_allclose(dirs[0], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(dirs[6], [0.0, 1.0], atol=1e-12)  # 90°
    np.testing.assert_allclose(dirs[12], [-1.0, 0.0], atol=1e-12)  # 180°


def test_ring_heading_offsets_every_sensor():
    bearings, dirs = ring_directions(4, heading=0.5)
    np.testing.assert_allclose(bearings, 0.5 + np.arange(4) * math.pi / 2)
    np.testing.assert_allclose(dirs[0], [math.cos(0.5), math.sin(0.5)])


# ---------------------------------------------------------------- RayCaster == cast_rays

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
RING = ring_directions(24)[1]
REFERENCE_ATOL = 1e-9
"""Against ``cast_rays``, whose matrix products round differently (by CPU): ~1e-15 in a
ray's projection, which the square root amplifies near a tangent (1.1e-12 seen at 9 m).
The exact check is against ``plain_cast``, bit for bit."""


def arena_segments(width: float, height: float) -> np.ndarray:
    return np.array(
        [
            [0, 0, width, 0],
            [width, 0, width, height],
            [width, height, 0, height],
            [0, height, 0, 0],
        ],
        dtype=float,
    )


def plain_cast(origin, dirs, circles, segments, width, height, max_range):
    """The kernel's arithmetic over every obstacle, as elementwise numpy (no matrix
    product): the arena in closed form, the plain ray–disc formula, ``_ray_segments``."""
    ox, oy = origin
    ux, uy = dirs[:, 0], dirs[:, 1]
    with np.errstate(divide="ignore", over="ignore"):
        inv_ux = np.where(np.abs(ux) > 1e-12, 1.0 / ux, 1e300)
        inv_uy = np.where(np.abs(uy) > 1e-12, 1.0 / uy, 1e300)
    tx = (np.where(inv_ux > 0.0, width, 0.0) - ox) * inv_ux
    ty = (np.where(inv_uy > 0.0, height, 0.0) - oy) * inv_uy
    best = np.minimum(np.minimum(tx, ty), max_range)
    if circles.shape[0]:
        dx, dy, r = circles[:, 0] - ox, circles[:, 1] - oy, circles[:, 2]
        c = dx * dx + dy * dy - r * r
        proj = ux[:, None] * dx + uy[:, None] * dy
        disc = proj * proj - c
        t = np.where((disc >= 0.0) & (proj > 0.0), proj - np.sqrt(np.abs(disc)), max_range)
        best = np.minimum(best, np.where(c < 0.0, 0.0, t).min(axis=1))
    if segments.shape[0]:
        best = np.minimum(best, _ray_segments(origin, dirs, segments, max_range))
    return best


def random_world(rng: np.random.Generator):
    width, height = rng.uniform(2.0, 25.0, size=2)
    n = int(rng.integers(0, 25))
    circles = np.column_stack(
        [rng.uniform(0, width, n), rng.uniform(0, height, n), rng.uniform(0.05, 2.0, n)]
    )
    walls = []
    for _ in range(int(rng.integers(0, 4))):
        k = int(rng.integers(2, 5))
        pts = np.column_stack([rng.uniform(0, width, k), rng.uniform(0, height, k)])
        walls.extend(np.hstack([pts[:-1], pts[1:]]).tolist())
    return width, height, circles, np.asarray(walls, dtype=float).reshape(-1, 4)


def awkward_origins(rng, width, height, circles, walls, n):
    """Random origins, and some inside discs, on segment ends, on grid lines."""
    points = [rng.uniform([1e-3, 1e-3], [width - 1e-3, height - 1e-3], (n, 2))]
    if circles.shape[0]:
        points.append(circles[rng.integers(0, circles.shape[0], 3), :2] + 0.01)
    if walls.shape[0]:
        points.append(walls[rng.integers(0, walls.shape[0], 3), :2])  # a segment's start
        points.append(walls[rng.integers(0, walls.shape[0], 3), 2:])  # and end
    points.append(np.maximum(np.floor(points[0][:3]), 1.0))  # whole metres: on grid lines
    # Inside the arena: on its boundary the closed form and a boundary segment differ.
    return np.clip(np.vstack(points), 1e-3, [width - 1e-3, height - 1e-3])


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.sampled_from([8, 24, 37]),
    heading=st.floats(0.0, 2 * math.pi),
    max_range=st.floats(0.3, 30.0),
    cell=st.floats(0.25, 4.0),
    wall_cell=st.floats(0.05, 3.0),
)
def test_raycaster_matches_cast_rays_over_the_whole_world(
    seed, count, heading, max_range, cell, wall_cell
):
    """To rounding against the reference, and bit for bit against the plain transcription
    of the kernel's arithmetic over every obstacle: the culling changes nothing."""
    rng = np.random.default_rng(seed)
    width, height, circles, walls = random_world(rng)
    _, dirs = ring_directions(count, heading)
    caster = RayCaster(
        width, height, circles, walls, dirs, max_range, cell=cell, wall_cell=wall_cell
    )
    everything = np.vstack([arena_segments(width, height), walls])
    origins = awkward_origins(rng, width, height, circles, walls, 25)
    got = caster.cast_many(origins)
    for origin, row in zip(origins, got, strict=True):
        expected = cast_rays(origin, dirs, circles, everything, max_range)
        np.testing.assert_allclose(row, expected, rtol=0, atol=REFERENCE_ATOL)
        plain = plain_cast(origin, dirs, circles, walls, width, height, max_range)
        np.testing.assert_array_equal(row, plain)


def test_raycaster_matches_cast_rays_on_a_grid_with_axis_aligned_rays():
    """Sweep a grid of origins (many cache cells, revisited) with the 24-ring, whose rays
    at 90° and 270° have an x component of ~1e-16, among axis-aligned walls."""
    rng = np.random.default_rng(5)
    width, height, circles, walls = random_world(rng)
    walls = np.vstack(
        [walls, [[0.5, 0.5, width - 0.5, height - 0.5]], [[1.0, 1.0, 1.0, 3.0]], [[2, 1, 4, 1]]]
    )
    caster = RayCaster(width, height, circles, walls, RING, 8.34, cell=1.0)
    everything = np.vstack([arena_segments(width, height), walls])
    for x in np.linspace(0.01, width - 0.01, 17):
        for y in np.linspace(0.01, height - 0.01, 13):
            origin = np.array([x, y])
            expected = cast_rays(origin, RING, circles, everything, 8.34)
            got = caster.cast(origin)
            np.testing.assert_allclose(got, expected, rtol=0, atol=REFERENCE_ATOL)
            plain = plain_cast(origin, RING, circles, walls, width, height, 8.34)
            np.testing.assert_array_equal(got, plain)


def free_points(world, rng, n, clearance):
    """``n`` random points at least ``clearance`` from every disc and the arena's edge."""
    points = rng.uniform(
        clearance, [world.width - clearance, world.height - clearance], (n * 20, 2)
    )
    if world.circles.shape[0]:
        gap = np.hypot(*(points[:, None, :] - world.circles[None, :, :2]).transpose(2, 0, 1))
        points = points[(gap - world.circles[None, :, 2]).min(axis=1) > clearance]
    return points[:n]


@pytest.mark.parametrize("name", ["clutter15.yaml", "turtlebot3.yaml"])
def test_raycaster_matches_cast_rays_in_the_shipped_worlds(name):
    world = load_world(WORLDS / name)
    rng = np.random.default_rng(11)
    walls = np.ascontiguousarray(world.segments()[4:])
    caster = RayCaster(world.width, world.height, world.circles, walls, RING, 8.34)
    origins = np.vstack([free_points(world, rng, 150, 0.34), rng.uniform(0, 1, (5, 2)) * 3])
    got = caster.cast_many(origins)
    assert (got < 8.34).mean() > 0.3  # obstacles are seen
    for origin, row in zip(origins, got, strict=True):
        expected = cast_rays(origin, RING, world.circles, world.segments(), 8.34)
        np.testing.assert_allclose(row, expected, rtol=0, atol=REFERENCE_ATOL)
        plain = plain_cast(origin, RING, world.circles, walls, world.width, world.height, 8.34)
        np.testing.assert_array_equal(row, plain)


def test_raycaster_without_circles_or_walls_is_the_box():
    _, dirs = ring_directions(4)
    caster = RayCaster(10.0, 6.0, NO_CIRCLES, NO_SEGMENTS, dirs, 50.0)
    np.testing.assert_allclose(caster.cast(np.array([2.0, 1.0])), [8.0, 5.0, 2.0, 1.0], atol=1e-12)
    capped = RayCaster(10.0, 6.0, NO_CIRCLES, NO_SEGMENTS, dirs, 3.0)
    np.testing.assert_allclose(capped.cast(np.array([2.0, 1.0])), [3.0, 3.0, 2.0, 1.0], atol=1e-12)


def test_an_origin_inside_a_disc_reads_zero_and_its_neighbour_does_not():
    caster = RayCaster(10.0, 10.0, np.array([[5.0, 5.0, 1.0]]), NO_SEGMENTS, RING, 8.34)
    got = caster.cast_many(np.array([[5.2, 4.9], [2.0, 5.0]]))
    np.testing.assert_array_equal(got[0], np.zeros(24))
    assert got[1][0] == pytest.approx(2.0, abs=1e-12) and got[1].min() > 0.0


def test_origins_off_the_grid_test_every_obstacle():
    """Outside the arena (or not finite) an origin falls back on every disc and segment,
    with the same arithmetic: the transcription's numbers (and no table is built)."""
    rng = np.random.default_rng(2)
    width, height, circles, walls = random_world(rng)
    walls = np.vstack([walls, [[1.0, 1.0, 3.0, 2.0]]])
    caster = RayCaster(width, height, circles, walls, RING, 8.34)
    built = caster.built_cells  # (a small world's wall cells are built when it is made)
    origins = np.array([[-0.5, 1.0], [width + 2.0, height / 2], [1.0, -3.0], [1e3, 1e3]])
    for origin, row in zip(origins, caster.cast_many(origins), strict=True):
        np.testing.assert_array_equal(
            row, plain_cast(origin, RING, circles, walls, width, height, 8.34)
        )
    assert caster.cast(np.array([np.nan, 1.0])).shape == (24,)  # read safely, meaningless
    assert caster.built_cells == built


# ---------------------------------------------------------------- batches


def clutter_caster() -> tuple[RayCaster, np.ndarray]:
    world = load_world(WORLDS / "clutter15.yaml")
    caster = RayCaster(world.width, world.height, world.circles, NO_SEGMENTS, RING, 8.34)
    return caster, free_points(world, np.random.default_rng(4), 64, 0.34)


@functools.cache
def _map_world() -> World:
    return load_world(WORLDS / "turtlebot3.yaml")


def map_caster() -> tuple[RayCaster, np.ndarray]:
    """The TurtleBot3 map's caster building its wall cells as origins enter them (not all
    when made, as a map this small otherwise does), so that batches meet unbuilt cells."""
    world = _map_world()
    walls = np.ascontiguousarray(world.segments()[4:])
    eager, sonar.EAGER_WALL_CELLS = sonar.EAGER_WALL_CELLS, 0
    try:
        caster = RayCaster(world.width, world.height, world.circles, walls, RING, 8.34)
    finally:
        sonar.EAGER_WALL_CELLS = eager
    assert caster.built_cells[1] == 0
    return caster, free_points(world, np.random.default_rng(4), 64, 0.34)


@pytest.mark.parametrize("make", [clutter_caster, map_caster])
def test_a_robots_ranges_are_the_same_bits_whatever_its_batch(make):
    """Each origin alone (fresh caster), and in shuffled batches of 1, 7 and 64 (a warm
    caster, and cells first entered mid-batch), gives the same bits."""
    caster, origins = make()
    alone = np.array([make()[0].cast(o) for o in origins])  # a fresh caster each time
    rng = np.random.default_rng(0)
    for size in (1, 7, 64):
        order = rng.permutation(64)
        for part in np.array_split(order, 64 // size):
            np.testing.assert_array_equal(caster.cast_many(origins[part]), alone[part])
    fresh, _ = make()
    half = origins[:32]
    fresh.cast_many(half)  # half the cells built; the other half entered mid-batch
    order = rng.permutation(64)
    np.testing.assert_array_equal(fresh.cast_many(origins[order]), alone[order])


def test_cast_is_the_batch_of_one_and_out_is_written_in_place():
    caster, origins = map_caster()
    origin = origins[3]
    np.testing.assert_array_equal(caster.cast(origin), caster.cast_many(origin[None])[0])
    out = np.full((5, 24), -1.0)
    assert caster.cast_many(origins[:5], out=out) is out
    np.testing.assert_array_equal(out, caster.cast_many(origins[:5]))
    assert caster.cast_many(np.empty((0, 2))).shape == (0, 24)
    for bad in (np.empty((5, 23)), np.empty((5, 24), dtype=np.float32), np.empty((24, 5)).T):
        with pytest.raises(ValueError, match="out must be"):
            caster.cast_many(origins[:5], out=bad)
    with pytest.raises(ValueError, match=r"origins must be \(B, 2\)"):
        caster.cast_many(origins[:5, :1])


def test_the_kernel_compiles_once_whatever_arrays_it_is_given():
    caster, origins = clutter_caster()
    frozen = origins.copy()
    frozen.setflags(write=False)
    caster.cast(frozen[0])
    caster.cast_many(frozen)
    caster.cast_many(origins[::2])  # not contiguous
    caster.cast(np.array([3, 4]))  # integers
    caster.cast_many(origins.tolist())
    assert len(sonar._cast_kernel.signatures) == 1


def test_importing_the_module_compiles_nothing():
    code = "import sins.sim.sonar as s; print(len(s._cast_kernel.signatures))"
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert done.stdout.strip() == "0"


# ---------------------------------------------------------------- the wall grid == brute force


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.sampled_from([8, 24, 37]),
    heading=st.floats(0.0, 2 * math.pi),
    max_range=st.floats(0.3, 12.0),
    wall_cell=st.floats(0.05, 3.0),
)
def test_wall_grid_is_identical_to_brute_force_on_random_segments(
    seed, count, heading, max_range, wall_cell
):
    """Each ray's distance from the per-cell candidates (nearest first, cut short by their
    bounds) equals, bit for bit, the reference kernel's over every segment: short, long,
    axis-aligned and random ones."""
    rng = np.random.default_rng(seed)
    width, height = rng.uniform(2.0, 20.0, size=2)
    n = int(rng.integers(1, 300))
    a = rng.uniform([0, 0], [width, height], (n, 2))
    step = rng.choice([0.05, 0.5, 5.0], n)[:, None] * rng.normal(size=(n, 2))
    kind = rng.integers(0, 3, n)
    step[kind == 1, 1] = 0.0  # horizontal, as imported walls are
    step[kind == 2, 0] = 0.0  # vertical
    segs = np.hstack([a, np.clip(a + step, [0, 0], [width, height])])
    _, dirs = ring_directions(count, heading)
    caster = RayCaster(width, height, NO_CIRCLES, segs, dirs, max_range, wall_cell=wall_cell)
    origins = rng.uniform([1e-3, 1e-3], [width - 1e-3, height - 1e-3], (40, 2))
    on_line = rng.random(40) < 0.3
    origins[on_line, 0] = np.floor(origins[on_line, 0] / wall_cell) * wall_cell
    for origin, row in zip(origins, caster.cast_many(origins), strict=True):
        expected = plain_cast(origin, dirs, NO_CIRCLES, segs, width, height, max_range)
        np.testing.assert_array_equal(row, expected)


def test_strip_candidates_keep_every_segment_a_ray_reaches():
    """From every origin of a cell, each segment some ray hits is among its candidates."""
    rng = np.random.default_rng(3)
    segs = np.hstack([rng.uniform(0, 6, (200, 2)), rng.uniform(0, 6, (200, 2))])
    _, dirs = ring_directions(24)
    near = strip_candidates(np.array([2.0, 2.0]), 0.5, dirs, segs, 3.0)
    for origin in rng.uniform(2.0, 2.5, (20, 2)):
        for k in range(200):
            t = _ray_segments(origin, dirs, segs[k : k + 1], 99.0)  # (24,)
            assert np.all(near[t <= 3.0, k]), (origin, k)


# ---------------------------------------------------------------- memory bounds


def bounded_world(rng):
    segs = np.hstack([rng.uniform(0, 10, (150, 2)), rng.uniform(0, 10, (150, 2))])
    circles = np.column_stack([rng.uniform(0, 10, (60, 2)), rng.uniform(0.05, 0.3, 60)])
    return circles, segs


def test_the_tables_are_bounded_and_rebuilt_with_the_same_answers(monkeypatch):
    """Budgets of a few cells force drops and rebuilds, within a batch too (64 origins
    need more cells than fit): the answers do not change."""
    rng = np.random.default_rng(9)
    circles, segs = bounded_world(rng)
    roomy = RayCaster(10.0, 10.0, circles, segs, RING, 8.34, cell=0.5, wall_cell=0.5)
    origins = rng.uniform(0.01, 9.99, (320, 2))
    expected = roomy.cast_many(origins)
    monkeypatch.setattr(sonar, "MAX_WALL_CACHE_BYTES", 50_000)
    monkeypatch.setattr(sonar, "MAX_CIRCLE_CACHE_BYTES", 2_000)
    tight = RayCaster(10.0, 10.0, circles, segs, RING, 8.34, cell=0.5, wall_cell=0.5)
    for k in range(0, 320, 64):
        np.testing.assert_array_equal(tight.cast_many(origins[k : k + 64]), expected[k : k + 64])
        discs, walls = tight.cache_bytes
        assert discs <= 2_000 or tight.built_cells[0] == 1
        assert walls <= 50_000 or tight.built_cells[1] == 1
    for origin, row in zip(origins[:40], expected[:40], strict=True):
        np.testing.assert_array_equal(tight.cast(origin), row)
    assert roomy.cache_bytes[1] > 50_000  # the tight budget did bind


def test_a_cell_larger_than_the_budget_is_still_built(monkeypatch):
    rng = np.random.default_rng(10)
    circles, segs = bounded_world(rng)
    monkeypatch.setattr(sonar, "MAX_WALL_CACHE_BYTES", 10)
    monkeypatch.setattr(sonar, "MAX_CIRCLE_CACHE_BYTES", 10)
    caster = RayCaster(10.0, 10.0, circles, segs, RING, 8.34)
    origins = rng.uniform(0.01, 9.99, (16, 2))
    got = caster.cast_many(origins)
    assert caster.built_cells == (1, 1)
    for origin, row in zip(origins, got, strict=True):
        np.testing.assert_array_equal(row, plain_cast(origin, RING, circles, segs, 10, 10, 8.34))


def test_a_grid_too_fine_for_the_arena_is_coarsened(monkeypatch):
    rng = np.random.default_rng(12)
    circles, segs = bounded_world(rng)
    monkeypatch.setattr(sonar, "MAX_CASTER_GRID_CELLS", 30)
    caster = RayCaster(10.0, 10.0, circles, segs, RING, 8.34, cell=0.1, wall_cell=0.1)
    assert caster.cell > 1.0 and caster.wall_cell > 1.0
    assert caster._c_span.shape[0] - 1 <= 30 and caster._w_slot.shape[0] - 1 <= 30
    for origin in rng.uniform(0.01, 9.99, (20, 2)):
        np.testing.assert_array_equal(
            caster.cast(origin), plain_cast(origin, RING, circles, segs, 10, 10, 8.34)
        )


def test_a_small_maps_wall_cells_are_built_at_once_and_answer_as_lazy_ones(monkeypatch):
    """Up to ``EAGER_WALL_TERMS`` every wall cell is built when the caster is made; beyond,
    as origins enter them. The answers are the same bits either way."""
    world = load_world(WORLDS / "turtlebot3.yaml")
    walls = np.ascontiguousarray(world.segments()[4:])
    eager = RayCaster(world.width, world.height, world.circles, walls, RING, 8.34)
    cells = int(eager._grids[1, 1] * eager._grids[1, 2])
    assert eager.built_cells[1] == cells
    monkeypatch.setattr(sonar, "EAGER_WALL_CELLS", 0)
    lazy = RayCaster(world.width, world.height, world.circles, walls, RING, 8.34)
    assert lazy.built_cells[1] == 0
    origins = free_points(world, np.random.default_rng(5), 300, 0.105)
    np.testing.assert_array_equal(lazy.cast_many(origins), eager.cast_many(origins))
    assert 0 < lazy.built_cells[1] < cells
