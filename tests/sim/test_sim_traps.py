"""Trap worlds: seeded, solvable, described in their metadata, and trapping."""

from __future__ import annotations

import numpy as np
import pytest

from sins.agent.params import SchemaParams
from sins.agent.trials import iter_trials
from sins.config import SinsConfig, parse_yaml
from sins.errors import InputError
from sins.learners.fixed import FixedGains
from sins.sim.generate import is_solvable
from sins.sim.traps import (
    CLEARANCE,
    MAX_TRAPS,
    TRAP_KINDS,
    Trap,
    _crosses,
    _mouth,
    check_trap_request,
    generate_traps,
    trap_polyline,
)
from sins.sim.world import world_from_dict, world_to_yaml


def test_same_seed_same_world_other_seed_other_world() -> None:
    a, b, c = generate_traps(4), generate_traps(4), generate_traps(5)
    assert world_to_yaml(a) == world_to_yaml(b)
    assert world_to_yaml(a) != world_to_yaml(c)


@pytest.mark.parametrize("seed", range(6))
def test_every_world_is_solvable_and_says_what_it_holds(seed: int) -> None:
    world = generate_traps(seed)
    assert world.kind == "traps" and world.seed == seed
    assert is_solvable(world, 0.34)
    traps = world.generator["traps"]
    assert 1 <= len(traps) <= 3 and len(world.walls) == len(traps)
    assert abs(world.covered_fraction - 0.05) <= 0.005
    for trap in traps:
        assert trap["kind"] in TRAP_KINDS
        assert {"width", "depth", "angle", "centre"} <= set(trap)
    # The metadata survives a round trip through the file format.
    again = world_from_dict(parse_yaml(world_to_yaml(world), "w"), "w")
    assert again.generator["traps"] == traps


@pytest.mark.parametrize("kind", TRAP_KINDS)
def test_the_straight_line_enters_every_trap_through_its_opening(kind: str) -> None:
    world = generate_traps(11, traps=2, trap_kind=kind)
    assert [t["kind"] for t in world.generator["traps"]] == [kind, kind]
    for line in world.walls:
        # The trap's wall lies inside the arena with room to pass around it.
        assert line[:, 0].min() >= CLEARANCE and line[:, 0].max() <= world.width - CLEARANCE
    for trap_meta, line in zip(world.generator["traps"], world.walls, strict=True):
        trap = Trap(trap_meta["kind"], trap_meta["width"], trap_meta["depth"], 0.0, (0, 0))
        assert _crosses(world.start, world.goal, _mouth(trap, line)[None])


def test_fixed_sizes_are_used_as_given() -> None:
    world = generate_traps(2, traps=1, trap_kind="canyon", trap_width=6.0, trap_depth=4.0)
    (trap,) = world.generator["traps"]
    assert (trap["width"], trap["depth"]) == (6.0, 4.0)
    # A canyon is a rectangular U: four corners, width 6 between its sides.
    (line,) = world.walls
    assert line.shape == (4, 2)
    assert np.hypot(*(line[0] - line[-1])) == pytest.approx(6.0)
    assert np.hypot(*(line[1] - line[0])) == pytest.approx(4.0)


def test_no_clutter_is_allowed() -> None:
    world = generate_traps(1, clutter=0.0)
    assert world.circles.shape == (0, 3)


def test_a_corridor_has_its_funnel() -> None:
    world = generate_traps(3, traps=1, trap_kind="corridor")
    (line,) = world.walls
    assert line.shape == (6, 2)  # wing, the U's four corners, wing


def test_a_straight_to_goal_navigator_is_caught() -> None:
    """Without noise, goal attraction and wall repulsion cancel inside the trap (the
    paper's three schemas: the avoid-past schema exists to break that balance)."""
    config = SinsConfig.model_validate(
        {"params": {"noise_gain": 0.0}, "navigator": {"avoid_past": {"gain": 0.0}}}
    )
    for seed in (0, 3, 8):
        world = generate_traps(seed)
        fixed = FixedGains(config)
        assert fixed.params == SchemaParams(0.5, 1.25, 0.0, 10.5)
        (record,) = iter_trials(world, config, fixed, trials=1, seed=1)
        assert not record.result.reached


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"trap_width": 40.0}, "a 40 m wide trap does not fit across a 30 m arena"),
        ({"traps": 5, "trap_depth": 6.0}, "5 traps 6 m deep do not fit between start and goal"),
        ({"traps": MAX_TRAPS + 1}, "traps must be an integer in [1, 5]"),
        ({"traps": 0}, "traps must be an integer in [1, 5]"),
        ({"trap_width": float("nan")}, "trap width must be a finite number"),
        ({"trap_width": 0.5}, "trap width must be a finite number in [0.98, 200] m"),
        ({"trap_kind": "maze"}, "unknown trap kind 'maze'"),
    ],
)
def test_impossible_requests_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InputError) as err:
        generate_traps(0, **kwargs)  # type: ignore[arg-type]
    assert message in str(err.value)


def test_a_trap_that_leaves_no_way_around_is_refused() -> None:
    # A 27.9 m canyon leaves at most a few metres beside it: too narrow for a 3 m robot.
    with pytest.raises(InputError, match=r"left no path for a robot of radius 1.5 m"):
        generate_traps(
            0, traps=1, trap_kind="canyon", trap_width=27.9, robot_radius=1.5, attempts=20
        )


def test_the_request_check_accepts_the_defaults() -> None:
    check_trap_request(None, "mixed", None, None, 30.0, 30.0, 0.34)
    line = trap_polyline(
        Trap("cup", 6.0, 4.0, 0.0, (5.0, 5.0)),
        np.array([0.0, 1.0]),
    )
    # A cup is a half ellipse: its back is depth / 2 beyond the centre along the axis.
    assert line[:, 1].max() == pytest.approx(7.0)
    assert line[:, 0].min() == pytest.approx(2.0) and line[:, 0].max() == pytest.approx(8.0)
