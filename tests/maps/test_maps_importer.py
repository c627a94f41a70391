"""Importing maps as worlds: the TurtleBot3 map's extent by hand, start/goal checks,
unknown cells, origin and crop, and both navigators driving in it."""

from __future__ import annotations

import numpy as np
import pytest
from map_helpers import TB3_MAP, TB3_WORLD, MapWriter, room

import sins
from sins.errors import InputError
from sins.maps.importer import import_map
from sins.sim.simbody import SimBody
from sins.sim.world import load_world, world_to_yaml

TB3_START, TB3_GOAL = (-2.0, -0.5), (1.8, 0.5)


def test_turtlebot3_world_extent_by_hand():
    world = import_map(TB3_MAP, TB3_START, TB3_GOAL)
    # The free cells span columns 143..251 and rows 150..251 (from the bottom) of the
    # 384 x 384 image at 0.05 m: 109 x 102 cells, whose bottom-left corner is map
    # (-10 + 143 * 0.05, -10 + 150 * 0.05) = (-2.85, -2.5).
    assert (world.width, world.height) == pytest.approx((5.45, 5.1))
    assert world.map is not None
    assert world.map.cells == (143, 150, 109, 102)
    assert world.map.offset == pytest.approx((-2.85, -2.5))
    np.testing.assert_allclose(world.start, [0.85, 2.0])
    np.testing.assert_allclose(world.goal, [4.65, 3.0])
    assert world.kind == "map" and world.circles.shape == (0, 3)
    assert world.map.resolution == 0.05 and world.map.origin == (-10.0, -10.0, 0.0)
    assert world.map.unknown == "occupied" and world.map.mode == "trinary"
    # every wall point lies on the 0.05 m lattice, inside the arena
    pts = np.vstack(world.walls)
    np.testing.assert_allclose(pts / 0.05, np.rint(pts / 0.05), atol=1e-9)
    assert pts.min() >= 0.0 and pts[:, 0].max() <= 5.45 + 1e-9 and pts[:, 1].max() <= 5.1 + 1e-9
    assert sum(len(w) for w in world.walls) < 500  # 384 straight pieces, merged


def test_the_shipped_world_is_what_the_command_makes(tmp_path):
    out = tmp_path / "turtlebot3.yaml"
    import_map(TB3_MAP, TB3_START, TB3_GOAL, output=out)
    shipped = TB3_WORLD.read_text()
    # the same world but for where the map is, relative to each file
    a, b = load_world(TB3_WORLD), load_world(out)
    assert world_to_yaml(a).replace(a.map.source, "") == world_to_yaml(b).replace(
        b.map.source, ""
    )
    assert "source: maps/turtlebot3_world/map.yaml" in shipped


def test_unknown_free_keeps_the_whole_image(tmp_path):
    world = import_map(TB3_MAP, TB3_START, TB3_GOAL, unknown="free")
    # unknown cells reach the image's edges: the world is the whole 19.2 m image
    assert (world.width, world.height) == pytest.approx((19.2, 19.2))
    assert world.map.offset == pytest.approx((-10.0, -10.0))
    np.testing.assert_allclose(world.start, [8.0, 9.5])
    with pytest.raises(InputError, match="in an unknown cell"):
        import_map(TB3_MAP, (0.0, 0.0), TB3_GOAL)  # inside the middle pillar: unknown


def test_origin_and_crop_move_map_coordinates_to_the_world(write_map: MapWriter):
    a = np.zeros((30, 50), dtype=np.uint8)  # all occupied
    a[10:20, 5:45] = 254  # a free room: image rows 10..19, columns 5..44
    path = write_map(a, origin=[3.0, -2.0, 0.0])
    # map x of column 5 is 3.0 + 0.5 = 3.5; map y of the room's bottom (image row 19,
    # map row 10) is -2.0 + 1.0 = -1.0
    world = import_map(path, (4.0, -0.5), (7.0, -0.5), robot_radius=0.3)
    assert (world.width, world.height) == pytest.approx((4.0, 1.0))
    assert world.map.offset == pytest.approx((3.5, -1.0))
    np.testing.assert_allclose(world.start, [0.5, 0.5])
    assert world.walls == ()  # the room's walls are the arena's


@pytest.mark.parametrize(
    ("start", "fragment"),
    [
        ((-20.0, 0.0), "start (-20, 0) is outside the map, which spans [-10, 9.2] x [-10, 9.2] m"),
        ((-0.15, 2.52), "start (-0.15, 2.52) is in an occupied cell"),
        ((-1.6, -1.6), "the robot (radius 0.34 m) does not fit at the start"),
        ((float("nan"), 0.0), "start x must be a finite number"),
    ],
)
def test_bad_start_is_one_line(start, fragment):
    with pytest.raises(InputError) as info:
        import_map(TB3_MAP, start, TB3_GOAL)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_no_path_is_refused(write_map: MapWriter):
    a = room(40, 60)
    a[:, 30] = 0  # a wall across the room
    with pytest.raises(InputError, match="no path from the start to the goal"):
        import_map(write_map(a), (1.0, 2.0), (5.0, 2.0), robot_radius=0.3)
    a[18:22, 30] = 254  # a 0.4 m door: the 0.6 m robot does not fit, a 0.1 m one does
    with pytest.raises(InputError, match="no path"):
        import_map(write_map(a), (1.0, 2.0), (5.0, 2.0), robot_radius=0.3)
    assert import_map(write_map(a), (1.0, 2.0), (5.0, 2.0), robot_radius=0.1).kind == "map"


def test_unknown_cells_are_obstacles_unless_free(write_map: MapWriter):
    a = room(40, 60)
    a[1:-1, 28:32] = 205  # an unknown band across the room, wall to wall
    path = write_map(a)
    with pytest.raises(InputError, match="no path"):
        import_map(path, (1.0, 2.0), (5.0, 2.0), robot_radius=0.3)
    blocked = import_map(write_map(a, name="b"), (1.0, 2.0), (2.0, 2.0), robot_radius=0.3)
    assert len(blocked.walls) == 2  # the band's two long sides (its ends are the arena's)
    free = import_map(path, (1.0, 2.0), (5.0, 2.0), robot_radius=0.3, unknown="free")
    assert free.walls == () and free.map.unknown == "free"
    with pytest.raises(InputError, match=r"in an unknown cell \(unknown cells are obstacles"):
        import_map(path, (2.95, 2.0), (5.0, 2.0))


def test_over_the_world_limits(write_map: MapWriter):
    a = room(40, 60)
    with pytest.raises(InputError, match="more than the arena limit of 200 m"):
        import_map(write_map(a, resolution=5.0), (20.0, 20.0), (200.0, 100.0))
    with pytest.raises(InputError, match="no free cell"):
        import_map(write_map(np.zeros((5, 5))), (0.1, 0.1), (0.3, 0.3))


def test_the_robot_fits_where_the_import_says(write_map: MapWriter):
    """SimBody's own start check agrees: an imported start always takes the robot."""
    world = import_map(TB3_MAP, TB3_START, TB3_GOAL)
    SimBody(world, sins.Config().robot, np.random.default_rng(0))


def test_both_navigators_run_in_the_turtlebot3_world():
    config = sins.Config(trial={"time_limit": 20.0})
    world = sins.import_map(TB3_MAP, TB3_START, TB3_GOAL)
    for agent in (sins.SinsLearner(config), sins.FixedGains(config)):
        rows = sins.run_trials(world, agent, trials=2, seed=1)
        assert [r.world for r in rows] == [world.name] * 2
        for r in rows:
            assert 0 < r.steps and r.path_length > 0.0
    again = sins.run_trials(world, sins.FixedGains(config), trials=2, seed=1)
    assert [r.path_length for r in again] == [r.path_length for r in rows]
