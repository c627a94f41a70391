"""``SinsTuner``: paper Algorithm 1 over a scripted fake ``Body``, checked cycle by cycle
against hand-worked numbers, then determinism and experience on a tiny simulated world.

The fake body replays scripted poses (it ignores the commanded velocity), ``dt = 0.1``,
``v_max = 0.5``; with the default ``control_interval = 1`` a CBR cycle runs every ten
steps. The goal is far along +x, so a step of 0.05 m in +x is full speed towards it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from sins.agent.body import Body, Percept
from sins.agent.params import SchemaParams
from sins.agent.trials import iter_trials
from sins.cbr.library import CaseLibrary, LibraryShape, library_bytes
from sins.cbr.trace import CycleRecord
from sins.cbr.tuner import SinsTuner
from sins.config import SinsConfig, TrialConfig, resolve_preset
from sins.sim.world import World

DT = 0.1
V_MAX = 0.5
GOAL = np.array([100.0, 0.0])
SEED = 20240601
J = 4
INITIAL = np.full(4, 0.5)  # default params are the midpoints of the default ranges

PerceptFactory = Callable[..., Percept]


# ------------------------------------------------------------------ the fake body


class ScriptedBody:
    """A ``Body`` that replays a list of percepts, one per step, whatever it is told."""

    def __init__(self, percepts: Sequence[Percept], dt: float = DT, v_max: float = V_MAX) -> None:
        self._percepts = list(percepts)
        self._dt = dt
        self._v_max = v_max
        self.step = 0
        self.commands: list[np.ndarray] = []
        self.stopped = False

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def radius(self) -> float:
        return 0.34

    @property
    def v_max(self) -> float:
        return self._v_max

    def sense(self) -> Percept:
        return self._percepts[min(self.step, len(self._percepts) - 1)]

    def act(self, velocity: np.ndarray) -> None:
        self.commands.append(np.asarray(velocity, dtype=np.float64))
        self.step += 1

    def clock(self) -> float:
        return self.step * self._dt

    def stop(self) -> None:
        self.stopped = True


@dataclass(frozen=True)
class Interval:
    """One control interval of the script: ten steps of ``(dx, dy)``."""

    dx: float = V_MAX * DT
    dy: float = 0.0
    near: int = 0  # sensors (of 24) reading 1 m: Obstacle-Density = near / 24
    bumps: int = 0  # contacts during the interval (at its fifth step)
    dither: bool = False  # alternate ±dy instead of moving steadily


def script(percept: PerceptFactory, intervals: Sequence[Interval]) -> list[Percept]:
    """Percept 0 at the origin, then ten per interval."""
    x = y = 0.0
    contacts = 0
    out = [percept(x, y, time=0.0)]
    for interval in intervals:
        for k in range(10):
            x += interval.dx
            y += interval.dy * ((-1) ** k if interval.dither else 1)
            if k == 4:
                contacts += interval.bumps
            out.append(percept(x, y, near=interval.near, contacts=contacts, time=len(out) * DT))
    return out


def start(tuner: SinsTuner, body: ScriptedBody, seed: int = SEED) -> SchemaParams:
    return tuner.begin_trial(GOAL, body, np.random.default_rng(seed))


def drive(tuner: SinsTuner, body: ScriptedBody, cycles: int) -> SchemaParams:
    """Run the agent loop's sense → observe → act until ``cycles`` more CBR cycles ran;
    return the parameters installed by the last one."""
    target = tuner.stats.cycles + cycles
    params = None
    while tuner.stats.cycles < target:
        params = tuner.observe(body.sense())
        body.act(np.zeros(2))
    assert params is not None
    return params


def physical(unit: Sequence[float]) -> tuple[float, float, float, float]:
    """Default ranges [0,1], [0.5,2], [0,1], [1,20] applied by hand."""
    u = [float(v) for v in unit]
    return (u[0], 0.5 + 1.5 * u[1], u[2], 1.0 + 19.0 * u[3])


def unit(params: SchemaParams) -> np.ndarray:
    """The inverse of :func:`physical`: parameters as normalised outputs."""
    return np.array(
        [
            params.obstacle_gain,
            (params.goal_gain - 0.5) / 1.5,
            params.noise_gain,
            (params.noise_persistence - 1.0) / 19.0,
        ]
    )


def assert_params(params: SchemaParams, unit: Sequence[float]) -> None:
    got = (params.obstacle_gain, params.goal_gain, params.noise_gain, params.noise_persistence)
    np.testing.assert_allclose(got, physical(unit), rtol=0, atol=1e-12)


def sm(env: Sequence[np.ndarray], case: Sequence[np.ndarray], p: int) -> float:
    """The paper's similarity, literally: Σ_{i ≤ min(p, l_E)} |E(i) − C(p − i)|² / (p + 1)."""
    total = 0.0
    for i in range(min(p, len(env) - 1) + 1):
        total += float(np.sum((np.asarray(env[i]) - np.asarray(case[p - i])) ** 2)) / (p + 1)
    return total


def make_config(**cbr: Any) -> SinsConfig:
    """The ``paper`` configuration (the rules these hand-worked cycles pin), with ``cbr``
    overrides."""
    return SinsConfig.model_validate(resolve_preset({"preset": "paper", "cbr": cbr}, "test"))


def assoc(inputs: Sequence[float], outputs: Sequence[float]) -> np.ndarray:
    return np.concatenate([np.asarray(inputs, float), np.asarray(outputs, float)])


# Interval 1: full speed, 6 of 24 sensors near → inputs [0.25, 1, 1, 1]
# Interval 2: 0.4 m/s, 12 of 24 near → inputs [0.5, 0.8, 0.8, 0.9], ρ = 0.2: good
# Interval 3: as 2 plus one bump → ρ = 0.5·1 + 0.2 = 0.7: bad
FIRST = Interval(near=6)
GOOD = Interval(dx=0.04, near=12)
BAD = Interval(dx=0.04, near=12, bumps=1)
A = assoc([0.25, 1.0, 1.0, 1.0], INITIAL)  # the first association


def random_outputs(seed: int = SEED) -> np.ndarray:
    """What the new case's C(1) outputs are: the first K draws of the trial's stream."""
    return np.random.default_rng(seed).random(4)


# ------------------------------------------------------------------ Algorithm 1, cycle by cycle


def test_scripted_body_implements_the_protocol(percept: PerceptFactory) -> None:
    assert isinstance(ScriptedBody(script(percept, [FIRST])), Body)


def test_first_cycle_creates_a_case_of_two_associations(percept: PerceptFactory) -> None:
    tuner = SinsTuner(make_config())
    body = ScriptedBody(script(percept, [FIRST]))
    assert_params(start(tuner, body), INITIAL)
    # the nine steps before the interval ends keep the initial parameters
    for _ in range(10):
        assert_params(tuner.observe(body.sense()), INITIAL)
        body.act(np.zeros(2))
    assert tuner.stats.cycles == 0
    params = tuner.observe(body.sense())  # step 10: the interval's end
    lib = tuner.library
    r = random_outputs()
    assert lib.n_cases == 1
    assert lib.lengths[0] == 2
    np.testing.assert_allclose(lib.cases[0, 0], A, rtol=0, atol=1e-12)  # C(0): what happened
    np.testing.assert_allclose(lib.cases[0, 1], assoc(A[:J], r), rtol=0, atol=1e-12)
    assert_params(params, r)  # C(1)'s outputs are installed
    assert (lib.match_used[0], lib.match_mean[0], lib.match_var[0]) == (1, 0.0, 0.0)
    assert lib.pred_used[0] == 0
    assert tuner.stats.created == 1
    assert tuner.stats.reinforced == tuner.stats.explored == 0


def test_good_outcome_reinforces_and_extends_before_retrieval(percept: PerceptFactory) -> None:
    tuner = SinsTuner(make_config())
    body = ScriptedBody(script(percept, [FIRST, GOOD]))
    start(tuner, body)
    drive(tuner, body, 1)
    params = drive(tuner, body, 1)
    lib = tuner.library
    r = random_outputs()
    e0 = assoc([0.5, 0.8, 0.8, 0.9], r)  # interval 2 under C(1)'s outputs
    # reinforce with q = 1, λ = 0.9:
    #   C(0) += 0.9 · (E(1) − C(0)) = A (E(1) is A itself)
    #   C(1) += 0.45 · (E(0) − C(1)): inputs [0.25 + 0.45·0.25, 1 − 0.45·0.2, …, 1 − 0.45·0.1]
    c1 = assoc([0.3625, 0.91, 0.91, 0.955], r)
    assert lib.n_cases == 1
    assert lib.lengths[0] == 3  # first prediction counts as good, q = 1 was the last: extend
    np.testing.assert_allclose(lib.cases[0, 0], A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[0, 1], c1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[0, 2], c1, rtol=0, atol=1e-12)  # a copy of the last
    # prediction: |C_in(1) − E_in(0)|² = 0.25² + 0.2² + 0.2² + 0.1² = 0.1525
    assert lib.pred_used[0] == 1
    assert lib.pred_mean[0] == pytest.approx(0.1525, abs=1e-12)
    assert lib.pred_var[0] == 0.0
    # expected reward of the bins that held r: 0.5 + 0.3 · ((1 − 0.2) − 0.5) = 0.59
    bins = np.floor(r * 8).astype(int)
    expected_rewards = np.full((4, 8), 0.5)
    expected_rewards[np.arange(4), bins] = 0.59
    np.testing.assert_allclose(lib.rewards[0, 0], expected_rewards, rtol=0, atol=1e-12)
    # retrieval on the extended case: E = [e0, A]; the best is p = 1,
    #   SM(1) = (|e0 − C(1)|² + |A − C(0)|²)/2 = (0.1375² + 0.11² + 0.11² + 0.055²)/2
    env = [e0, A]
    case = [A, c1, c1]
    sm1 = (0.1375**2 + 0.11**2 + 0.11**2 + 0.055**2) / 2  # 0.023065625
    assert sm(env, case, 1) == pytest.approx(sm1, abs=1e-12)
    assert sm(env, case, 0) > sm1 and sm(env, case, 2) > sm1
    # match statistics now hold {0 (creation), sm1}: mean sm1/2, sample variance sm1²/2
    assert lib.match_used[0] == 2
    assert lib.match_mean[0] == pytest.approx(sm1 / 2, abs=1e-12)
    assert lib.match_var[0] == pytest.approx(sm1**2 / 2, abs=1e-12)
    assert_params(params, r)  # C(2)'s outputs (= r) installed
    assert tuner.stats.good == 1 and tuner.stats.reinforced == 1 and tuner.stats.extended == 1


def test_bad_outcome_explores_the_installed_outputs(percept: PerceptFactory) -> None:
    tuner = SinsTuner(make_config(adaptation="select-best"))
    body = ScriptedBody(script(percept, [FIRST, GOOD, BAD]))
    start(tuner, body)
    drive(tuner, body, 2)
    params = drive(tuner, body, 1)
    lib = tuner.library
    r = random_outputs()
    c1 = assoc([0.3625, 0.91, 0.91, 0.955], r)
    # ρ = 0.7. The used bins' reward: 0.59 + 0.3 · (0.3 − 0.59) = 0.503, still the best,
    # so select-best picks the centre of r's own bin; the installed position was q = 2:
    #   C_out(2) = 0.3 · r + 0.7 · (floor(8r) + 0.5)/8
    centre = (np.floor(r * 8) + 0.5) / 8
    explored = 0.3 * r + 0.7 * centre
    np.testing.assert_allclose(lib.cases[0, 2, J:], explored, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[0, 2, :J], c1[:J], rtol=0, atol=1e-12)  # inputs kept
    np.testing.assert_allclose(lib.cases[0, 1], c1, rtol=0, atol=1e-12)  # not the one used
    np.testing.assert_allclose(lib.cases[0, 0], A, rtol=0, atol=1e-12)
    assert lib.lengths[0] == 3  # no extension on a bad outcome
    bins = np.floor(r * 8).astype(int)
    np.testing.assert_allclose(lib.rewards[0, 0, np.arange(4), bins], 0.503, rtol=0, atol=1e-12)
    assert lib.pred_used[0] == 1  # a bad outcome judges no prediction
    assert tuner.stats.bad == 1 and tuner.stats.explored == 1
    # Then retrieval: E = [e, e, A] with e = [0.5, 0.8, 0.8, 0.9 | r]; the best position
    # p = 2 scores (2 · 0.04613125 + |r − C_out(2)|²)/3 ≥ 0.03075, worse than
    # mean + sd = sm1/2 + sm1/√2 ≈ 0.02784 of the case's two matches → a new case.
    e = assoc([0.5, 0.8, 0.8, 0.9], r)
    case = [A, c1, assoc(c1[:J], explored)]
    sm1 = 0.023065625
    best = min(sm([e, e, A], case, p) for p in range(3))
    assert best > sm1 / 2 + sm1 / np.sqrt(2)
    assert lib.n_cases == 2 and tuner.stats.created == 2
    np.testing.assert_allclose(lib.cases[1, 0], e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[1, 1, :J], e[:J], rtol=0, atol=1e-12)
    assert_params(params, lib.cases[1, 1, J:])


def test_explore_starts_from_the_installed_position_not_the_matched_one(
    percept: PerceptFactory,
) -> None:
    # The seeded case matches p = 1 (SM 0.02) and installs C(2)'s outputs
    # [0.5, 0.5, 0.5, 0.1]; C(1)'s are [0.5]*4. Bin 6 of every parameter is the best
    # (0.9); the used bins 4, 4, 4, 0 fall to 0.5 + 0.3·(0.3 − 0.5) = 0.44 on the bad
    # interval (ρ = 0.7), so select-best draws bin 6's centre 0.8125:
    #   C_out(2) = 0.3 · [0.5, 0.5, 0.5, 0.1] + 0.7 · 0.8125
    lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
    lib.rewards[0, 0, :, 6] = 0.9
    tuner = SinsTuner(make_config(max_cases=1, adaptation="select-best"), lib)
    body = ScriptedBody(script(percept, [FIRST, BAD]))
    start(tuner, body)
    assert_params(drive(tuner, body, 1), [0.5, 0.5, 0.5, 0.1])
    drive(tuner, body, 1)
    assert tuner.stats.explored == 1
    np.testing.assert_allclose(
        lib.cases[0, 2, J:], [0.71875, 0.71875, 0.71875, 0.59875], rtol=0, atol=1e-12
    )
    np.testing.assert_array_equal(lib.cases[0, 1, J:], INITIAL)
    np.testing.assert_allclose(lib.rewards[0, 0, np.arange(4), [4, 4, 4, 0]], 0.44, atol=1e-12)


def test_reward_scope_position_keeps_one_table_per_position(percept: PerceptFactory) -> None:
    tuner = SinsTuner(make_config(reward_scope="position"))
    body = ScriptedBody(script(percept, [FIRST, GOOD]))
    start(tuner, body)
    drive(tuner, body, 2)
    rewards = tuner.library.rewards[0]  # (S, K, bins)
    bins = np.floor(random_outputs() * 8).astype(int)
    expected = np.full((4, 8), 0.5)
    expected[np.arange(4), bins] = 0.59
    np.testing.assert_allclose(rewards[1], expected, rtol=0, atol=1e-12)  # the slot of q = 1
    np.testing.assert_allclose(rewards[2], expected, rtol=0, atol=1e-12)  # copied on extension
    np.testing.assert_array_equal(rewards[0], 0.5)
    np.testing.assert_array_equal(rewards[3:], 0.5)


# ------------------------------------------------------------------ create, or not


def seeded(max_cases: int, used: int, mean: float, var: float) -> CaseLibrary:
    """One case whose best position against E = [A] is p = 1 with SM = 0.2²/2 = 0.02:
    SM(p) = |A − C(p)|²/(p + 1) = 3.0625, 0.02, 0.16/3."""
    config = make_config(max_cases=max_cases)
    lib = CaseLibrary(LibraryShape.from_config(config.cbr, config.ranges))
    lib.add_case(
        np.array(
            [
                assoc([0.0, 0.0, 0.0, 0.0], INITIAL),
                assoc([0.25, 1.0, 1.0, 0.8], INITIAL),
                assoc([0.25, 1.0, 1.0, 1.0], [0.5, 0.5, 0.5, 0.1]),
            ]
        )
    )
    lib.match_used[0], lib.match_mean[0], lib.match_var[0] = used, mean, var
    return lib


def one_cycle(percept: PerceptFactory, lib: CaseLibrary) -> tuple[SinsTuner, SchemaParams]:
    tuner = SinsTuner(make_config(max_cases=lib.shape.max_cases), lib)
    body = ScriptedBody(script(percept, [FIRST]))
    start(tuner, body)
    return tuner, drive(tuner, body, 1)


def test_match_worse_than_mean_plus_sd_creates_a_case(percept: PerceptFactory) -> None:
    # mean 0.01, sd 0.005: threshold 0.015 < SM 0.02
    tuner, params = one_cycle(percept, seeded(max_cases=5, used=2, mean=0.01, var=0.000025))
    lib = tuner.library
    assert lib.n_cases == 2
    assert lib.lengths[1] == 2
    np.testing.assert_allclose(lib.cases[1, 0], A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[1, 1], assoc(A[:J], random_outputs()), atol=1e-12)
    assert (lib.match_used[1], lib.match_mean[1], lib.match_var[1]) == (1, 0.0, 0.0)
    assert_params(params, random_outputs())


def test_match_within_mean_plus_sd_reuses_the_case(percept: PerceptFactory) -> None:
    # mean 0.015, sd 0.01: threshold 0.025 > SM 0.02
    tuner, params = one_cycle(percept, seeded(max_cases=5, used=2, mean=0.015, var=0.0001))
    lib = tuner.library
    assert lib.n_cases == 1
    # mean' = (2·0.015 + 0.02)/3 = 1/60
    # var'  = ½·0.0001 + (1/60 − 0.015)² + (0.02 − 1/60)²/2 = 0.00005 + 1/360000 + 1/180000
    assert lib.match_used[0] == 3
    assert lib.match_mean[0] == pytest.approx(1 / 60, abs=1e-12)
    assert lib.match_var[0] == pytest.approx(0.00005 + 3 / 360000, abs=1e-12)
    # matched p = 1, so C(2)'s outputs are installed: Noise-Persistence 1 + 19·0.1 = 2.9
    assert_params(params, [0.5, 0.5, 0.5, 0.1])
    assert params.noise_persistence == pytest.approx(2.9, abs=1e-12)


def test_one_past_match_is_never_poor(percept: PerceptFactory) -> None:
    tuner, params = one_cycle(percept, seeded(max_cases=5, used=1, mean=0.0, var=0.0))
    assert tuner.library.n_cases == 1
    assert_params(params, [0.5, 0.5, 0.5, 0.1])


def test_full_library_never_creates(percept: PerceptFactory) -> None:
    tuner, params = one_cycle(percept, seeded(max_cases=1, used=2, mean=0.01, var=0.000025))
    lib = tuner.library
    assert lib.full and lib.n_cases == 1
    assert tuner.stats.created == 0
    assert lib.match_used[0] == 3  # the poor match is used, and counted
    assert_params(params, [0.5, 0.5, 0.5, 0.1])


# ------------------------------------------------------------------ reward modes, motion


def bad_run(percept: PerceptFactory, intervals: Sequence[Interval], **cbr: Any) -> SinsTuner:
    tuner = SinsTuner(make_config(**cbr))
    body = ScriptedBody(script(percept, intervals))
    start(tuner, body)
    drive(tuner, body, len(intervals))
    return tuner


def test_without_external_reward_nothing_is_ever_explored(percept: PerceptFactory) -> None:
    script_ = [FIRST, BAD, BAD, Interval(dx=0.0, bumps=2), Interval(dx=-0.05, bumps=1)]
    external = bad_run(percept, script_)
    assert external.stats.explored >= 1  # the same script does explore with reward
    tuner = bad_run(percept, script_, reward="none")
    assert tuner.stats.explored == 0 and tuner.stats.bad == 0
    assert tuner.stats.reinforced == 4  # every interval after the first counts as good
    n = tuner.library.n_cases
    np.testing.assert_array_equal(tuner.library.rewards[:n], 0.5)  # no reward, no table


def test_motion_towards_goal_judges_dithering_bad_and_speed_judges_it_good(
    percept: PerceptFactory,
) -> None:
    dither = Interval(dx=0.0, dy=0.05, dither=True)  # full speed, no progress
    towards = bad_run(percept, [FIRST, dither])
    assert (towards.stats.good, towards.stats.bad) == (0, 1)
    speed = bad_run(percept, [FIRST, dither], motion="speed")
    assert (speed.stats.good, speed.stats.bad) == (1, 0)


@pytest.mark.parametrize(
    ("earned", "mode", "good"),
    [
        (0.9, "threshold", True),  # ρ = 0.2 ≤ 0.5
        (0.9, "expected", False),  # reward 0.8 < 0.9 earned by those values here
        (0.7, "expected", True),  # reward 0.8 ≥ 0.7
    ],
)
def test_good_outcome_modes(percept: PerceptFactory, earned: float, mode: str, good: bool) -> None:
    # the seeded case installs [0.5, 0.5, 0.5, 0.1]: bins 4, 4, 4, 0 of 8
    lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
    lib.rewards[0, 0, np.arange(4), [4, 4, 4, 0]] = earned
    tuner = SinsTuner(make_config(max_cases=1, good_outcome=mode), lib)
    body = ScriptedBody(script(percept, [FIRST, GOOD]))  # interval 2: ρ = 0.2, no bump
    start(tuner, body)
    drive(tuner, body, 2)
    assert (tuner.stats.good, tuner.stats.bad) == ((1, 0) if good else (0, 1))


def test_begin_trial_restarts_from_the_initial_parameters(percept: PerceptFactory) -> None:
    tuner = SinsTuner(make_config())
    body = ScriptedBody(script(percept, [FIRST, GOOD]))
    start(tuner, body)
    drive(tuner, body, 2)
    tuner.end_trial(reached=False)
    assert tuner.library.experience == 1
    body = ScriptedBody(script(percept, [FIRST]))
    assert_params(start(tuner, body), INITIAL)
    assert tuner.history.length == 0
    assert tuner.library.n_cases == 1  # the library is carried over


# ------------------------------------------------------------------ simulated learning runs


def learn(world: World, seed: int, trials: int = 3) -> tuple[bytes, list[float]]:
    config = SinsConfig(trial=TrialConfig(time_limit=20.0))  # the default configuration
    tuner = SinsTuner(config)
    times = [r.result.time for r in iter_trials(world, config, tuner, trials=trials, seed=seed)]
    return library_bytes(tuner.library), times


def test_same_seed_gives_the_same_library_bytes(tiny_world: World) -> None:
    first, times_a = learn(tiny_world, seed=5)
    second, times_b = learn(tiny_world, seed=5)
    assert first == second
    assert times_a == times_b
    other, _ = learn(tiny_world, seed=6)
    assert other != first  # the seed matters: the test can tell runs apart


def test_experience_increments_per_trial(tiny_world: World) -> None:
    config = SinsConfig(trial=TrialConfig(time_limit=5.0))
    tuner = SinsTuner(config)
    tuner.library.experience = 7  # as if loaded from a library with 7 trials
    records = list(iter_trials(tiny_world, config, tuner, trials=3, seed=1, experience_start=7))
    assert [r.experience for r in records] == [8, 9, 10]
    assert tuner.library.experience == 10
    assert all(r.n_cases >= 1 for r in records)
    assert [r.n_cases for r in records] == sorted(r.n_cases for r in records)


# ------------------------------------------------------------------ the default's departures


def test_trial_exploration_installs_the_explored_outputs_and_keeps_the_case(
    percept: PerceptFactory,
) -> None:
    # As test_bad_outcome_explores_the_installed_outputs, with exploration: trial. The
    # explored outputs 0.3·r + 0.7·centre(r) are installed for the next interval, but
    # the case's C(2) keeps r until they have proved good.
    tuner = SinsTuner(make_config(adaptation="select-best", exploration="trial"))
    body = ScriptedBody(script(percept, [FIRST, GOOD, BAD, GOOD]))
    start(tuner, body)
    drive(tuner, body, 2)
    params = drive(tuner, body, 1)
    lib = tuner.library
    r = random_outputs()
    explored = 0.3 * r + 0.7 * (np.floor(r * 8) + 0.5) / 8
    assert_params(params, explored)
    np.testing.assert_allclose(lib.cases[0, 2, J:], r, rtol=0, atol=1e-12)  # unchanged
    assert tuner.stats.explored == 1
    # Interval 4 under the explored outputs is good (ρ = 0.2): they replace C(2)'s, and
    # reinforcement (E(0) carries them) leaves them there.
    drive(tuner, body, 1)
    np.testing.assert_allclose(lib.cases[0, 2, J:], explored, rtol=0, atol=1e-12)
    assert tuner.stats.good == 2 and tuner.stats.reinforced == 2


def test_failed_trial_leaves_the_case_and_explores_again_from_it(
    percept: PerceptFactory,
) -> None:
    tuner = SinsTuner(make_config(adaptation="select-best", exploration="trial"))
    body = ScriptedBody(script(percept, [FIRST, GOOD, BAD, BAD]))
    start(tuner, body)
    drive(tuner, body, 3)
    params = drive(tuner, body, 1)  # the trial's interval was bad too
    lib = tuner.library
    r = random_outputs()
    np.testing.assert_allclose(lib.cases[0, 2, J:], r, rtol=0, atol=1e-12)  # still r
    assert tuner.stats.explored == 2
    # the new trial starts from C(2) = r again: 0.3·r + 0.7·(some bin centre), ρ = 0.7
    tried = unit(params)
    bins = ((tried - 0.3 * r) / 0.7) * 8 - 0.5
    np.testing.assert_allclose(bins, np.round(bins), rtol=0, atol=1e-9)


def test_default_reward_prior_is_optimistic(percept: PerceptFactory) -> None:
    config = SinsConfig()
    assert config.cbr.reward_prior == 1.0 and config.cbr.exploration == "trial"
    tuner = SinsTuner(config)
    body = ScriptedBody(script(percept, [FIRST, GOOD]))
    start(tuner, body)
    drive(tuner, body, 1)
    np.testing.assert_array_equal(tuner.library.rewards[0, 0], 1.0)  # a new case's table
    drive(tuner, body, 1)
    # the bins that held r: 1.0 + 0.3 · ((1 − 0.2) − 1.0) = 0.94
    bins = np.floor(random_outputs() * 8).astype(int)
    expected = np.ones((4, 8))
    expected[np.arange(4), bins] = 0.94
    np.testing.assert_allclose(tuner.library.rewards[0, 0], expected, rtol=0, atol=1e-12)


def test_explore_after_waits_for_consecutive_bad_intervals(percept: PerceptFactory) -> None:
    lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
    tuner = SinsTuner(make_config(max_cases=1, adaptation="select-best", explore_after=2), lib)
    body = ScriptedBody(script(percept, [FIRST, BAD, BAD, GOOD, BAD]))
    start(tuner, body)
    drive(tuner, body, 2)  # one bad interval: not yet
    assert (tuner.stats.bad, tuner.stats.explored) == (1, 0)
    np.testing.assert_array_equal(lib.cases[0, 2, J:], [0.5, 0.5, 0.5, 0.1])
    drive(tuner, body, 1)  # the second in a row: explore
    assert (tuner.stats.bad, tuner.stats.explored) == (2, 1)
    drive(tuner, body, 2)  # a good interval resets the count
    assert (tuner.stats.bad, tuner.stats.explored) == (3, 1)


def test_commit_better_keeps_a_good_trial_that_earns_less_than_expected(
    percept: PerceptFactory,
) -> None:
    # The case's own outputs (bins 4, 4, 4, 0) are rated 1.0; the bad interval (ρ = 0.7)
    # lowers them to 1 + 0.3·(0.3 − 1) = 0.79, the bar. The trial's interval is good but
    # slow (0.3 m/s: ρ = 0.4, reward 0.6 < 0.79): with commit: good the case takes the
    # trial's outputs; with commit: better it does not, and only reinforcement (as after
    # any good interval) moves C(2) λ/3 = 0.3 of the way towards what was used.
    slow = Interval(dx=0.03, near=12)
    for commit, kept in (("better", True), ("good", False)):
        lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
        lib.rewards[0, 0] = 1.0
        tuner = SinsTuner(
            make_config(max_cases=1, adaptation="select-best", exploration="trial", commit=commit),
            lib,
        )
        body = ScriptedBody(script(percept, [FIRST, BAD, slow]))
        start(tuner, body)
        p = drive(tuner, body, 2)
        assert tuner.stats.explored == 1
        tried = unit(p)
        own = np.array([0.5, 0.5, 0.5, 0.1])
        assert not np.allclose(tried, own)
        drive(tuner, body, 1)
        assert tuner.stats.good == 1
        want = own + 0.3 * (tried - own) if kept else tried
        np.testing.assert_allclose(lib.cases[0, 2, J:], want, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ escapes (stuck_hold)


def test_outputs_explored_while_stuck_stay_on_trial_for_stuck_hold_intervals(
    percept: PerceptFactory,
) -> None:
    """Stuck after two intervals without progress (``stuck_window: 2``): the outputs
    explored then stay installed for three intervals and are judged once, by the mean ρ;
    without a hold every bad interval explores."""

    held = stuck_run(percept, 3)[1]
    # Cycle 3 (index 2): two intervals without progress, stuck; the case explores.
    assert [r.action for r in held[2:7]] == ["explore", "none", "none", "explore", "none"]
    explored = held[2].gains_next
    assert held[3].gains_used == held[4].gains_used == explored
    assert held[4].gains_next == explored  # still on trial: nothing retrieved or learned
    assert held[5].rho == pytest.approx(1.0)  # not one step away from the anchor
    assert held[5].gains_next != explored
    plain = stuck_run(percept, 1)[1]
    assert [r.action for r in plain[2:7]] == ["explore"] * 5


def stuck_run(
    percept: PerceptFactory, hold: int, table: str = "case", cycles: int = 8
) -> tuple[SinsTuner, list[CycleRecord]]:
    """A full-speed interval, then intervals without moving, ``stuck_window: 2``."""
    cbr = {"stuck_window": 2, "stuck_hold": hold, "stuck_table": table}
    body = ScriptedBody(script(percept, [FIRST] + [Interval(dx=0.0)] * cycles))
    tuner = SinsTuner(SinsConfig.model_validate({"cbr": cbr}))
    start(tuner, body)
    records: list[CycleRecord] = []
    tuner.on_cycle = records.append
    drive(tuner, body, cycles)
    return tuner, records


def test_a_shared_escape_table_takes_the_held_outcomes(percept: PerceptFactory) -> None:
    """With ``stuck_table: shared`` the hold judged at cycle 6 (mean ρ = 1: no step away)
    lowers the escape table's bins of the held outputs, and leaves the case's table."""
    before, _ = stuck_run(percept, 3, "shared", cycles=5)
    tuner, records = stuck_run(percept, 3, "shared", cycles=6)
    np.testing.assert_array_equal(before._escape, np.ones((4, 8)))  # nothing judged yet
    assert records[5].action == "explore" and records[5].rho == pytest.approx(1.0)
    bins = np.minimum((unit(SchemaParams(*records[5].gains_used)) * 8).astype(int), 7)
    expected = np.ones((4, 8))
    expected[np.arange(4), bins] = 1.0 + 0.3 * (0.0 - 1.0)  # R ← R + rate·(r − R), r = 0
    np.testing.assert_allclose(tuner._escape, expected, atol=1e-9)
    n = records[5].case
    np.testing.assert_array_equal(tuner.library.rewards[n], before.library.rewards[n])
