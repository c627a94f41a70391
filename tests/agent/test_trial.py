"""The agent loop over a Body: time to goal, time limits, collision counting, determinism."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from sins.agent.body import Body, Percept
from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams
from sins.agent.trial import TrialResult, run_trial
from sins.agent.trials import iter_trials, run_one_trial, trial_rng
from sins.config import NavigatorConfig, RobotConfig, SinsConfig, SonarConfig, TrialConfig
from sins.learners.fixed import FixedGains
from sins.sim.simbody import SimBody

STRAIGHT = SchemaParams(obstacle_gain=0.5, goal_gain=1.5, noise_gain=0.0, noise_persistence=1.0)


def fixed_gains(params: SchemaParams) -> FixedGains:
    """Fixed gains at ``params`` (set on the learner, as an outside policy may)."""
    learner = FixedGains()
    learner.params = params
    return learner


class FakeBody:
    """A scripted ``Body``: the nearest echo and the bump count follow a script, and the
    robot never moves (so the goal is never reached)."""

    def __init__(self, nearest: Sequence[float], contacts: Sequence[int] | None = None) -> None:
        self.nearest = list(nearest)
        self.contacts = list(contacts) if contacts is not None else [0] * len(self.nearest)
        self.steps = 0
        self.commands: list[np.ndarray] = []
        self.stopped = False

    dt = 0.1
    radius = 0.34
    v_max = 0.5

    def sense(self) -> Percept:
        i = min(self.steps, len(self.nearest) - 1)
        ranges = np.full(24, 8.0)
        ranges[5] = self.nearest[i]
        return Percept(
            time=self.steps * self.dt,
            pose=np.array([0.0, 0.0, 0.0]),
            ranges=ranges,
            bearings=np.arange(24) * (2 * math.pi / 24),
            max_range=8.0,
            contacts=self.contacts[min(self.steps, len(self.contacts) - 1)],
        )

    def act(self, velocity: np.ndarray) -> None:
        self.commands.append(np.asarray(velocity).copy())
        self.steps += 1

    def clock(self) -> float:
        return self.steps * self.dt

    def stop(self) -> None:
        self.stopped = True


def run_fake(body: FakeBody, time_limit: float, margin: float = 0.15, **kw) -> TrialResult:
    nav = Navigator(
        NavigatorConfig(safety_margin=margin), body.v_max, np.random.default_rng(0), dt=body.dt
    )
    return run_trial(
        body,
        np.array([100.0, 0.0]),
        nav,
        fixed_gains(STRAIGHT),
        np.random.default_rng(1),
        time_limit=time_limit,
        goal_tolerance=0.5,
        safety_margin=margin,
        **kw,
    )


def test_fake_body_satisfies_the_protocol():
    assert isinstance(FakeBody([1.0]), Body)


# ---------------------------------------------------------------- virtual collisions


def test_virtual_collisions_count_entries_into_the_margin_not_steps():
    #          out  out  IN   in   in   out  IN    in   out  IN(=m) out
    nearest = [1.0, 1.0, 0.1, 0.1, 0.1, 1.0, 0.05, 0.0, 1.0, 0.15, 1.0]
    body = FakeBody(nearest)
    result = run_fake(body, time_limit=len(nearest) * body.dt)
    assert result.steps == len(nearest)
    assert result.virtual_collisions == 3


def test_starting_inside_the_margin_is_one_virtual_collision():
    body = FakeBody([0.05] * 30)
    assert run_fake(body, time_limit=3.0).virtual_collisions == 1


def test_collisions_are_the_bump_events_during_the_trial():
    body = FakeBody([1.0] * 10, contacts=[4, 4, 5, 5, 5, 7, 7, 7, 7, 7, 7])
    assert run_fake(body, time_limit=1.0).collisions == 3


def test_time_limit_is_the_time_when_not_reached_and_the_body_is_stopped():
    body = FakeBody([1.0])
    result = run_fake(body, time_limit=1.05)
    assert not result.reached
    assert result.time == 1.05
    assert result.steps == 11  # 1.1 s >= 1.05 s
    assert body.stopped
    assert result.path.shape == (12, 2)


def test_observer_sees_every_step_and_should_stop_ends_early():
    seen: list[float] = []
    body = FakeBody([1.0])
    result = run_fake(
        body,
        time_limit=10.0,
        observer=lambda p, params, out: seen.append(p.time),
        should_stop=lambda: len(seen) >= 4,
    )
    assert result.steps == 4
    assert seen == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert not result.reached and result.time == 10.0


# ---------------------------------------------------------------- in simulation


def sim_trial(
    world,
    *,
    time_limit: float = 60.0,
    params: SchemaParams = STRAIGHT,
    seed: int = 0,
    robot: RobotConfig | None = None,
    observer=None,
) -> TrialResult:
    robot = robot or RobotConfig()
    body = SimBody(world, robot, np.random.default_rng(seed))
    # the paper's three schemas: the expectations below are worked by hand for them
    three = NavigatorConfig(avoid_past={"gain": 0.0})
    nav = Navigator(three, body.v_max, np.random.default_rng(seed + 1), dt=body.dt)
    return run_trial(
        body,
        np.asarray(world.goal),
        nav,
        fixed_gains(params),
        np.random.default_rng(seed + 2),
        time_limit=time_limit,
        goal_tolerance=0.5,
        safety_margin=0.15,
        observer=observer,
    )


def test_empty_world_reaches_the_goal_in_distance_over_v_max(make_world):
    # Start (2, 4), goal (18, 4): 16 m, reached 0.5 m short. Walls are 3.66 m away, beyond
    # the 2 m sphere, so the robot drives straight at v_max = 0.5 after a 0.25 s ramp at
    # 2 m/s² (which costs v_max / (2 a) = 0.125 s).
    world = make_world(20.0, 8.0)
    result = sim_trial(world)
    expected = (16.0 - 0.5) / 0.5 + 0.5 / (2 * 2.0)
    assert result.reached
    assert result.time == pytest.approx(expected, abs=0.1 + 1e-9)
    assert result.steps == round(result.time / 0.1)
    assert result.collisions == 0 and result.virtual_collisions == 0
    assert result.path_length == pytest.approx(15.5, abs=0.06)
    assert result.path.shape == (result.steps + 1, 2)
    np.testing.assert_allclose(result.path[0], world.start)
    assert abs(result.path[-1][1] - 4.0) < 1e-9  # a straight line
    assert np.hypot(*(result.path[-1] - world.goal)) <= 0.5


def test_time_to_goal_scales_with_v_max(make_world):
    world = make_world(20.0, 8.0)
    fast = sim_trial(world, robot=RobotConfig(v_max=1.0, max_accel=100.0))
    assert fast.reached
    assert fast.time == pytest.approx(15.5 / 1.0, abs=0.1 + 1e-9)


def test_not_reached_reports_the_time_limit(make_world):
    result = sim_trial(make_world(20.0, 8.0), time_limit=5.0)
    assert not result.reached
    assert result.time == 5.0
    assert result.steps == 50
    assert result.path_length == pytest.approx(0.06 + 48 * 0.05, abs=1e-6)


def test_goal_at_the_start_is_reached_immediately(make_world):
    result = sim_trial(make_world(20.0, 8.0, goal=[2.3, 4.0]))
    assert result.reached and result.steps == 0 and result.time == 0.0
    assert result.path_length == 0.0


def test_robot_pushed_into_the_margin_counts_virtual_collisions_on_entry(make_world):
    # A circle on the straight line; with no obstacle gain only the margin reflex acts,
    # so the robot bounces off the margin: each bounce is one entry, far fewer than steps.
    world = make_world(20.0, 8.0, obstacles=[{"x": 8.0, "y": 4.0, "r": 1.0}])
    params = SchemaParams(obstacle_gain=0.0, goal_gain=1.5, noise_gain=0.0, noise_persistence=1)
    inside: list[bool] = []
    result = sim_trial(
        world,
        time_limit=30.0,
        params=params,
        observer=lambda p, _params, _out: inside.append(bool(p.ranges.min() <= 0.15)),
    )
    entries = sum(1 for i, now in enumerate(inside) if now and (i == 0 or not inside[i - 1]))
    assert not result.reached and result.collisions == 0
    assert entries >= 2 and sum(inside) > entries  # several bounces, each several steps long
    assert result.virtual_collisions == entries


# ---------------------------------------------------------------- determinism


def noisy_config() -> SinsConfig:
    return SinsConfig(
        robot=RobotConfig(odometry_noise=0.02, sonar=SonarConfig(noise_sd=0.05)),
        trial=TrialConfig(time_limit=8.0),
    )


def result_fields(r: TrialResult) -> tuple:
    return (r.time, r.reached, r.collisions, r.virtual_collisions, r.path_length, r.steps)


def test_same_seed_same_trial_result(tiny_world):
    config = noisy_config()
    learner = FixedGains(config)
    a = run_one_trial(tiny_world, config, learner, trial_rng(5, 1))
    b = run_one_trial(tiny_world, config, learner, trial_rng(5, 1))
    c = run_one_trial(tiny_world, config, learner, trial_rng(6, 1))
    assert result_fields(a) == result_fields(b)
    np.testing.assert_array_equal(a.path, b.path)
    assert not np.array_equal(a.path, c.path)


def test_trial_results_compare_equal():
    """``TrialResult`` is a frozen dataclass with an ``ndarray`` field, so the generated
    ``__eq__`` compares ``path`` with ``==`` inside a tuple and raises
    "truth value of an array ... is ambiguous" instead of answering."""
    path = np.zeros((3, 2))
    a = TrialResult(1.0, True, 0, 0, 1.0, 2, path)
    b = TrialResult(1.0, True, 0, 0, 1.0, 2, path.copy())
    assert a == b


def test_iter_trials_is_reproducible_and_trials_differ(tiny_world):
    config = noisy_config()
    rows = []
    for _ in range(2):
        learner = FixedGains(config)
        records = list(iter_trials(tiny_world, config, learner, trials=3, seed=9))
        rows.append([(r.trial, r.experience, r.seed, *result_fields(r.result)) for r in records])
    assert rows[0] == rows[1]
    assert [r[0] for r in rows[0]] == [1, 2, 3]
    assert len({r[3:] for r in rows[0]}) > 1  # each trial has its own stream


def test_trial_rng_depends_on_seed_and_experience():
    draw = [trial_rng(s, e).random() for s, e in ((1, 1), (1, 1), (1, 2), (2, 1))]
    assert draw[0] == draw[1]
    assert len(set(draw[1:])) == 3
