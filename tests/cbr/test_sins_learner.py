"""``SinsLearner``: paper Algorithm 1 over a scripted fake ``Body``, checked cycle by cycle
against hand-worked numbers, then determinism and experience on a tiny simulated world.

The fake body replays scripted poses (it ignores the commanded velocity), ``dt = 0.1``,
``v_max = 0.5``; with the default ``control_interval = 1`` a CBR cycle runs every ten
steps. The goal is far along +x, so a step of 0.05 m in +x is full speed towards it.
The learner is driven as the trial loop drives it (:class:`Loop`: the bookkeeping of
``sins.agent.trial.TrialRun``, with the learner's random stream given directly), and
once by ``TrialRun`` itself.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from sins.agent.body import Body, Percept
from sins.agent.intervals import IntervalBook
from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams
from sins.agent.perception import Perceiver
from sins.agent.trial import TrialRun
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.library import CaseLibrary, LibraryShape, library_bytes
from sins.cbr.settings import SinsSettings
from sins.cbr.trace import CycleRecord
from sins.config import SinsConfig, TrialConfig, resolve_preset
from sins.momentum.rules import STEADY, step
from sins.momentum.situation import Situation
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


class Loop:
    """The trial loop's bookkeeping of control intervals (``TrialRun``'s, with
    :class:`~sins.agent.intervals.IntervalBook`) over a scripted body: the first percept
    begins the trial and is counted, not added; every later one is added, and the one
    that closes an interval hands it to the learner (``end_interval``)."""

    def __init__(self, learner: SinsLearner, percepts: Sequence[Percept]) -> None:
        self.learner = learner
        self.body = ScriptedBody(percepts)
        self.book = IntervalBook(1)
        self.interval: Perceiver | None = None
        self.params = SchemaParams()

    def start(self, seed: int | np.random.Generator = SEED) -> SchemaParams:
        """Begin the trial with the learner's stream ``default_rng(seed)`` (or ``seed``,
        a stream); the gains of its first steps."""
        first, body, learner = self.body.sense(), self.body, self.learner
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.params = learner.begin_trial(GOAL, first, body.v_max, rng)
        assert learner.intervals is not None
        self.interval = self.book.begin(0, learner.intervals, body.v_max, body.dt, first, GOAL)
        return self.params

    def observe(self) -> SchemaParams:
        """One step of the loop: sense, count the percept into the interval (and let the
        learner decide when it closes one), act; the gains of the step."""
        percept = self.body.sense()
        assert self.interval is not None, "start() first"
        if self.book.step_one(percept):
            self.params = self.learner.end_interval(self.interval, percept)
            self.book.close(0, percept)
        self.body.act(np.zeros(2))
        return self.params

    def drive(self, cycles: int) -> SchemaParams:
        """Run the loop until ``cycles`` more CBR cycles ran; return the parameters
        installed by the last one."""
        target = self.learner.stats.cycles + cycles
        params = None
        while self.learner.stats.cycles < target:
            params = self.observe()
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


def make_config(**settings: Any) -> SinsConfig:
    """The ``paper`` configuration (the rules these hand-worked cycles pin), with overrides
    of its learner's ``settings``."""
    config = resolve_preset({"preset": "paper", "learner": settings}, "test")
    return SinsConfig.model_validate(config)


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


def test_the_trial_loop_drives_the_learner_as_the_loop_here_does(
    percept: PerceptFactory,
) -> None:
    """``TrialRun`` over the scripted body hands the learner the intervals :class:`Loop`
    hands it (the learner's stream is the second child of the trial's)."""
    steps = script(percept, [FIRST, GOOD, BAD, GOOD, BAD, Interval(dx=0.0)])
    config = make_config(adaptation="select-best", exploration="trial")
    cycles = 6
    learners = [SinsLearner(config), SinsLearner(config)]
    traces: list[list[CycleRecord]] = [[], []]
    for learner, trace in zip(learners, traces, strict=True):
        learner.on_cycle = trace.append
    loop = Loop(learners[0], steps)
    loop.start(np.random.default_rng(SEED).spawn(2)[1])
    by_loop = [loop.observe() for _ in range(10 * cycles + 1)]
    body = ScriptedBody(steps)
    navigator = Navigator(config.navigator, V_MAX, np.random.default_rng(0), dt=DT)
    trial = TrialRun(
        body, GOAL, navigator, learners[1], time_limit=100.0, goal_tolerance=0.5,
        safety_margin=0.15,
    )
    trial.begin(np.random.default_rng(SEED))
    by_trial = []
    for _ in range(10 * cycles + 1):
        trial.step()
        by_trial.append(trial.params)
    assert learners[0].stats == learners[1].stats and learners[0].stats.cycles == cycles
    assert learners[0].stats.explored >= 1 and learners[0].stats.created >= 1
    assert by_loop == by_trial
    assert traces[0] == traces[1]
    assert library_bytes(learners[0].library) == library_bytes(learners[1].library)


def test_first_cycle_creates_a_case_of_two_associations(percept: PerceptFactory) -> None:
    learner = SinsLearner(make_config())
    loop = Loop(learner, script(percept, [FIRST]))
    assert_params(loop.start(), INITIAL)
    # the nine steps before the interval ends keep the initial parameters
    for _ in range(10):
        assert_params(loop.observe(), INITIAL)
    assert learner.stats.cycles == 0
    params = loop.observe()  # step 10: the interval's end
    lib = learner.library
    r = random_outputs()
    assert lib.n_cases == 1
    assert lib.lengths[0] == 2
    np.testing.assert_allclose(lib.cases[0, 0], A, rtol=0, atol=1e-12)  # C(0): what happened
    np.testing.assert_allclose(lib.cases[0, 1], assoc(A[:J], r), rtol=0, atol=1e-12)
    assert_params(params, r)  # C(1)'s outputs are installed
    assert (lib.match_used[0], lib.match_mean[0], lib.match_var[0]) == (1, 0.0, 0.0)
    assert lib.pred_used[0] == 0
    assert learner.stats.created == 1
    assert learner.stats.reinforced == learner.stats.explored == 0


def test_good_outcome_reinforces_and_extends_before_retrieval(percept: PerceptFactory) -> None:
    learner = SinsLearner(make_config())
    loop = Loop(learner, script(percept, [FIRST, GOOD]))
    loop.start()
    loop.drive(1)
    params = loop.drive(1)
    lib = learner.library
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
    assert learner.stats.good == 1 and learner.stats.reinforced == 1 and learner.stats.extended == 1


def test_bad_outcome_explores_the_installed_outputs(percept: PerceptFactory) -> None:
    learner = SinsLearner(make_config(adaptation="select-best"))
    loop = Loop(learner, script(percept, [FIRST, GOOD, BAD]))
    loop.start()
    loop.drive(2)
    params = loop.drive(1)
    lib = learner.library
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
    assert learner.stats.bad == 1 and learner.stats.explored == 1
    # Then retrieval: E = [e, e, A] with e = [0.5, 0.8, 0.8, 0.9 | r]; the best position
    # p = 2 scores (2 · 0.04613125 + |r − C_out(2)|²)/3 ≥ 0.03075, worse than
    # mean + sd = sm1/2 + sm1/√2 ≈ 0.02784 of the case's two matches → a new case.
    e = assoc([0.5, 0.8, 0.8, 0.9], r)
    case = [A, c1, assoc(c1[:J], explored)]
    sm1 = 0.023065625
    best = min(sm([e, e, A], case, p) for p in range(3))
    assert best > sm1 / 2 + sm1 / np.sqrt(2)
    assert lib.n_cases == 2 and learner.stats.created == 2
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
    learner = SinsLearner(make_config(max_cases=1, adaptation="select-best"), lib)
    loop = Loop(learner, script(percept, [FIRST, BAD]))
    loop.start()
    assert_params(loop.drive(1), [0.5, 0.5, 0.5, 0.1])
    loop.drive(1)
    assert learner.stats.explored == 1
    np.testing.assert_allclose(
        lib.cases[0, 2, J:], [0.71875, 0.71875, 0.71875, 0.59875], rtol=0, atol=1e-12
    )
    np.testing.assert_array_equal(lib.cases[0, 1, J:], INITIAL)
    np.testing.assert_allclose(lib.rewards[0, 0, np.arange(4), [4, 4, 4, 0]], 0.44, atol=1e-12)


# ------------------------------------------------------------------ create, or not


def seeded(max_cases: int, used: int, mean: float, var: float) -> CaseLibrary:
    """One case whose best position against E = [A] is p = 1 with SM = 0.2²/2 = 0.02:
    SM(p) = |A − C(p)|²/(p + 1) = 3.0625, 0.02, 0.16/3."""
    config = make_config(max_cases=max_cases)
    assert isinstance(config.learner, SinsSettings)
    lib = CaseLibrary(LibraryShape.from_config(config.learner, config.ranges))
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


def one_cycle(percept: PerceptFactory, lib: CaseLibrary) -> tuple[SinsLearner, SchemaParams]:
    learner = SinsLearner(make_config(max_cases=lib.shape.max_cases), lib)
    loop = Loop(learner, script(percept, [FIRST]))
    loop.start()
    return learner, loop.drive(1)


def test_match_worse_than_mean_plus_sd_creates_a_case(percept: PerceptFactory) -> None:
    # mean 0.01, sd 0.005: threshold 0.015 < SM 0.02
    learner, params = one_cycle(percept, seeded(max_cases=5, used=2, mean=0.01, var=0.000025))
    lib = learner.library
    assert lib.n_cases == 2
    assert lib.lengths[1] == 2
    np.testing.assert_allclose(lib.cases[1, 0], A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lib.cases[1, 1], assoc(A[:J], random_outputs()), atol=1e-12)
    assert (lib.match_used[1], lib.match_mean[1], lib.match_var[1]) == (1, 0.0, 0.0)
    assert_params(params, random_outputs())


def test_match_within_mean_plus_sd_reuses_the_case(percept: PerceptFactory) -> None:
    # mean 0.015, sd 0.01: threshold 0.025 > SM 0.02
    learner, params = one_cycle(percept, seeded(max_cases=5, used=2, mean=0.015, var=0.0001))
    lib = learner.library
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
    learner, params = one_cycle(percept, seeded(max_cases=5, used=1, mean=0.0, var=0.0))
    assert learner.library.n_cases == 1
    assert_params(params, [0.5, 0.5, 0.5, 0.1])


def test_full_library_never_creates(percept: PerceptFactory) -> None:
    learner, params = one_cycle(percept, seeded(max_cases=1, used=2, mean=0.01, var=0.000025))
    lib = learner.library
    assert lib.full and lib.n_cases == 1
    assert learner.stats.created == 0
    assert lib.match_used[0] == 3  # the poor match is used, and counted
    assert_params(params, [0.5, 0.5, 0.5, 0.1])


# ------------------------------------------------------------------ reward modes, outcome


def bad_run(percept: PerceptFactory, intervals: Sequence[Interval], **settings: Any) -> SinsLearner:
    learner = SinsLearner(make_config(**settings))
    loop = Loop(learner, script(percept, intervals))
    loop.start()
    loop.drive(len(intervals))
    return learner


def test_without_external_reward_nothing_is_ever_explored(percept: PerceptFactory) -> None:
    script_ = [FIRST, BAD, BAD, Interval(dx=0.0, bumps=2), Interval(dx=-0.05, bumps=1)]
    external = bad_run(percept, script_)
    assert external.stats.explored >= 1  # the same script does explore with reward
    learner = bad_run(percept, script_, reward="none")
    assert learner.stats.explored == 0 and learner.stats.bad == 0
    assert learner.stats.reinforced == 4  # every interval after the first counts as good
    n = learner.library.n_cases
    np.testing.assert_array_equal(learner.library.rewards[:n], 0.5)  # no reward, no table


def test_motion_towards_goal_judges_dithering_bad(percept: PerceptFactory) -> None:
    dither = Interval(dx=0.0, dy=0.05, dither=True)  # full speed, no progress
    towards = bad_run(percept, [FIRST, dither])
    assert (towards.stats.good, towards.stats.bad) == (0, 1)


def test_a_good_outcome_is_the_threshold_whatever_the_table_expects(
    percept: PerceptFactory,
) -> None:
    # the seeded case installs [0.5, 0.5, 0.5, 0.1]: bins 4, 4, 4, 0 of 8
    lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
    lib.rewards[0, 0, np.arange(4), [4, 4, 4, 0]] = 0.9  # more than the reward 0.8 earned
    learner = SinsLearner(make_config(max_cases=1), lib)
    loop = Loop(learner, script(percept, [FIRST, GOOD]))  # interval 2: ρ = 0.2, no bump
    loop.start()
    loop.drive(2)
    assert (learner.stats.good, learner.stats.bad) == (1, 0)  # ρ = 0.2 ≤ 0.5


def test_begin_trial_restarts_from_the_initial_parameters(percept: PerceptFactory) -> None:
    learner = SinsLearner(make_config())
    loop = Loop(learner, script(percept, [FIRST, GOOD]))
    loop.start()
    loop.drive(2)
    learner.end_trial(reached=False)
    assert learner.library.experience == 1
    assert_params(Loop(learner, script(percept, [FIRST])).start(), INITIAL)
    assert learner.history.length == 0
    assert learner.library.n_cases == 1  # the library is carried over


# ------------------------------------------------------------------ simulated learning runs


def learn(world: World, seed: int, trials: int = 3) -> tuple[bytes, list[float]]:
    config = SinsConfig(trial=TrialConfig(time_limit=20.0))  # the default configuration
    learner = SinsLearner(config)
    times = [r.result.time for r in iter_trials(world, config, learner, trials=trials, seed=seed)]
    return library_bytes(learner.library), times


def test_same_seed_gives_the_same_library_bytes(tiny_world: World) -> None:
    first, times_a = learn(tiny_world, seed=5)
    second, times_b = learn(tiny_world, seed=5)
    assert first == second
    assert times_a == times_b
    other, _ = learn(tiny_world, seed=6)
    assert other != first  # the seed matters: the test can tell runs apart


def test_experience_increments_per_trial(tiny_world: World) -> None:
    config = SinsConfig(trial=TrialConfig(time_limit=5.0))
    learner = SinsLearner(config)
    learner.library.experience = 7  # as if loaded from a library with 7 trials
    records = list(iter_trials(tiny_world, config, learner, trials=3, seed=1, experience_start=7))
    assert [r.experience for r in records] == [8, 9, 10]
    assert learner.library.experience == 10
    assert all(r.n_cases >= 1 for r in records)
    assert [r.n_cases for r in records] == sorted(r.n_cases for r in records)


# ------------------------------------------------------------------ the default's departures


def test_trial_exploration_installs_the_explored_outputs_and_keeps_the_case(
    percept: PerceptFactory,
) -> None:
    # As test_bad_outcome_explores_the_installed_outputs, with exploration: trial. The
    # explored outputs 0.3·r + 0.7·centre(r) are installed for the next interval, but
    # the case's C(2) keeps r until they have proved good.
    learner = SinsLearner(make_config(adaptation="select-best", exploration="trial"))
    loop = Loop(learner, script(percept, [FIRST, GOOD, BAD, GOOD]))
    loop.start()
    loop.drive(2)
    params = loop.drive(1)
    lib = learner.library
    r = random_outputs()
    explored = 0.3 * r + 0.7 * (np.floor(r * 8) + 0.5) / 8
    assert_params(params, explored)
    np.testing.assert_allclose(lib.cases[0, 2, J:], r, rtol=0, atol=1e-12)  # unchanged
    assert learner.stats.explored == 1
    # Interval 4 under the explored outputs is good (ρ = 0.2): they replace C(2)'s, and
    # reinforcement (E(0) carries them) leaves them there.
    loop.drive(1)
    np.testing.assert_allclose(lib.cases[0, 2, J:], explored, rtol=0, atol=1e-12)
    assert learner.stats.good == 2 and learner.stats.reinforced == 2


def test_failed_trial_leaves_the_case_and_explores_again_from_it(
    percept: PerceptFactory,
) -> None:
    learner = SinsLearner(make_config(adaptation="select-best", exploration="trial"))
    loop = Loop(learner, script(percept, [FIRST, GOOD, BAD, BAD]))
    loop.start()
    loop.drive(3)
    params = loop.drive(1)  # the trial's interval was bad too
    lib = learner.library
    r = random_outputs()
    np.testing.assert_allclose(lib.cases[0, 2, J:], r, rtol=0, atol=1e-12)  # still r
    assert learner.stats.explored == 2
    # the new trial starts from C(2) = r again: 0.3·r + 0.7·(some bin centre), ρ = 0.7
    tried = unit(params)
    bins = ((tried - 0.3 * r) / 0.7) * 8 - 0.5
    np.testing.assert_allclose(bins, np.round(bins), rtol=0, atol=1e-9)


def test_default_reward_prior_is_optimistic(percept: PerceptFactory) -> None:
    config = SinsConfig()
    assert isinstance(config.learner, SinsSettings)
    assert config.learner.reward_prior == 1.0 and config.learner.exploration == "trial"
    learner = SinsLearner(config)
    loop = Loop(learner, script(percept, [FIRST, GOOD]))
    loop.start()
    loop.drive(1)
    np.testing.assert_array_equal(learner.library.rewards[0, 0], 1.0)  # a new case's table
    loop.drive(1)
    # the bins that held r: 1.0 + 0.3 · ((1 − 0.2) − 1.0) = 0.94
    bins = np.floor(random_outputs() * 8).astype(int)
    expected = np.ones((4, 8))
    expected[np.arange(4), bins] = 0.94
    np.testing.assert_allclose(learner.library.rewards[0, 0], expected, rtol=0, atol=1e-12)


def test_explore_after_waits_for_consecutive_bad_intervals(percept: PerceptFactory) -> None:
    lib = seeded(max_cases=1, used=1, mean=0.0, var=0.0)
    learner = SinsLearner(make_config(max_cases=1, adaptation="select-best", explore_after=2), lib)
    loop = Loop(learner, script(percept, [FIRST, BAD, BAD, GOOD, BAD]))
    loop.start()
    loop.drive(2)  # one bad interval: not yet
    assert (learner.stats.bad, learner.stats.explored) == (1, 0)
    np.testing.assert_array_equal(lib.cases[0, 2, J:], [0.5, 0.5, 0.5, 0.1])
    loop.drive(1)  # the second in a row: explore
    assert (learner.stats.bad, learner.stats.explored) == (2, 1)
    loop.drive(2)  # a good interval resets the count
    assert (learner.stats.bad, learner.stats.explored) == (3, 1)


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
        learner = SinsLearner(
            make_config(max_cases=1, adaptation="select-best", exploration="trial", commit=commit),
            lib,
        )
        loop = Loop(learner, script(percept, [FIRST, BAD, slow]))
        loop.start()
        p = loop.drive(2)
        assert learner.stats.explored == 1
        tried = unit(p)
        own = np.array([0.5, 0.5, 0.5, 0.1])
        assert not np.allclose(tried, own)
        loop.drive(1)
        assert learner.stats.good == 1
        want = own + 0.3 * (tried - own) if kept else tried
        np.testing.assert_allclose(lib.cases[0, 2, J:], want, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ Learning Momentum's step


def stepped(r: np.ndarray, draws: np.ndarray) -> np.ndarray:
    """``r`` plus the steady table's progress step of the four ``draws``, in [0, 1]."""
    return np.clip(r + step(STEADY[Situation.PROGRESS], draws), 0.0, 1.0)


def test_momentum_installs_the_case_outputs_plus_one_step_of_the_situation(
    percept: PerceptFactory,
) -> None:
    """``momentum: steady``: the first interval made progress, so the new case's C(1)
    outputs (the stream's first four draws) are installed plus a draw of the progress
    row (the next four): goal gain up, noise down, obstacle gain and persistence as
    they are. The step is not written into the case."""
    learner = SinsLearner(make_config(momentum="steady"))
    loop = Loop(learner, script(percept, [FIRST]))
    loop.start()
    params = loop.drive(1)
    draws = np.random.default_rng(SEED).random(8)
    r = draws[:4]
    installed = stepped(r, draws[4:])
    assert_params(params, installed)
    assert installed[1] > r[1] and installed[2] <= r[2]
    assert installed[0] == r[0] and installed[3] == r[3]
    np.testing.assert_allclose(learner.library.cases[0, 1, J:], r, rtol=0, atol=1e-12)


def test_a_good_interval_keeps_the_step_in_the_case(percept: PerceptFactory) -> None:
    """The good second interval reinforces C(1) towards the gains used, the case's own
    plus the step: C_out(1) += λ/(q+1) · (used − C_out(1)), λ = 0.9, q = 1."""
    learner = SinsLearner(make_config(momentum="steady"))
    loop = Loop(learner, script(percept, [FIRST, GOOD]))
    loop.start()
    loop.drive(2)
    draws = np.random.default_rng(SEED).random(8)
    r, used = draws[:4], stepped(draws[:4], draws[4:])
    np.testing.assert_allclose(
        learner.library.cases[0, 1, J:], r + 0.45 * (used - r), rtol=0, atol=1e-12
    )
    # without the steps the case keeps r exactly (test_good_outcome_reinforces_...)
    plain = SinsLearner(make_config())
    loop = Loop(plain, script(percept, [FIRST, GOOD]))
    loop.start()
    loop.drive(2)
    np.testing.assert_allclose(plain.library.cases[0, 1, J:], r, rtol=0, atol=1e-12)


def test_summed_steps_add_up_while_one_case_stays_matched(percept: PerceptFactory) -> None:
    """``momentum_sum: case``: the second interval's gains are the case's outputs plus
    both intervals' steps (the case stayed matched), where ``one`` adds the second step
    alone."""
    summed, params, records = summing_run(percept, "case", [FIRST, GOOD])
    assert [(r.next_case, r.created) for r in records] == [(0, True), (0, False)]
    draws = np.random.default_rng(SEED).random(12)
    first = step(STEADY[Situation.PROGRESS], draws[4:8])
    second = step(STEADY[interval_situation_of(summed)], draws[8:12])
    case = summed.library.cases[0, records[1].next_position, J:]
    expected = np.clip(case + np.clip(first + second, -1.0, 1.0), 0.0, 1.0)
    assert_params(params, expected)
    one, params, one_records = summing_run(percept, "one", [FIRST, GOOD])
    case = one.library.cases[0, one_records[1].next_position, J:]
    assert_params(params, np.clip(case + second, 0.0, 1.0))


def test_summed_steps_start_again_at_a_new_case(percept: PerceptFactory) -> None:
    """A case created (matched anew) takes one step, not the sum so far: after two
    intervals on case 0 whose gains differ between the two ways of summing, the third
    interval's new case installs the same gains under both."""
    stop = Interval(dx=0.0, near=24)  # no progress among many echoes: a new case
    runs = {how: summing_run(percept, how, [FIRST, GOOD, stop]) for how in ("one", "case")}
    for _, _, records in runs.values():
        assert [(r.next_case, r.created) for r in records] == [(0, True), (0, False), (1, True)]
    one, case = runs["one"][2], runs["case"][2]
    assert one[1].gains_next != case[1].gains_next
    assert one[2].gains_next == case[2].gains_next


def summing_run(
    percept: PerceptFactory, how: str, intervals: Sequence[Interval]
) -> tuple[SinsLearner, SchemaParams, list[CycleRecord]]:
    """``momentum: steady`` with ``momentum_sum: how`` driven through ``intervals``: the
    learner, its last gains and its cycle records."""
    learner = SinsLearner(make_config(momentum="steady", momentum_sum=how))
    records: list[CycleRecord] = []
    learner.on_cycle = records.append
    loop = Loop(learner, script(percept, intervals))
    loop.start()
    return learner, loop.drive(len(intervals)), records


def interval_situation_of(learner: SinsLearner) -> Situation:
    """The situation ``momentum`` read from the interval just over."""
    assert learner._situation is not None
    return learner._situation


# ------------------------------------------------------------------ stuck


def test_while_stuck_every_bad_interval_explores(percept: PerceptFactory) -> None:
    """Stuck after two intervals without progress (``stuck_window: 2``): from then on
    every bad interval explores new outputs."""
    records = stuck_run(percept)[1]
    assert [r.action for r in records[2:7]] == ["explore"] * 5


def stuck_run(percept: PerceptFactory, cycles: int = 8) -> tuple[SinsLearner, list[CycleRecord]]:
    """A full-speed interval, then intervals without moving, ``stuck_window: 2``."""
    learner = SinsLearner(SinsConfig.model_validate({"learner": {"stuck_window": 2}}))
    loop = Loop(learner, script(percept, [FIRST] + [Interval(dx=0.0)] * cycles))
    loop.start()
    records: list[CycleRecord] = []
    learner.on_cycle = records.append
    loop.drive(cycles)
    return learner, records
