"""SINS: continuous case-based reasoning as a ``Tuner`` of the reactive navigator
(paper Algorithm 1).

Each robot step the tuner accumulates perception; at the end of every control
interval it

1. **perceives** — pushes the interval's association (inputs, outputs in use) onto the
   environment history E;
2. judges the **outcome** ρ of the last interval (collisions, lack of progress);
3. **learns** on the case used last: updates its expected-reward table, then
   reinforces it (good outcome, or every outcome without external reward) and extends
   it when it predicted well at its end, or explores new outputs (bad outcome) —
   written into the case at once (``exploration: case``, the paper's rule) or tried in
   the next interval and kept only if that goes well (``exploration: trial``, the
   default; docs/design.md);
4. **retrieves** the best case and position for E, and **creates** a case when the
   best match is poor by the relative-similarity criterion (or the library is empty);
5. **adapts** — installs the outputs of the case's next association (or the outputs on
   trial).

``cbr.memory`` decides what the library carries between trials (everything, nothing, or
everything until it is frozen), and ``on_cycle`` receives a
:class:`~sins.cbr.trace.CycleRecord` of every cycle.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sins.body import Body, Percept
from sins.cbr import learning
from sins.cbr.library import CaseLibrary, D, K, LibraryShape
from sins.cbr.perception import History, J, Perceiver
from sins.cbr.retrieve import retrieve
from sins.cbr.trace import CycleRecord
from sins.config import SinsConfig
from sins.params import SchemaParams, denormalise, normalise

log = logging.getLogger(__name__)


@dataclass
class Match:
    """The case in use: index ``n``, matched position ``p``, installed position ``q``."""

    n: int
    p: int
    q: int
    sm: float


@dataclass
class CycleStats:
    """Counts of what the learner did, for reports and tests."""

    cycles: int = 0
    good: int = 0
    bad: int = 0
    created: int = 0
    extended: int = 0
    reinforced: int = 0
    explored: int = 0


class SinsTuner:
    """The SINS learning and adaptation module over a ``CaseLibrary``."""

    def __init__(self, config: SinsConfig, library: CaseLibrary | None = None) -> None:
        self.config = config
        self.cbr = config.cbr
        shape = LibraryShape.from_config(config.cbr, config.ranges)
        self.library = (
            library if library is not None else CaseLibrary(shape, config.cbr.reward_prior)
        )
        self.ranges = config.ranges.as_array()
        self.weights = np.ones(D)
        self.history = History(config.cbr.history_depth, D)
        self.stats = CycleStats()
        self._initial = normalise(config.params.to_params().as_array(), self.ranges)
        self._outputs = self._initial.copy()
        self._params = SchemaParams.from_array(denormalise(self._outputs, self.ranges))
        self._match: Match | None = None
        self._rng = np.random.default_rng(0)
        self._perceiver: Perceiver | None = None
        self._interval_steps = 1
        self._steps = 0
        self._contacts = 0
        self._v_max = 1.0
        self._dt = 1.0
        self._learning = True
        self._bad_run = 0
        self._bad_case = -1
        self._candidate: tuple[Match, NDArray[np.float64], float | None] | None = None
        """With ``exploration: trial``: the case position whose outputs are on trial in the
        next interval, the outputs tried, and the reward they must reach to replace the
        case's (``None``: a good outcome is enough)."""
        self.on_cycle: Callable[[CycleRecord], None] | None = None
        """Called with a :class:`~sins.cbr.trace.CycleRecord` at the end of every cycle."""

    # ---------------------------------------------------------------- Tuner

    def begin_trial(
        self, goal: NDArray[np.float64], body: Body, rng: np.random.Generator
    ) -> SchemaParams:
        self._rng = rng
        self._v_max, self._dt = body.v_max, body.dt
        self._interval_steps = max(1, round(self.cbr.control_interval / body.dt))
        self._perceiver = Perceiver(
            self.cbr.representation, body.v_max, body.dt, self.cbr.obstacle_density_radius
        )
        percept = body.sense()
        self._perceiver.reset(percept.pose[:2], goal)
        self._contacts = percept.contacts
        self._steps = 0
        memory = self.cbr.memory
        if memory == "reset":
            experience = self.library.experience
            self.library = CaseLibrary(self.library.shape, self.cbr.reward_prior)
            self.library.experience = experience
        self._learning = memory != "frozen" or self.library.experience < self.cbr.freeze_after
        self.history.clear()
        self._match = None
        self._candidate = None
        self._bad_run, self._bad_case = 0, -1
        self._set_outputs(self._initial)
        return self._params

    def observe(self, percept: Percept) -> SchemaParams:
        perceiver = self._perceiver
        assert perceiver is not None, "begin_trial first"
        if self._steps and self._steps % self._interval_steps == 0:
            perceiver.add(percept, percept.contacts - self._contacts)
            self._contacts = percept.contacts
            self._cycle(perceiver, percept.time)
            perceiver.reset(percept.pose[:2], perceiver.goal)
        elif self._steps:
            perceiver.add(percept, percept.contacts - self._contacts)
            self._contacts = percept.contacts
        self._steps += 1
        return self._params

    def end_trial(self, reached: bool) -> None:
        self.library.experience += 1
        self._match = None
        self._candidate = None

    # ---------------------------------------------------------------- cycle

    def _set_outputs(self, outputs: NDArray[np.float64]) -> None:
        self._outputs = np.clip(outputs, 0.0, 1.0)
        self._params = SchemaParams.from_array(denormalise(self._outputs, self.ranges))

    def _cycle(self, perceiver: Perceiver, now: float) -> None:
        cbr = self.cbr
        lib = self.library
        self.stats.cycles += 1
        used = self._outputs.copy()
        # 1. perceive
        association = np.empty(D)
        association[:J] = perceiver.inputs()
        association[J:] = self._outputs
        self.history.push(association)
        env = self.history.view()
        env_len = self.history.length
        # 2. outcome
        span = perceiver.steps * self._dt
        if cbr.motion == "towards-goal":
            velocity = perceiver.goal_progress() / span
        else:
            velocity = perceiver.travelled / span
        rho = learning.outcome(perceiver.contacts, velocity, self._v_max, cbr.alpha, cbr.beta)
        # 3. learn on the case used last interval
        last = self._match
        candidate, self._candidate = self._candidate, None
        if candidate is not None:
            last = candidate[0]
        good, action, extended, expected = False, "none", False, float("nan")
        if last is not None:
            expected = self._table_value(last, env)
            good = perceiver.contacts == 0 and 1.0 - rho >= self._expected(last, env)
            if self._learning:
                if candidate is not None and good and (
                    candidate[2] is None or 1.0 - rho > candidate[2]
                ):
                    lib.cases[last.n, last.q, J:] = candidate[1]  # the trial succeeded
                action, extended = self._learn(last, env, env_len, rho, good)
                if (
                    action == "reinforce"
                    and candidate is None
                    and cbr.exploration == "trial"
                    and cbr.probe_rate > 0.0
                    and self._rng.random() < cbr.probe_rate
                ):
                    row = lib.cases[last.n, last.q : last.q + 1]
                    bar = self._table_value(last, row) if cbr.commit == "better" else 1.0 - rho
                    self._candidate = (last, self._probe(last), bar)
        # 4. retrieve, or create
        created_before = self.stats.created
        match = self._retrieve(env, env_len)
        # 5. adapt
        self._match = match
        if self._candidate is not None:
            self._set_outputs(self._candidate[1])
        elif match is not None:
            self._set_outputs(lib.cases[match.n, match.q, J:])
        if self.on_cycle is not None:
            self.on_cycle(
                CycleRecord(
                    experience=lib.experience + 1,
                    time=now,
                    case=last.n if last is not None else -1,
                    position=last.q if last is not None else -1,
                    rho=rho,
                    reward=1.0 - rho,
                    collisions=perceiver.contacts,
                    good=good,
                    action=action,
                    extended=extended,
                    expected=expected,
                    next_case=match.n if match is not None else -1,
                    next_position=match.q if match is not None else -1,
                    sm=match.sm if match is not None else float("nan"),
                    created=self.stats.created > created_before,
                    n_cases=lib.n_cases,
                    gains_used=_gains(used, self.ranges),
                    gains_next=_gains(self._outputs, self.ranges),
                )
            )

    def _learn(
        self, m: Match, env: NDArray[np.float64], env_len: int, rho: float, good: bool
    ) -> tuple[str, bool]:
        """Learning on the case used last interval; returns the action and whether the
        case was extended."""
        cbr, lib = self.cbr, self.library
        case = lib.cases[m.n]
        if cbr.reward == "external":
            learning.update_rewards(
                lib.rewards[m.n, self._slot(m.q)], env[0, J:], 1.0 - rho, cbr.reward_rate
            )
        if good or cbr.reward == "none":
            self.stats.good += 1
            self._bad_run = 0
            error = learning.prediction_error(case[m.q, :J], env[0, :J], self.weights[:J])
            predicted = learning.is_good_prediction(
                error, int(lib.pred_used[m.n]), float(lib.pred_mean[m.n]), float(lib.pred_var[m.n])
            )
            lib.pred_used[m.n], lib.pred_mean[m.n], lib.pred_var[m.n] = learning.update_stats(
                int(lib.pred_used[m.n]), float(lib.pred_mean[m.n]), float(lib.pred_var[m.n]), error
            )
            learning.reinforce(case, env, env_len, m.q, cbr.learning_rate)
            self.stats.reinforced += 1
            last = int(lib.lengths[m.n]) - 1
            if predicted and m.q == last and last + 1 < lib.shape.max_case_size:
                case[last + 1] = case[last]
                if cbr.reward_scope == "position":
                    lib.rewards[m.n, last + 1] = lib.rewards[m.n, last]
                lib.lengths[m.n] = last + 2
                self.stats.extended += 1
                return "reinforce", True
            return "reinforce", False
        self.stats.bad += 1
        self._bad_run = self._bad_run + 1 if self._bad_case == m.n else 1
        self._bad_case = m.n
        if self._bad_run < cbr.explore_after:
            return "none", False
        step = rho
        if cbr.explore_step == "confidence":
            step = learning.confident_step(
                rho, int(lib.pred_used[m.n]), cbr.confidence_count, self._bad_run
            )
        explored = learning.explore(
            case[m.q, J:],
            step,
            self._choice_table(m),
            cbr.adaptation,
            cbr.temperature,
            self._rng,
        )
        if cbr.exploration == "trial":
            bar = self._table_value(m, case[m.q : m.q + 1]) if cbr.commit == "better" else None
            self._candidate = (m, explored, bar)
        else:
            case[m.q, J:] = explored
        self.stats.explored += 1
        return "explore", False

    def _choice_table(self, m: Match) -> NDArray[np.float64]:
        """The expected rewards exploration draws from: the case's table, shrunk towards
        the mean table of the library by ``reward_pooling``."""
        lib, w = self.library, self.cbr.reward_pooling
        own = lib.rewards[m.n, self._slot(m.q)]
        if w <= 0.0:
            return own
        pooled = lib.rewards[: lib.n_cases].mean(axis=(0, 1))
        return np.asarray((1.0 - w) * own + w * pooled)

    def _probe(self, m: Match) -> NDArray[np.float64]:
        """Outputs to try after a good interval: a step of ``probe_step`` from the case's
        towards values drawn from its expected-reward table."""
        lib, cbr = self.library, self.cbr
        return learning.explore(
            lib.cases[m.n, m.q, J:],
            cbr.probe_step,
            self._choice_table(m),
            cbr.adaptation,
            cbr.temperature,
            self._rng,
        )

    def _table_value(self, m: Match, env: NDArray[np.float64]) -> float:
        """Mean expected reward, over the parameters, of the bins of the values used."""
        table = self.library.rewards[m.n, self._slot(m.q)]
        bins = learning.value_bins(env[0, J:], table.shape[1])
        return float(table[np.arange(K), bins].mean())

    def _expected(self, m: Match, env: NDArray[np.float64]) -> float:
        """The reward an outcome must reach to count as good: the fixed threshold, or what
        the values just used have earned in this case so far (``good_outcome: expected``)."""
        if self.cbr.good_outcome == "threshold" or self.cbr.reward == "none":
            return 1.0 - self.cbr.good_threshold
        return self._table_value(m, env)

    def _slot(self, q: int) -> int:
        """The reward table of case position ``q``."""
        return q if self.cbr.reward_scope == "position" else 0

    def _retrieve(self, env: NDArray[np.float64], env_len: int) -> Match | None:
        """The best case and position for ``env`` (``None``: a frozen, empty library)."""
        lib = self.library
        if lib.n_cases == 0:
            return self._create(env) if self._learning else None
        n, p, sm = retrieve(
            lib.cases[: lib.n_cases], lib.lengths[: lib.n_cases], env, env_len, self.weights
        )
        used, mean, var = int(lib.match_used[n]), float(lib.match_mean[n]), float(lib.match_var[n])
        if not self._learning:
            return Match(n, p, min(p + 1, int(lib.lengths[n]) - 1), sm)
        if not lib.full and learning.is_poor_match(sm, used, mean, var):
            return self._create(env)
        lib.match_used[n], lib.match_mean[n], lib.match_var[n] = learning.update_stats(
            used, mean, var, sm
        )
        q = min(p + 1, int(lib.lengths[n]) - 1)
        return Match(n, p, q, sm)

    def _create(self, env: NDArray[np.float64]) -> Match:
        """A new case: the current association, then one that keeps its inputs and
        recommends outputs drawn at random (paper 2.2: a new case must be able to
        recommend at once)."""
        first = env[0]
        second = first.copy()
        if self.cbr.new_case_outputs == "random":
            second[J:] = self._rng.random(K)
        n = self.library.add_case(np.stack([first, second]))
        self.library.match_used[n], self.library.match_mean[n], self.library.match_var[n] = (
            learning.update_stats(0, 0.0, 0.0, 0.0)
        )
        self.stats.created += 1
        return Match(n, 0, 1, 0.0)


def _gains(
    outputs: NDArray[np.float64], ranges: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    g = denormalise(outputs, ranges)
    return (float(g[0]), float(g[1]), float(g[2]), float(g[3]))
