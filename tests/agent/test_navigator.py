"""AuRA motor schemas (paper 3.1) against hand-computed vectors."""

from __future__ import annotations

import gc
import math
import weakref

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sins.agent.body import Percept
from sins.agent.navigator import Navigator, avoid_obstacles, combine, move_to_goal
from sins.agent.params import SchemaParams
from sins.config import NavigatorConfig

S, M, BIG = 2.0, 0.2, 100.0
"""Sphere of influence, safety margin and margin magnitude used by the hand computations."""


def avoid(ranges: list[float], bearings: list[float], gain: float = 0.8):
    return avoid_obstacles(
        np.asarray(ranges, dtype=float), np.asarray(bearings, dtype=float), gain, S, M, BIG
    )


# ---------------------------------------------------------------- avoid_obstacles


def test_avoid_single_echo_inside_sphere():
    # G_o (s - d) / (s - m) = 0.8 * (2 - 1.1) / 1.8 = 0.4, pointing away from +x.
    np.testing.assert_allclose(avoid([1.1], [0.0]), [-0.4, 0.0], atol=1e-12)


def test_avoid_single_echo_oblique_direction_is_away_from_echo():
    # Echo to the north-east at d = 0.65: magnitude 0.8 * 1.35 / 1.8 = 0.6.
    v = avoid([0.65], [math.pi / 4])
    np.testing.assert_allclose(v, [-0.6 / math.sqrt(2), -0.6 / math.sqrt(2)], atol=1e-12)


def test_avoid_at_the_margin_is_the_large_reflex_independent_of_gain():
    np.testing.assert_allclose(avoid([M], [math.pi / 2], gain=0.0), [0.0, -BIG], atol=1e-9)
    np.testing.assert_allclose(avoid([0.0], [math.pi], gain=1.7), [BIG, 0.0], atol=1e-9)


def test_avoid_just_outside_the_margin_is_the_gain():
    v = avoid([M + 1e-9], [0.0], gain=0.8)
    np.testing.assert_allclose(v, [-0.8, 0.0], atol=1e-6)


@pytest.mark.parametrize("d", [S, S + 1e-9, 3.0, 8.0])
def test_avoid_at_or_beyond_the_sphere_is_zero(d):
    np.testing.assert_allclose(avoid([d], [0.3]), [0.0, 0.0], atol=1e-12)


def test_avoid_no_echo_in_range_is_zero_for_a_full_ring():
    bearings = np.arange(24) * (2 * math.pi / 24)
    v = avoid_obstacles(np.full(24, 8.0), bearings, 1.0, S, M, BIG)
    np.testing.assert_allclose(v, [0.0, 0.0], atol=1e-12)


def test_avoid_sums_two_echoes():
    # East echo d = 1.1 -> 0.4; north echo d = 0.65 -> 0.6.
    ranges, bearings = [1.1, 0.65], [0.0, math.pi / 2]
    np.testing.assert_allclose(avoid(ranges, bearings), [-0.4, -0.6], atol=1e-12)


def test_avoid_sum_of_two_echoes_from_one_side_doubles():
    ranges, bearings = [1.1, 1.1], [0.0, 0.0]
    np.testing.assert_allclose(avoid(ranges, bearings), [-0.8, 0.0], atol=1e-12)


def test_avoid_opposite_echoes_cancel_under_sum():
    np.testing.assert_allclose(avoid([1.0, 1.0], [0.0, math.pi]), [0.0, 0.0], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    d=st.floats(M + 1e-6, S - 1e-6),
    theta=st.floats(-2 * math.pi, 2 * math.pi),
    gain=st.floats(0.01, 5.0),
)
def test_avoid_single_echo_property(d, theta, gain):
    v = avoid([d], [theta], gain=gain)
    expected_mag = gain * (S - d) / (S - M)
    assert math.hypot(*v) == pytest.approx(expected_mag, rel=1e-9, abs=1e-12)
    # Antiparallel to the echo's bearing.
    toward = np.array([math.cos(theta), math.sin(theta)])
    assert float(v @ toward) == pytest.approx(-expected_mag, rel=1e-9, abs=1e-12)


def test_avoid_read_only_bearings_give_the_same_answer_as_writeable():
    bearings = np.arange(8) * (2 * math.pi / 8)
    ranges = np.linspace(0.3, 2.5, 8)
    expected = avoid_obstacles(ranges, bearings.copy(), 0.9, S, M, BIG)
    frozen = bearings.copy()
    frozen.setflags(write=False)
    np.testing.assert_allclose(avoid_obstacles(ranges, frozen, 0.9, S, M, BIG), expected)
    # A second, different read-only array is not confused with the first.
    other = (bearings + 0.5).copy()
    other.setflags(write=False)
    expected_other = avoid_obstacles(ranges, (bearings + 0.5).copy(), 0.9, S, M, BIG)
    np.testing.assert_allclose(avoid_obstacles(ranges, other, 0.9, S, M, BIG), expected_other)


def test_avoid_does_not_keep_read_only_bearings_alive():
    """Every SimBody hands out a new read-only bearings array: ``avoid_obstacles`` must keep
    no reference to it (a module-level cache keyed on the array would grow by one entry per
    trial; ``Navigator`` keeps the away vectors of its current ring itself)."""
    bearings = np.arange(24) * (2 * math.pi / 24)
    bearings.setflags(write=False)
    ref = weakref.ref(bearings)
    avoid_obstacles(np.full(24, 1.0), bearings, 1.0, S, M, BIG)
    del bearings
    gc.collect()
    assert ref() is None, "avoid_obstacles leaked the bearings array (module-level cache)"


# ---------------------------------------------------------------- move_to_goal


def test_move_to_goal_hand_computed():
    # delta (3, 4), |delta| = 5 -> unit (0.6, 0.8) times 1.5.
    v = move_to_goal(np.array([1.0, 2.0]), np.array([4.0, 6.0]), 1.5)
    np.testing.assert_allclose(v, [0.9, 1.2], atol=1e-12)


def test_move_to_goal_is_zero_at_the_goal():
    np.testing.assert_array_equal(
        move_to_goal(np.array([2.0, 2.0]), np.array([2.0, 2.0]), 1.0), [0, 0]
    )
    v = move_to_goal(np.array([2.0, 2.0]), np.array([2.0 + 1e-12, 2.0]), 1.0)
    assert np.all(np.isfinite(v)) and math.hypot(*v) <= 1.0


@settings(max_examples=100, deadline=None)
@given(
    p=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
    g=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
    gain=st.floats(0.0, 5.0),
)
def test_move_to_goal_length_is_the_gain_and_points_at_the_goal(p, g, gain):
    pos, goal = np.array(p), np.array(g)
    dist = math.hypot(*(goal - pos))
    v = move_to_goal(pos, goal, gain)
    if dist < 1e-6:
        return
    assert math.hypot(*v) == pytest.approx(gain, rel=1e-9, abs=1e-12)
    if gain > 0:
        assert float(v @ (goal - pos)) == pytest.approx(gain * dist, rel=1e-9)


# ---------------------------------------------------------------- combine


def test_combine_passes_through_below_one():
    v = combine((np.array([0.1, 0.2]), np.array([0.2, 0.2])), v_max=0.5)
    np.testing.assert_allclose(v, [0.15, 0.2], atol=1e-12)


def test_combine_clips_to_one_times_v_max():
    v = combine((np.array([2.0, 0.0]), np.array([1.0, 4.0])), v_max=0.5)
    np.testing.assert_allclose(v, [0.3, 0.4], atol=1e-12)


def test_combine_exactly_one_is_unchanged_and_empty_is_zero():
    np.testing.assert_allclose(combine((np.array([0.6, 0.8]),), 2.0), [1.2, 1.6], atol=1e-12)
    np.testing.assert_array_equal(combine((), 1.0), [0.0, 0.0])


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-200, 200), st.floats(-200, 200)), min_size=1, max_size=5),
    st.floats(0.1, 3.0),
)
def test_combine_never_exceeds_v_max_and_keeps_direction(vectors, v_max):
    arrays = tuple(np.array(v) for v in vectors)
    total = np.sum(arrays, axis=0)
    out = combine(arrays, v_max)
    assert math.hypot(*out) <= v_max * (1 + 1e-12)
    norm = math.hypot(*total)
    if norm > 1e-9:
        np.testing.assert_allclose(out, total * v_max / max(1.0, norm), rtol=1e-9, atol=1e-12)


# ---------------------------------------------------------------- Navigator


def quiet_percept(count: int = 24) -> Percept:
    bearings = np.arange(count) * (2 * math.pi / count)
    return Percept(
        time=0.0,
        pose=np.array([1.0, 1.0, 0.0]),
        ranges=np.full(count, 8.0),
        bearings=bearings,
        max_range=8.0,
        contacts=0,
    )


def noise_sequence(persistence: float, steps: int, seed: int, gain: float = 1.0) -> np.ndarray:
    nav = Navigator(NavigatorConfig(), 0.5, np.random.default_rng(seed), dt=0.1)
    params = SchemaParams(0.0, 0.0, gain, persistence)
    percept = quiet_percept()
    goal = np.array([5.0, 5.0])
    return np.array([nav.step(percept, goal, params).noise for _ in range(steps)])


@pytest.mark.parametrize(
    ("persistence", "period"), [(1.0, 1), (3.0, 3), (3.4, 3), (4.6, 5), (10.0, 10), (0.2, 1)]
)
def test_noise_direction_redrawn_exactly_every_round_persistence_steps(persistence, period):
    seq = noise_sequence(persistence, 4 * period + 3, seed=3)
    changed = [i for i in range(1, len(seq)) if not np.array_equal(seq[i], seq[i - 1])]
    assert changed == list(range(period, len(seq), period))


def test_noise_has_the_gain_as_length():
    seq = noise_sequence(2.0, 20, seed=4, gain=0.7)
    np.testing.assert_allclose(np.hypot(seq[:, 0], seq[:, 1]), 0.7, rtol=1e-12)


def test_noise_off_adds_no_noise_vector_and_keeps_the_noise_stream():
    # navigator.noise: false — the sum is avoid + goal alone; the noise direction is still
    # drawn (so turning it off moves no other random number), only not added.
    on, off = NavigatorConfig(), NavigatorConfig(noise=False)
    params = SchemaParams(obstacle_gain=0.0, goal_gain=0.3, noise_gain=1.0, noise_persistence=1)
    percept, goal = quiet_percept(), np.array([0.0, 10.0])
    noisy = Navigator(on, 1.0, np.random.default_rng(5), dt=0.1).step(percept, goal, params)
    quiet = Navigator(off, 1.0, np.random.default_rng(5), dt=0.1).step(percept, goal, params)
    assert np.hypot(*noisy.noise) == pytest.approx(1.0)
    np.testing.assert_array_equal(quiet.noise, [0.0, 0.0])
    np.testing.assert_allclose(quiet.velocity, quiet.goal, atol=1e-12)  # the goal's pull alone
    np.testing.assert_array_equal(quiet.goal, noisy.goal)


def test_noise_same_seed_same_noise_different_seed_different():
    a = noise_sequence(3.0, 30, seed=11)
    b = noise_sequence(3.0, 30, seed=11)
    c = noise_sequence(3.0, 30, seed=12)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_redraws_the_noise_direction_from_the_new_stream():
    nav = Navigator(NavigatorConfig(), 0.5, np.random.default_rng(1), dt=0.1)
    params = SchemaParams(0.0, 0.0, 1.0, 100.0)
    percept, goal = quiet_percept(), np.array([5.0, 5.0])
    first = nav.step(percept, goal, params).noise
    nav.reset(np.random.default_rng(99))
    after_reset = nav.step(percept, goal, params).noise
    fresh = Navigator(NavigatorConfig(), 0.5, np.random.default_rng(99), dt=0.1)
    np.testing.assert_array_equal(after_reset, fresh.step(percept, goal, params).noise)
    assert not np.array_equal(first, after_reset)


def test_step_velocity_is_the_clipped_sum_of_the_three_schemas():
    cfg = NavigatorConfig(sphere_of_influence=S, safety_margin=M, margin_magnitude=BIG)
    nav = Navigator(cfg, v_max=0.5, rng=np.random.default_rng(0), dt=0.1)
    percept = quiet_percept(4)
    ranges = np.array([1.1, 8.0, 8.0, 8.0])
    percept = Percept(0.0, np.array([0.0, 0.0, 0.0]), ranges, percept.bearings, 8.0, 0)
    params = SchemaParams(obstacle_gain=0.8, goal_gain=0.3, noise_gain=0.0, noise_persistence=1)
    out = nav.step(percept, np.array([0.0, 10.0]), params)
    np.testing.assert_allclose(out.avoid, [-0.4, 0.0], atol=1e-12)
    np.testing.assert_allclose(out.goal, [0.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(out.noise, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(out.velocity, [-0.2, 0.15], atol=1e-12)  # |(-0.4, 0.3)| = 0.5

