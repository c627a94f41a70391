"""Mixed worlds: seeded, solvable, each strip where it should be, and a canyon that catches
a robot heading for the goal from the open field."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from sins.agent.trials import iter_trials
from sins.config import SinsConfig, parse_yaml
from sins.errors import InputError
from sins.learners.fixed import FixedGains
from sins.sim.generate import CLUTTER_TOLERANCE, is_solvable
from sins.sim.mixed import (
    BAND_CLUTTER,
    GOAL_GAP,
    MIN_FIELD,
    SPARSE_CLUTTER,
    SPARSE_RUN,
    check_mixed_request,
    generate_mixed,
)
from sins.sim.traps import CLEARANCE, Trap, _crosses, _inside, _mouth
from sins.sim.world import World, world_from_dict, world_to_yaml


def strips(world: World) -> dict[str, tuple[float, float]]:
    return {name: (low, high) for name, (low, high) in world.generator["regions"].items()}


def cover(world: World, low: float, high: float) -> float:
    """The covered fraction of the strip ``low <= y <= high`` by the discs wholly in it."""
    c = world.circles
    inside = (c[:, 1] - c[:, 2] >= low - 1e-9) & (c[:, 1] + c[:, 2] <= high + 1e-9)
    return float(np.pi * np.sum(c[inside, 2] ** 2)) / (world.width * (high - low))


def canyon(world: World) -> Trap:
    meta = world.generator["canyon"]
    return Trap("canyon", meta["width"], meta["depth"], meta["angle"], tuple(meta["centre"]))


def axis(world: World) -> np.ndarray:
    span = world.goal - world.start
    return span / np.hypot(*span)


def test_same_seed_same_world_other_seed_other_world() -> None:
    a, b, c = generate_mixed(4), generate_mixed(4), generate_mixed(5)
    assert world_to_yaml(a) == world_to_yaml(b)
    assert world_to_yaml(a) != world_to_yaml(c)


@pytest.mark.parametrize("seed", range(6))
def test_every_world_is_solvable_with_each_strip_where_it_should_be(seed: int) -> None:
    world = generate_mixed(seed)
    assert (world.kind, world.seed, world.clutter) == ("mixed", seed, None)
    assert (world.width, world.height) == (30.0, 40.0)
    assert is_solvable(world, 0.34)
    regions = strips(world)
    assert list(regions) == ["sparse", "band", "field", "canyon"]
    assert regions["sparse"] == (0.0, world.start[1] + SPARSE_RUN)
    # The strips tile the arena from the bottom edge to the top.
    bounds = [b for pair in regions.values() for b in pair]
    assert bounds[0] == 0.0 and bounds[-1] == world.height
    assert bounds[1:-1:2] == bounds[2:-1:2]
    # The band holds its clutter, the start its sparse clutter, the rest none: every disc
    # lies wholly in one of the two strips.
    assert abs(cover(world, *regions["band"]) - BAND_CLUTTER) <= CLUTTER_TOLERANCE
    assert abs(cover(world, *regions["sparse"]) - SPARSE_CLUTTER) <= CLUTTER_TOLERANCE
    c = world.circles
    assert np.all(c[:, 1] + c[:, 2] <= regions["band"][1] + 1e-9)
    in_band = c[:, 1] - c[:, 2] >= regions["band"][0] - 1e-9
    in_sparse = c[:, 1] + c[:, 2] <= regions["sparse"][1] + 1e-9
    assert np.all(in_band | in_sparse)
    assert np.all((c[:, 0] >= c[:, 2]) & (c[:, 0] + c[:, 2] <= world.width))
    # The band reaches across the arena: its discs span most of the width.
    band = c[in_band]
    assert (band[:, 0] + band[:, 2]).max() - (band[:, 0] - band[:, 2]).min() > 0.8 * world.width
    # The minimum gap holds between every two discs, across the strips' edge too.
    for i, j in itertools.combinations(range(len(c)), 2):
        assert np.hypot(*(c[i, :2] - c[j, :2])) - c[i, 2] - c[j, 2] >= 1.0 - 1e-9
    gaps = np.hypot(*(c[:, :2] - world.start).T) - c[:, 2]
    assert gaps.min() >= world.generator["free_radius"] - 1e-9
    # The open field is at least MIN_FIELD deep, and the canyon begins CLEARANCE beyond it.
    (wall,) = world.walls
    assert regions["field"][1] - regions["field"][0] >= MIN_FIELD
    assert wall[:, 1].min() == pytest.approx(regions["field"][1] + CLEARANCE, abs=1e-4)


@pytest.mark.parametrize("seed", range(6))
def test_the_canyon_lies_across_the_line_between_the_field_and_the_goal(seed: int) -> None:
    world = generate_mixed(seed)
    (wall,) = world.walls
    trap, u = canyon(world), axis(world)
    assert wall.shape == (4, 2)
    assert np.hypot(*(wall[0] - wall[-1])) == pytest.approx(8.0, abs=1e-3)
    # Along the line: the opening faces the start, the back wall is GOAL_GAP before the goal.
    along = (wall - world.start) @ u
    goal_along = (world.goal - world.start) @ u
    assert along[[0, -1]].max() < along[[1, 2]].min()
    assert goal_along - along[[1, 2]] == pytest.approx([GOAL_GAP, GOAL_GAP], abs=1e-3)
    assert _crosses(world.start, world.goal, _mouth(trap, wall)[None])
    assert not _inside(trap, u, *world.goal)


def test_a_straight_to_goal_navigator_from_the_field_is_caught_by_the_canyon() -> None:
    """Without noise, goal attraction and wall repulsion cancel inside the canyon (as in
    a trap world); started in the open field, the robot ends its trial there."""
    config = SinsConfig.model_validate(
        {"params": {"noise_gain": 0.0}, "navigator": {"avoid_past": {"gain": 0.0}}}
    )
    for seed in (0, 1, 5):
        world = generate_mixed(seed)
        low, high = strips(world)["field"]
        u = axis(world)
        start = world.start + u * ((low + high) / 2 - world.start[1]) / u[1]
        in_field = dataclasses.replace(world, start=start)
        (record,) = iter_trials(in_field, config, FixedGains(config), trials=1, seed=1)
        assert not record.result.reached
        assert _inside(canyon(world), u, *record.result.path[-1])


def test_the_metadata_survives_a_round_trip_through_the_file() -> None:
    world = generate_mixed(2)
    again = world_from_dict(parse_yaml(world_to_yaml(world), "w"), "w")
    assert again.generator == world.generator
    assert again.kind == "mixed"
    assert {"attempt", "sparse_clutter", "band_clutter", "canyon", "min_gap"} <= set(
        world.generator
    )


def test_the_parameters_are_used_as_given() -> None:
    world = generate_mixed(
        3,
        band_clutter=0.2,
        band_depth=8.0,
        sparse_clutter=0.0,
        canyon_width=6.0,
        canyon_depth=4.0,
    )
    regions = strips(world)
    assert regions["band"][1] - regions["band"][0] == pytest.approx(8.0)
    assert abs(cover(world, *regions["band"]) - 0.2) <= CLUTTER_TOLERANCE
    assert cover(world, *regions["sparse"]) == 0.0
    (wall,) = world.walls
    assert np.hypot(*(wall[0] - wall[-1])) == pytest.approx(6.0, abs=1e-3)
    assert np.hypot(*(wall[1] - wall[0])) == pytest.approx(4.0, abs=1e-3)
    assert world.generator["canyon"]["width"] == 6.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"band_clutter": 0.0}, "band clutter must be a finite number in (0, 0.6), got 0.0"),
        ({"band_clutter": float("nan")}, "band clutter must be a finite number"),
        ({"sparse_clutter": -0.1}, "sparse clutter must be a finite number in [0, 0.6)"),
        ({"band_depth": 3.0}, "a 3 m band does not hold obstacles of radius up to 1.6 m"),
        ({"canyon_width": 29.0}, "a 29 m wide canyon does not fit across a 30 m arena"),
        ({"canyon_width": 0.5}, "canyon width must be a finite number in [0.98, 200] m"),
        ({"canyon_depth": 0.0}, "canyon depth must be a finite number in [0.5, 200] m"),
        ({"height": 30.0}, "leave a field of 0.446 m in a 30 m tall arena (at least 5 m)"),
        ({"r_min": 2.0}, "radius range must satisfy r_min <= r_max"),
        ({"min_gap": -1.0}, "min_gap must be a finite number in [0, 10] m"),
        ({"attempts": 0}, "attempts must be an integer in [1, 10000]"),
    ],
)
def test_impossible_requests_are_one_line(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(InputError) as err:
        generate_mixed(0, **kwargs)  # type: ignore[arg-type]
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "strip", "option"),
    [
        ({"band_clutter": 0.45}, "band", "band_clutter"),
        ({"band_clutter": 0.05, "sparse_clutter": 0.5}, "sparse start", "sparse_clutter"),
    ],
)
def test_a_strip_too_dense_for_its_gap_is_refused_after_the_attempts(
    kwargs: dict[str, float], strip: str, option: str
) -> None:
    with pytest.raises(InputError) as err:
        generate_mixed(0, attempts=3, **kwargs)  # type: ignore[arg-type]
    text = str(err.value)
    assert text.startswith(
        f"no mixed world found in 3 attempts (the {strip}'s cover came no nearer than"
    )
    assert f"lower {option} or min_gap" in text and "\n" not in text


def test_the_request_check_accepts_the_defaults() -> None:
    check_mixed_request(0, 0.05, 0.25, 6.0, 8.0, 6.0, 30.0, 40.0, 0.8, 1.6, 1.0, 0.34)
