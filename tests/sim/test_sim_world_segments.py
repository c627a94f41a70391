"""``World.segments``: the arena's four sides, then every wall's consecutive points."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

from sins.sim.world import World, load_world

ROOT = Path(__file__).resolve().parents[2]


def pairwise_segments(world: World) -> np.ndarray:
    w, h = world.width, world.height
    segs = [[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]]
    for line in world.walls:
        for a, b in itertools.pairwise(line):
            segs.append([a[0], a[1], b[0], b[1]])
    return np.asarray(segs, dtype=np.float64)


@pytest.mark.parametrize("name", ["clutter15", "box-canyon", "lab", "turtlebot3"])
def test_segments_are_the_walls_point_pairs(name):
    world = load_world(ROOT / "worlds" / f"{name}.yaml")
    got = world.segments()
    assert got.dtype == np.float64 and got.flags.c_contiguous
    np.testing.assert_array_equal(got, pairwise_segments(world))


@pytest.mark.parametrize(
    "walls",
    [
        (),
        (np.array([[1.0, 1.0], [2.0, 1.0]]),),
        (np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 3.0], [1.0, 1.0]]), np.array([[4.0, 4], [5, 5]])),
        (np.zeros((1, 2)), np.arange(6.0).reshape(3, 2), np.zeros((0, 2)), np.ones((2, 2))),
    ],
)
def test_no_segment_joins_one_wall_to_the_next(walls):
    world = dataclasses.replace(load_world(ROOT / "worlds" / "lab.yaml"), walls=walls)
    np.testing.assert_array_equal(world.segments(), pairwise_segments(world))
