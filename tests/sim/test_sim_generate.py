"""World generation: clutter level, solvability, determinism; box canyon; the paper's lab."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from sins.errors import InputError
from sins.sim.generate import (
    CLUTTER_TOLERANCE,
    FT,
    _reachable,
    generate_box_canyon,
    generate_clutter,
    generate_lab,
    is_solvable,
    occupancy_grid,
)
from sins.sim.world import World, load_world, save_world, world_from_dict, world_to_yaml

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
ROBOT_RADIUS = 0.34


def assert_disjoint_and_inside(world: World) -> None:
    c = world.circles
    assert np.all(c[:, 2] > 0)
    assert np.all(c[:, 0] - c[:, 2] >= 0) and np.all(c[:, 0] + c[:, 2] <= world.width)
    assert np.all(c[:, 1] - c[:, 2] >= 0) and np.all(c[:, 1] + c[:, 2] <= world.height)
    for i, j in itertools.combinations(range(len(c)), 2):
        gap = np.hypot(*(c[i, :2] - c[j, :2])) - c[i, 2] - c[j, 2]
        assert gap >= -1e-9, f"circles {i} and {j} overlap by {-gap}"


# ---------------------------------------------------------------- clutter


def check_clutter_world(world: World, clutter: float, seed: int) -> None:
    assert abs(world.covered_fraction - clutter) <= CLUTTER_TOLERANCE
    assert CLUTTER_TOLERANCE == pytest.approx(0.005)
    assert_disjoint_and_inside(world)
    free = world.generator["free_radius"]
    for point in (world.start, world.goal):
        gap = np.hypot(*(world.circles[:, :2] - point).T) - world.circles[:, 2]
        assert gap.min() >= free - 1e-9
    assert is_solvable(world, ROBOT_RADIUS)
    assert (world.kind, world.clutter, world.seed) == ("clutter", clutter, seed)
    r_min, r_max = world.generator["r_min"], world.generator["r_max"]
    assert np.all(world.circles[:, 2] >= r_min - 1e-12)
    assert np.all(world.circles[:, 2] <= r_max + 1e-12)


@pytest.mark.parametrize("clutter", [0.05, 0.15, 0.2])
@pytest.mark.parametrize("seed", [1, 7, 42])
def test_clutter_level_solvable_disjoint_and_free_start_goal(seed, clutter):
    world = generate_clutter(clutter, seed)
    check_clutter_world(world, clutter, seed)
    gap = world.generator["min_gap"]
    c = world.circles
    for i, j in itertools.combinations(range(len(c)), 2):
        assert np.hypot(*(c[i, :2] - c[j, :2])) - c[i, 2] - c[j, 2] >= gap - 1e-9


@pytest.mark.parametrize("seed", [1, 7])
def test_high_clutter_without_a_minimum_gap(seed):
    world = generate_clutter(0.3, seed, min_gap=0.0)
    check_clutter_world(world, 0.3, seed)


def test_clutter_0_3_is_reachable_with_the_defaults():
    """With the default ``min_gap = 1.0`` random sequential addition jams at about 20 %
    coverage on the 30 m arena, so every clutter above ~0.21 fails (after ~20 s with the
    default 50 attempts) although the CLI offers (0, 0.6). ``attempts=20`` bounds the cost
    here; without a gap, seed 7 succeeds at attempt 3."""
    world = generate_clutter(0.3, 7)
    check_clutter_world(world, 0.3, 7)


def test_saved_clutter_world_still_within_tolerance_after_rounding(tmp_path):
    world = generate_clutter(0.2, 7)
    save_world(world, tmp_path / "w.yaml")
    back = load_world(tmp_path / "w.yaml")
    assert abs(back.covered_fraction - 0.2) <= CLUTTER_TOLERANCE
    assert is_solvable(back, ROBOT_RADIUS)


def test_same_seed_same_bytes_different_seed_different_world():
    a = world_to_yaml(generate_clutter(0.15, 11))
    b = world_to_yaml(generate_clutter(0.15, 11))
    c = world_to_yaml(generate_clutter(0.15, 12))
    assert a == b
    assert a != c


def test_shipped_clutter_worlds_regenerate_from_their_metadata():
    for name in ("clutter15", "clutter20"):
        text = (WORLDS / f"{name}.yaml").read_text()
        world = load_world(WORLDS / f"{name}.yaml")
        assert world.clutter is not None and world.seed is not None
        assert world_to_yaml(generate_clutter(world.clutter, world.seed)) == text


def test_unreachable_clutter_fails_with_a_clear_message():
    with pytest.raises(InputError) as info:
        generate_clutter(0.55, 0, attempts=2)
    msg = str(info.value)
    assert "0.550" in msg and "unreachable" in msg and "\n" not in msg


@pytest.mark.parametrize("clutter", [0.0, -0.1, 0.6, 0.7, 1.0])
def test_clutter_outside_the_open_interval_is_rejected(clutter):
    with pytest.raises(InputError, match=r"clutter must be a finite number in \(0, 0.6\)"):
        generate_clutter(clutter, 0)


def test_bad_radius_ranges_are_rejected():
    with pytest.raises(InputError, match="r_min"):
        generate_clutter(0.1, 0, r_min=1.0, r_max=0.5)
    with pytest.raises(InputError, match="r_min"):
        generate_clutter(0.1, 0, r_min=0.0, r_max=0.5)
    with pytest.raises(InputError, match="does not fit"):
        generate_clutter(0.1, 0, width=4.0, height=4.0, r_max=2.5)


# ---------------------------------------------------------------- solvability


def circle_wall(gap_at: float | None = None) -> World:
    """A 10 x 6 arena cut at x = 5 by overlapping circles of r = 0.55 at y = 0.5, 1.5, ...;
    with ``gap_at`` the circle at that y is left out (a 0.9 m gap)."""
    ys = [y for y in np.arange(0.5, 6.0, 1.0) if gap_at is None or abs(y - gap_at) > 1e-9]
    return world_from_dict(
        {
            "arena": {"width": 10.0, "height": 6.0},
            "start": [1.5, 3.0],
            "goal": [8.5, 3.0],
            "obstacles": [{"x": 5.0, "y": float(y), "r": 0.55} for y in ys],
        },
        "wall",
    )


def test_wall_of_circles_blocks_the_way():
    assert not is_solvable(circle_wall(), ROBOT_RADIUS)
    assert not is_solvable(circle_wall(), 0.01)


def test_a_gap_in_the_wall_wider_than_the_robot_is_solvable_narrower_is_not():
    # The gap between the circles at y = 1.5 and 3.5 is 2 - 2 * 0.55 = 0.9 m.
    world = circle_wall(gap_at=2.5)
    assert is_solvable(world, ROBOT_RADIUS)  # 0.68 m robot
    assert not is_solvable(world, 0.5)  # 1.0 m robot


def test_wall_segment_blocks_unless_there_is_a_way_round():
    base = {"arena": {"width": 10.0, "height": 6.0}, "start": [1.5, 3.0], "goal": [8.5, 3.0]}
    full = world_from_dict({**base, "walls": [[[5.0, 0.0], [5.0, 6.0]]]}, "full")
    part = world_from_dict({**base, "walls": [[[5.0, 0.0], [5.0, 4.0]]]}, "part")
    assert not is_solvable(full, ROBOT_RADIUS)
    assert is_solvable(part, ROBOT_RADIUS)


def test_start_too_close_to_an_obstacle_is_not_solvable():
    world = world_from_dict(
        {
            "arena": {"width": 10.0, "height": 6.0},
            "start": [2.2, 3.0],
            "goal": [8.5, 3.0],
            "obstacles": [{"x": 3.0, "y": 3.0, "r": 0.6}],
        },
        "tight",
    )
    assert not is_solvable(world, ROBOT_RADIUS)


def test_occupancy_grid_inflates_by_the_given_radius():
    world = world_from_dict(
        {
            "arena": {"width": 4.0, "height": 4.0},
            "start": [0.5, 0.5],
            "goal": [3.5, 3.5],
            "obstacles": [{"x": 2.0, "y": 2.0, "r": 0.5}],
        },
        "g",
    )
    grid, res = occupancy_grid(world, 0.3, resolution=0.1)
    assert grid.shape == (40, 40) and res == 0.1
    # Cell centres (2.75, 2.05): 0.75 from the centre < 0.8 -> blocked; (2.85, 2.05): free.
    assert grid[20, 27] and not grid[20, 28]
    # Inflated boundary: x centre 0.25 < 0.3 blocked, 0.35 free.
    assert grid[10, 2] and not grid[10, 3]


# ---------------------------------------------------------------- box canyon


def test_box_canyon_is_a_u_open_towards_the_start():
    world = generate_box_canyon()
    assert world.kind == "box-canyon" and world.circles.shape == (0, 3)
    (wall,) = world.walls
    assert wall.shape == (4, 2)
    xs, ys = wall[:, 0], wall[:, 1]
    left, right = xs.min(), xs.max()
    bottom, top = ys.min(), ys.max()
    assert right - left == pytest.approx(8.0) and top - bottom == pytest.approx(6.0)
    # Two sides and a back wall; the open side faces the start.
    np.testing.assert_allclose(wall, [[left, bottom], [left, top], [right, top], [right, bottom]])
    assert world.start[1] < bottom < top < world.goal[1]
    assert left < world.start[0] < right and left < world.goal[0] < right
    assert is_solvable(world, ROBOT_RADIUS)


def test_box_canyon_round_trips(tmp_path):
    world = generate_box_canyon()
    save_world(world, tmp_path / "bc.yaml")
    back = load_world(tmp_path / "bc.yaml")
    np.testing.assert_array_equal(back.walls[0], world.walls[0])
    assert (WORLDS / "box-canyon.yaml").read_text() == world_to_yaml(world)


# ---------------------------------------------------------------- lab


def test_lab_dimensions_are_the_papers_in_feet():
    world = generate_lab()
    assert FT == pytest.approx(0.3048)
    assert sorted([world.width, world.height]) == pytest.approx([14 * FT, 25 * FT])
    diameters = sorted(2 * world.circles[:, 2])
    assert diameters == pytest.approx([2 * FT, 2 * FT, 2.5 * FT])  # two drums, one robot
    assert world.kind == "lab"
    assert_disjoint_and_inside(world)
    for point in (world.start, world.goal):
        gap = np.hypot(*(world.circles[:, :2] - point).T) - world.circles[:, 2]
        assert gap.min() > ROBOT_RADIUS
    assert is_solvable(world, ROBOT_RADIUS)


def test_lab_matches_the_shipped_file():
    assert (WORLDS / "lab.yaml").read_text() == world_to_yaml(generate_lab())


@pytest.mark.parametrize("corners", [False, True])
def test_reachable_cells_are_scipys_component_of_the_start(corners: bool) -> None:
    """The compiled flood fill against ``scipy.ndimage.label``, its slow reference."""
    from scipy import ndimage

    rng = np.random.default_rng(7)
    structure = np.ones((3, 3), dtype=bool) if corners else None
    for _ in range(200):
        ny, nx = (int(n) for n in rng.integers(1, 30, size=2))
        free = rng.random((ny, nx)) < rng.uniform(0.3, 0.9)
        row, column = int(rng.integers(ny)), int(rng.integers(nx))
        labels, _ = ndimage.label(free, structure=structure)
        expected = (labels == labels[row, column]) & free[row, column]
        np.testing.assert_array_equal(_reachable(free, row, column, corners), expected)


def test_reachable_goes_round_corners_only_when_asked() -> None:
    free = np.array([[True, False], [False, True]])
    assert _reachable(free, 0, 0, False).tolist() == [[True, False], [False, False]]
    assert _reachable(free, 0, 0, True).tolist() == [[True, False], [False, True]]
    assert not _reachable(free, 0, 1, True).any()  # a blocked start reaches nothing
