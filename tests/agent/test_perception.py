"""Perception (paper 4.1): the History ring buffer, the sector minima of the
low-level inputs, and the Perceiver's normalised inputs on scripted percepts."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from sins.agent.body import Percept
from sins.agent.perception import Perceiver, sector_minima
from sins.cbr.history import History

V_MAX = 0.5
DT = 0.1
FULL_STEP = V_MAX * DT  # 0.05 m: one step at full speed

PerceptFactory = Callable[..., Percept]


# ------------------------------------------------------------------ History


def test_history_newest_first_and_saturates_at_depth() -> None:
    h = History(depth=3, width=2)
    assert h.length == 0
    np.testing.assert_array_equal(h.view(), np.zeros((3, 2)))
    h.push(np.array([1.0, 1.5]))
    assert h.length == 1
    np.testing.assert_array_equal(h.view(), [[1.0, 1.5], [0.0, 0.0], [0.0, 0.0]])
    h.push(np.array([2.0, 2.5]))
    h.push(np.array([3.0, 3.5]))
    assert h.length == 3
    np.testing.assert_array_equal(h.view(), [[3.0, 3.5], [2.0, 2.5], [1.0, 1.5]])
    h.push(np.array([4.0, 4.5]))
    h.push(np.array([5.0, 5.5]))
    assert h.length == 3  # saturated: the oldest ones fell off
    np.testing.assert_array_equal(h.view(), [[5.0, 5.5], [4.0, 4.5], [3.0, 3.5]])


def test_history_view_is_a_contiguous_view_of_one_fixed_buffer() -> None:
    h = History(depth=4, width=3)
    base = h.view().base
    assert base is not None
    for k in range(11):  # wrap the ring more than twice
        h.push(np.full(3, float(k)))
        v = h.view()
        assert v.shape == (4, 3)
        assert v.flags.c_contiguous
        assert not v.flags.owndata
        assert v.base is base  # pushing never reallocates or copies the history
        expected = [float(k - i) if k >= i else 0.0 for i in range(4)]
        np.testing.assert_array_equal(v[:, 0], expected)


def test_history_push_copies_the_association_in() -> None:
    h = History(depth=2, width=2)
    row = np.array([0.25, 0.75])
    h.push(row)
    row[:] = 9.0  # the caller reusing its buffer must not change the history
    np.testing.assert_array_equal(h.view()[0], [0.25, 0.75])


def test_history_clear() -> None:
    h = History(depth=2, width=2)
    h.push(np.ones(2))
    h.push(np.ones(2))
    h.clear()
    assert h.length == 0
    np.testing.assert_array_equal(h.view(), np.zeros((2, 2)))
    h.push(np.array([0.5, 0.5]))
    np.testing.assert_array_equal(h.view(), [[0.5, 0.5], [0.0, 0.0]])


# ------------------------------------------------------------------ sector_minima

# 12 sensors every 30°, starting at 0°. With the goal at bearing 0:
#   ahead  {330, 0, 30}  → 3.5, 5.0, 4.0  → 3.5
#   left   {60, 90, 120} → 7.0, 3.0, 6.0  → 3.0
#   behind {150,180,210} → 2.5, 6.5, 1.5  → 1.5
#   right  {240,270,300} → 7.5, 2.0, 4.5  → 2.0
BEARINGS_12 = np.deg2rad(np.arange(12) * 30.0)
RANGES_12 = np.array([5.0, 4.0, 7.0, 3.0, 6.0, 2.5, 6.5, 1.5, 7.5, 2.0, 4.5, 3.5])


@pytest.mark.parametrize(
    ("goal_bearing", "expected"),
    [
        (0.0, [3.5, 1.5, 2.0, 3.0]),  # ahead, behind, right, left
        (2 * np.pi, [3.5, 1.5, 2.0, 3.0]),
        # goal at +y: ahead {60,90,120}, behind {240..300}, right {330..30}, left {150..210}
        (np.pi / 2, [3.0, 2.0, 3.5, 1.5]),
        # goal at −x: ahead {150..210}, behind {330..30}, right {60..120}, left {240..300}
        (np.pi, [1.5, 3.5, 3.0, 2.0]),
        (-np.pi, [1.5, 3.5, 3.0, 2.0]),
        (3 * np.pi, [1.5, 3.5, 3.0, 2.0]),
        # goal at −y: ahead {240..300}, behind {60..120}, right {150..210}, left {330..30}
        (-np.pi / 2, [2.0, 3.0, 1.5, 3.5]),
    ],
)
def test_sector_minima_hand_worked(goal_bearing: float, expected: list[float]) -> None:
    np.testing.assert_array_equal(sector_minima(RANGES_12, BEARINGS_12, goal_bearing), expected)


def test_sector_minima_bearings_outside_minus_pi_pi() -> None:
    got = sector_minima(RANGES_12, BEARINGS_12 + 4 * np.pi, 0.0)
    np.testing.assert_array_equal(got, [3.5, 1.5, 2.0, 3.0])
    got = sector_minima(RANGES_12, BEARINGS_12 - 2 * np.pi, 0.0)
    np.testing.assert_array_equal(got, [3.5, 1.5, 2.0, 3.0])


def test_sector_minima_empty_sector_is_inf() -> None:
    got = sector_minima(np.array([2.0, 3.0]), np.array([0.1, np.pi - 0.1]), 0.0)
    np.testing.assert_array_equal(got, [2.0, 3.0, np.inf, np.inf])


# ------------------------------------------------------------------ Perceiver: high level


def perceiver(representation: str = "high") -> Perceiver:
    return Perceiver(representation, V_MAX, DT, density_radius=2.0)


def run_interval(
    p: Perceiver,
    percept: PerceptFactory,
    points: list[tuple[float, float]],
    goal: tuple[float, float] = (10.0, 0.0),
    **kw: object,
) -> np.ndarray:
    """Reset at ``points[0]``, add the rest as one interval, return the inputs."""
    p.reset(np.array(points[0]), np.array(goal))
    for x, y in points[1:]:
        p.add(percept(x, y, **kw), 0)
    return p.inputs()


def test_obstacle_density_is_the_mean_fraction_of_near_echoes(percept: PerceptFactory) -> None:
    p = perceiver()
    p.reset(np.zeros(2), np.array([10.0, 0.0]))
    # 6, 12, 0 and 24 of 24 sensors closer than 2 m: 0.25, 0.5, 0, 1 → mean 0.4375
    for near in (6, 12, 0, 24):
        p.add(percept(0.0, 0.0, near=near, near_range=1.0), 0)
    np.testing.assert_allclose(p.inputs(), [0.4375, 0.0, 0.0, 0.5], rtol=0, atol=1e-15)


def test_obstacle_density_counts_only_echoes_closer_than_the_radius(
    percept: PerceptFactory,
) -> None:
    p = perceiver()
    p.reset(np.zeros(2), np.array([10.0, 0.0]))
    p.add(percept(0.0, 0.0, near=24, near_range=2.0), 0)  # exactly at the radius
    p.add(percept(0.0, 0.0, near=12, near_range=1.999), 0)  # 0.5
    assert p.inputs()[0] == pytest.approx(0.25, abs=1e-15)


def test_absolute_relative_and_towards_goal_motion(percept: PerceptFactory) -> None:
    # steps of 0.05, 0.025, 0.05, 0 m along +x, goal far along +x
    xs = [0.0, 0.05, 0.075, 0.125, 0.125]
    got = run_interval(perceiver(), percept, [(x, 0.0) for x in xs])
    # Absolute: mean(step / 0.05) = (1 + 0.5 + 1 + 0)/4 = 0.625
    # Relative: net 0.125 / (0.05·4) = 0.625
    # Towards goal: 0.5 + 0.5 · 0.125/0.2 = 0.8125
    np.testing.assert_allclose(got, [0.0, 0.625, 0.625, 0.8125], rtol=0, atol=1e-12)


def test_dithering_in_place_is_active_but_goes_nowhere(percept: PerceptFactory) -> None:
    xs = [0.0, 0.05, 0.0, 0.05, 0.0]
    got = run_interval(perceiver(), percept, [(x, 0.0) for x in xs])
    np.testing.assert_allclose(got, [0.0, 1.0, 0.0, 0.5], rtol=0, atol=1e-12)


def test_relative_motion_is_net_displacement(percept: PerceptFactory) -> None:
    # an L: two full steps +x, two full steps +y; net √(0.1² + 0.1²) over 0.2
    points = [(0.0, 0.0), (0.05, 0.0), (0.1, 0.0), (0.1, 0.05), (0.1, 0.1)]
    got = run_interval(perceiver(), percept, points, goal=(0.1, 10.0))
    assert got[1] == pytest.approx(1.0, abs=1e-12)
    assert got[2] == pytest.approx(math.sqrt(0.02) / 0.2, abs=1e-12)  # 0.7071
    # distance to the goal (0.1, 10): from √(0.01 + 100) to 9.9
    progress = math.hypot(0.1, 10.0) - 9.9
    assert got[3] == pytest.approx(0.5 + 0.5 * progress / 0.2, abs=1e-12)


@pytest.mark.parametrize(
    ("dx", "expected"),
    [
        (FULL_STEP, 1.0),  # full speed towards the goal
        (0.0, 0.5),  # no progress
        (-FULL_STEP, 0.0),  # full speed away
        (FULL_STEP / 2, 0.75),
        (-FULL_STEP / 2, 0.25),
    ],
)
def test_motion_towards_goal_mapping(percept: PerceptFactory, dx: float, expected: float) -> None:
    points = [(k * dx, 0.0) for k in range(5)]
    got = run_interval(perceiver(), percept, points, goal=(10.0, 0.0))
    assert got[3] == pytest.approx(expected, abs=1e-12)


def test_inputs_are_clipped_to_unit_interval(percept: PerceptFactory) -> None:
    # twice v_max towards the goal: absolute 2, relative 2, towards 0.5 + 0.5·2 = 1.5
    points = [(k * 2 * FULL_STEP, 0.0) for k in range(5)]
    np.testing.assert_allclose(
        run_interval(perceiver(), percept, points), [0.0, 1.0, 1.0, 1.0], rtol=0, atol=0
    )
    # twice v_max away: towards 0.5 − 1 = −0.5 → 0
    points = [(-k * 2 * FULL_STEP, 0.0) for k in range(5)]
    np.testing.assert_allclose(
        run_interval(perceiver(), percept, points), [0.0, 1.0, 1.0, 0.0], rtol=0, atol=0
    )


def test_goal_progress_and_contacts(percept: PerceptFactory) -> None:
    p = perceiver()
    p.reset(np.array([0.0, 0.0]), np.array([3.0, 4.0]))  # 5 m from the goal
    p.add(percept(0.0, 2.0), 1)
    p.add(percept(0.0, 4.0), 2)  # 3 m from the goal
    assert p.goal_progress() == pytest.approx(2.0, abs=1e-15)
    assert p.contacts == 3
    assert p.steps == 2
    assert p.travelled == pytest.approx(4.0, abs=1e-15)
    p.reset(np.array([0.0, 4.0]), np.array([3.0, 4.0]))
    assert (p.steps, p.contacts, p.travelled, p.goal_progress()) == (0, 0, 0.0, 0.0)
    np.testing.assert_array_equal(p.inputs(), [0.0, 0.0, 0.0, 0.5])


def test_unknown_representation_is_refused() -> None:
    with pytest.raises(ValueError, match="representation"):
        Perceiver("medium", V_MAX, DT, 2.0)


# ------------------------------------------------------------------ Perceiver: low level


def test_low_level_inputs_average_sector_minima_over_max_range(percept: PerceptFactory) -> None:
    p = perceiver("low")
    p.reset(np.zeros(2), np.array([10.0, 0.0]))  # goal along +x
    p.add(percept(0.0, 0.0, ranges=RANGES_12, bearings=BEARINGS_12), 0)
    p.add(percept(0.0, 0.0, ranges=np.full(12, 8.0), bearings=BEARINGS_12), 0)
    # ([3.5, 1.5, 2.0, 3.0]/8 + [1, 1, 1, 1]) / 2
    np.testing.assert_allclose(p.inputs(), [0.71875, 0.59375, 0.625, 0.6875], rtol=0, atol=1e-15)


def test_low_level_inputs_follow_the_goal_direction(percept: PerceptFactory) -> None:
    p = perceiver("low")
    p.reset(np.array([1.0, 1.0]), np.array([1.0, 11.0]))  # goal along +y
    p.add(percept(1.0, 1.0, ranges=RANGES_12, bearings=BEARINGS_12), 0)
    # [3.0, 2.0, 3.5, 1.5] / 8
    np.testing.assert_allclose(p.inputs(), [0.375, 0.25, 0.4375, 0.1875], rtol=0, atol=1e-15)


def test_low_level_empty_sector_reads_as_nothing_seen(percept: PerceptFactory) -> None:
    p = perceiver("low")
    p.reset(np.zeros(2), np.array([10.0, 0.0]))
    p.add(percept(0.0, 0.0, ranges=np.array([2.0, 4.0]), bearings=np.array([0.0, np.pi])), 0)
    np.testing.assert_allclose(p.inputs(), [0.25, 0.5, 1.0, 1.0], rtol=0, atol=1e-15)
