"""SINS: continuous case-based reasoning as a :class:`~sins.agent.contract.Learner` of the
reactive navigator (paper Algorithm 1; ``learner: {kind: sins}``).

At the end of every control interval (the trial loop accumulates its perception) it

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

How ρ is computed, where exploration puts new outputs and what a trial must earn to be
kept are small rule objects chosen by the settings (:mod:`sins.cbr.outcome`,
:mod:`sins.cbr.exploration`), so ``_cycle`` is these five steps and nothing else.
``memory`` decides what the library carries between trials (everything, nothing, or
everything until it is frozen), and ``on_cycle`` receives a
:class:`~sins.cbr.trace.CycleRecord` of every cycle.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Percept
from sins.agent.contract import IntervalSpec
from sins.agent.params import Scale, SchemaParams, clip_unit, denormalise, normalise
from sins.agent.perception import J, Perceiver, _inputs
from sins.cbr import cycle, learning
from sins.cbr.exploration import Match, Trial, accepts, exploration_rules
from sins.cbr.history import History
from sins.cbr.library import CaseLibrary, D, K, LibraryShape, library_snapshot, save_library
from sins.cbr.outcome import Outcome, Stuck, TowardsGoal, outcome_rule
from sins.cbr.retrieve import retrieve
from sins.cbr.settings import SinsSettings
from sins.cbr.stream import Uniforms
from sins.cbr.trace import CycleRecord
from sins.config import SinsConfig
from sins.momentum.rules import STRATEGIES
from sins.momentum.settings import MomentumSettings
from sins.momentum.situation import Situation, interval_situation

log = logging.getLogger(__name__)


class Verdict(NamedTuple):
    """How the last interval was judged and what learning did (for the trace); a named
    tuple, not a frozen dataclass: one is made every cycle, a tuple at a third of the
    cost."""

    good: bool = False
    action: str = "none"
    extended: bool = False
    expected: float = float("nan")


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


class SinsLearner:
    """The SINS learning and adaptation module over a ``CaseLibrary``.

    Built from a configuration whose ``learner`` is SINS' settings (another learner's
    configuration gives SINS' defaults), and from a ``library`` to continue (learnt in
    place), else an empty one."""

    kind = "sins"

    def __init__(
        self, config: SinsConfig | None = None, library: CaseLibrary | None = None
    ) -> None:
        from sins.learners import with_learner

        self.config = config = with_learner(config or SinsConfig(), self.kind)
        settings = config.learner
        assert isinstance(settings, SinsSettings)
        self.settings = settings
        shape = LibraryShape.from_config(settings, config.ranges)
        if library is not None:
            library.check_shape(shape)
            library.reward_prior = settings.reward_prior
        self.library = library if library is not None else CaseLibrary(shape, settings.reward_prior)
        self.ranges = config.ranges.as_array()
        self._scale = Scale(self.ranges)
        self.intervals = IntervalSpec(
            settings.control_interval, settings.representation, settings.obstacle_density_radius
        )
        self.weights = np.ones(D)
        self.history = History(settings.history_depth, D)
        self._association = np.empty(D)
        self._inputs_row = self._association[None, :J]
        """``(1, J)``: the association's inputs, where the perceiver's kernel writes them."""
        self.stats = CycleStats()
        self._initial = normalise(config.params.to_params().as_array(), self.ranges)
        self._outputs = self._initial.copy()
        self._params = SchemaParams.from_array(denormalise(self._outputs, self.ranges))
        self._match: Match | None = None
        self._method = learning.METHODS.index(settings.adaptation)
        self._draws_per_explore = learning.draws(settings.adaptation, (K, settings.reward_bins))
        self._steps = None if settings.momentum == "off" else STRATEGIES[settings.momentum]
        """``momentum``: the delta table of Learning Momentum's step inside the cases."""
        self._situations = MomentumSettings()
        """How ``momentum`` reads an interval's situation (Learning Momentum's defaults)."""
        self._situation: Situation | None = None
        """``momentum``: the situation of the interval just perceived."""
        self._step_table = np.zeros((0, K, 2)) if self._steps is None else np.array(
            [self._steps[s] for s in Situation])
        """``momentum``'s table as :func:`sins.cbr.cycle.interval_end` takes it."""
        self._sum_per_case = settings.momentum_sum == "case"
        self._summed = np.zeros(K)
        """``momentum_sum: case``: the steps summed (in place) while case
        :attr:`_summing` stays matched (-1: none)."""
        self._summing = -1
        self._per_cycle = self._draws_per_explore + K * (1 if self._steps is None else 2)
        """The most draws one cycle takes: an exploration, a new case (and a step)."""
        self._draws = Uniforms(np.random.default_rng(0), max(256, 4 * self._per_cycle))
        """The trial's stream, taken ahead (:mod:`sins.cbr.stream`)."""
        self._v_max = 1.0
        self._learning = True
        self._bad_run = 0
        self._bad_case = -1
        self.outcome = outcome_rule(settings)
        """How an interval is judged (``sins.cbr.outcome``)."""
        self.rules = exploration_rules(settings)
        """Exploration placement and commit (``sins.cbr.exploration``)."""
        self._trial: Trial | None = None
        """Outputs on trial in the current interval (``exploration: trial``)."""
        self.on_cycle: Callable[[CycleRecord], None] | None = None
        """Called with a :class:`~sins.cbr.trace.CycleRecord` at the end of every cycle."""
        self._rule = _compiled_rule(self.outcome)
        """The outcome rule as :func:`sins.cbr.cycle.interval_end` takes it (``None``: a
        rule it does not know; the cycle then runs in Python, step by step)."""
        constants = {
            cycle.GOOD_THRESHOLD: settings.good_threshold,
            cycle.REWARD_NONE: float(settings.reward == "none"),
            cycle.LEARNING_RATE: settings.learning_rate,
            cycle.REWARD_RATE: settings.reward_rate,
            cycle.MAX_CASE_SIZE: float(shape.max_case_size),
            cycle.SQUARE: learning.SQUARE,
            cycle.EXPLORE_AFTER: float(settings.explore_after),
            cycle.METHOD: float(self._method),
            cycle.TEMPERATURE: settings.temperature,
            cycle.PLACE_ON_TRIAL: float(settings.exploration == "trial"),
            cycle.COMMIT_BETTER: float(settings.commit == "better"),
            cycle.NEW_RANDOM: float(settings.new_case_outputs == "random"),
            cycle.REWARD_PRIOR: settings.reward_prior,
            cycle.MOVEMENT_THRESHOLD: self._situations.movement_threshold,
            cycle.PROGRESS_THRESHOLD: self._situations.progress_threshold,
            cycle.OBSTACLE_THRESHOLD: self._situations.obstacle_threshold,
            cycle.SUM_PER_CASE: float(self._sum_per_case),
        }
        self._constants = np.array([constants[i] for i in range(cycle.SETTINGS)])
        self._scale_row = np.array([*self._scale.low, *self._scale.span])
        self._found = np.zeros(cycle.FOUND, dtype=np.int64)
        self._floats = np.zeros(3)
        self._outs = np.zeros(2 * K)
        self._explored = np.zeros(K)
        self._arrays: tuple[Any, ...] | None = None
        """What :meth:`_kernel_arrays` gave for the current perceiver and library."""
        self._ints = np.zeros(cycle.INTS, dtype=np.int64)
        self._reals = np.zeros(cycle.REALS)
        """The state :meth:`lockstep_slot` packs (the indices are ``sins.cbr.cycle``'s)."""
        self._in_use = np.zeros(K)
        self._trial_outputs = np.zeros(K)

    # ---------------------------------------------------------------- Learner

    @property
    def experience(self) -> int:
        """Trials of experience the library holds."""
        return int(self.library.experience)

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        """A trial begins (:meth:`sins.agent.contract.Learner.begin_trial`): the library is
        emptied (``memory: reset``) or frozen as the settings say, the history cleared;
        returns the starting gains (``config.params``)."""
        self._draws.rng, self._draws.at = rng, self._draws.buffer.shape[0]
        self._v_max = v_max
        self.outcome.begin_trial(start.pose[:2].copy(), np.asarray(goal, dtype=np.float64))
        memory = self.settings.memory
        if memory == "reset":
            experience = self.library.experience
            self.library = CaseLibrary(self.library.shape, self.settings.reward_prior)
            self.library.experience = experience
        self._learning = (
            memory != "frozen" or self.library.experience < self.settings.freeze_after
        )
        self.library.dead_ends.learning = self._learning  # frozen with the cases
        self.history.clear()
        self._match = None
        self._trial = None
        self._situation = None
        self._summed[:] = 0.0
        self._summing = -1
        self._bad_run, self._bad_case = 0, -1
        self._set_outputs(self._initial)
        return self._params

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """The control interval ``interval`` holds, closed by ``percept``, is over: run
        the CBR cycle; returns the gains of the next interval."""
        self._cycle(interval, percept.time)
        return self._params

    def end_trial(self, reached: bool) -> None:
        """The trial is over: the library holds one more trial of experience."""
        self.library.experience += 1
        self._match = None
        self._trial = None

    def dead_ends(self, place: str) -> DeadEnds | None:
        """The library's dead ends of ``place`` (saved and continued with it); none when
        the library is new every trial (``memory: reset``)."""
        if self.settings.memory == "reset":
            return None
        kept: DeadEnds = self.library.dead_ends_at(place)
        return kept

    def save(self, path: Path) -> None:
        """Write the library to ``path`` atomically (:func:`~sins.cbr.library.save_library`)."""
        save_library(self.library, path)

    def snapshot(self) -> bytes:
        """The library packed for a sweep's checkpoint
        (:func:`~sins.cbr.library.library_snapshot`)."""
        return library_snapshot(self.library)

    # ---------------------------------------------------------------- batched engine

    def lockstep_slot(self, perceiver: Perceiver) -> tuple[Any, ...] | None:
        """This learner as :func:`sins.cbr.cycle.interval_ends` takes it (the batched
        engine's cycles, :mod:`sins.engine.cycles`), for the interval ``perceiver`` of a
        trial begun: the arrays of :func:`~sins.cbr.cycle.interval_end` but the
        perception's (the same objects from trial to trial while the library is), the
        outputs in use and on trial, and the state the Python cycle keeps in attributes
        (the match, the trial, the bad run, the next draw, the library's cases, the
        statistics) packed into two arrays. From then on the cycles of the engine own
        that state and the attributes are stale, until :meth:`lockstep_settle`.
        ``None``: this learner's cycles cannot run there (a trace, or an outcome rule the
        kernel does not know)."""
        if self._rule is None or self.on_cycle is not None:
            return None
        ints, reals = self._ints, self._reals
        ints[:] = 0
        history, lib, m, trial = self.history, self.library, self._match, self._trial
        ints[cycle.HEAD], ints[cycle.LENGTH] = history.head, history.length
        if m is not None:
            ints[cycle.MATCH_N], ints[cycle.MATCH_P], ints[cycle.MATCH_Q] = m.n, m.p, m.q
            reals[cycle.MATCH_SM] = m.sm
        else:
            ints[cycle.MATCH_N] = -1
        if trial is not None:
            t = trial.match
            ints[cycle.ON_TRIAL_NOW] = 1
            ints[cycle.TRIAL_N], ints[cycle.TRIAL_P], ints[cycle.TRIAL_Q] = t.n, t.p, t.q
            reals[cycle.TRIAL_SM] = t.sm
            ints[cycle.TRIAL_BAR] = trial.bar is not None
            reals[cycle.BAR] = 0.0 if trial.bar is None else trial.bar
            self._trial_outputs[:] = trial.outputs
        ints[cycle.STATE_BAD_RUN], ints[cycle.STATE_BAD_CASE] = self._bad_run, self._bad_case
        ints[cycle.STATE_DRAWN] = self._draws.at
        ints[cycle.N_CASES], ints[cycle.MAX_CASES] = lib.n_cases, lib.shape.max_cases
        ints[cycle.LEARNING] = self._learning
        ints[cycle.PER_CYCLE] = self._per_cycle
        ints[cycle.BETTER] = self.rules.commit.uses_case_value
        ints[cycle.STATE_SUMMING] = self._summing
        reals[cycle.V_MAX], reals[cycle.DT] = self._v_max, perceiver.dt
        self._in_use[:] = self._outputs
        arrays = self._kernel_arrays(perceiver)  # the first 9: the perception's
        return (*arrays[9:], self._in_use, self._trial_outputs, ints, reals)

    def lockstep_settle(self, code: int = cycle.DONE) -> None:
        """The state :meth:`lockstep_slot` packed, as the engine's cycles left it, back
        into the learner's attributes (the learner is its own again). ``code``: what the
        last of those cycles ended with; a failed retrieval (or a cycle before the trial
        began) raises its error here, after the state is back, as :meth:`_cycle` does."""
        (head, length, n, p, q, on_trial, tn, tp, tq, has_bar, bad_run, bad_case, drawn,
         n_cases, _, _, _, _, self._summing, new_outputs, cycles, good, bad, created,
         extended, reinforced, explored) = self._ints.tolist()
        sm, trial_sm, bar, _, _ = self._reals.tolist()
        self.history.seek(head, length)
        self._match = Match(n, p, q, sm) if n >= 0 else None
        self._trial = (
            Trial(Match(tn, tp, tq, trial_sm), self._trial_outputs.copy(),
                  bar if has_bar else None)
            if on_trial else None
        )
        self._bad_run, self._bad_case, self._draws.at = bad_run, bad_case, drawn
        self.library.n_cases = n_cases
        stats = self.stats
        for name, count in (("cycles", cycles), ("good", good), ("bad", bad),
                            ("created", created), ("extended", extended),
                            ("reinforced", reinforced), ("explored", explored)):
            setattr(stats, name, getattr(stats, name) + count)
        self._ints[cycle.NEW_OUTPUTS : cycle.INTS] = 0  # counted: a second settle adds nothing
        if new_outputs:
            values = self._outs.tolist()
            self._outputs = np.array(values[:K])
            self._params = SchemaParams(*values[K:])
        if code == cycle.NOT_BEGUN:
            raise RuntimeError("judged before its trial began (begin_trial)")
        if code == cycle.LEARNED:  # the retrieval failed: _retrieve raises the scan's error
            self._retrieve(self.history.view(), self.history.length)

    # ---------------------------------------------------------------- cycle

    def _set_outputs(self, outputs: NDArray[np.float64]) -> None:
        # On floats: np.clip and denormalise of four values cost more than their sums
        # (clip_unit and Scale.params are the same operations, bit for bit).
        unit = clip_unit(outputs.tolist())
        self._outputs = np.array(unit)
        self._params = self._scale.params(unit)

    def _cycle(self, perceiver: Perceiver, now: float) -> None:
        """One CBR cycle at the end of a control interval (paper Algorithm 1): in one
        compiled call as far as it goes (:mod:`sins.cbr.cycle`), the rest here."""
        self.stats.cycles += 1
        used = self._outputs  # _set_outputs replaces the array, never writes into it
        trial, self._trial = self._trial, None
        last = trial.match if trial is not None else self._match
        if self._rule is None or self.on_cycle is not None:
            env, env_len = self._perceive(perceiver)
            rho, contacts = self.outcome.rho(perceiver, self._v_max), perceiver.contacts
            verdict = self._learn(last, trial, env, env_len, rho, contacts)
        else:
            done = self._compiled(perceiver, last, trial)
            if done == cycle.DONE:
                return
            env, env_len = self.history.view(), self.history.length
            rho, contacts = float(self._floats[0]), perceiver.contacts
            if done == cycle.JUDGED:
                if self._steps is not None:  # for _adapt's step
                    self._situation = interval_situation(perceiver, self._situations)
                verdict = self._learn(last, trial, env, env_len, rho, contacts)
            else:  # learned; the retrieval failed, and _retrieve raises its error
                verdict = Verdict()
        created_before = self.stats.created
        self._match = self._retrieve(env, env_len)
        self._adapt()
        if self.on_cycle is not None:
            self.on_cycle(self._record(now, last, verdict, rho, contacts, used, created_before))

    def _compiled(self, perceiver: Perceiver, last: Match | None, trial: Trial | None) -> int:
        """:func:`sins.cbr.cycle.interval_end` of this interval, and what it did recorded
        as the Python steps would have (statistics, the trial, the match, the outputs);
        returns its code (:data:`~sins.cbr.cycle.DONE`: the cycle is over)."""
        lib, history, draws = self.library, self.history, self._draws
        arrays = self._arrays
        if (arrays is None or arrays[0] is not perceiver.rows
                or arrays[1] is not perceiver.batch.high or arrays[18] is not lib.cases):
            arrays = self._arrays = self._kernel_arrays(perceiver)
        head = history.advance()
        draws.reserve(self._per_cycle)
        n, q = (last.n, last.q) if last is not None else (-1, -1)
        if trial is None:
            on_trial, outputs, bar = False, self._outputs, None
        else:
            on_trial, outputs, bar = True, trial.outputs, trial.bar
        done: int = cycle.interval_end(  # type: ignore[call-arg]
            *arrays, head, history.length, self._outputs, self._v_max, perceiver.dt,
            self._learning, n, q, lib.n_cases, lib.n_cases >= lib.shape.max_cases,
            on_trial, outputs, bar is not None, 0.0 if bar is None else bar, self._bad_run,
            self._bad_case, draws.at, self._summing,
        )
        if done == cycle.NOT_BEGUN:
            raise RuntimeError("judged before its trial began (begin_trial)")
        if done == cycle.JUDGED:
            return done
        (_, n, p, q, learnt, extended, explored, placed, created, self._bad_run,
         self._bad_case, draws.at, self._summing) = self._found.tolist()
        stats = self.stats
        if learnt == cycle.REINFORCE:
            stats.good += 1  # as _reinforce counts
            stats.reinforced += 1
            stats.extended += extended
        elif learnt == cycle.BAD:
            stats.bad += 1
            stats.explored += explored
        if placed:
            assert last is not None
            better = self.rules.commit.uses_case_value
            self._trial = Trial(last, self._explored.copy(),
                                float(self._floats[2]) if better else None)
        if done == cycle.DONE:
            if created:
                lib.n_cases += 1
                stats.created += 1
            values = self._outs.tolist()
            self._match = Match(n, p, q, float(self._floats[1]))
            self._outputs = np.array(values[:K])
            self._params = SchemaParams(*values[K:])
        return done

    def _kernel_arrays(self, perceiver: Perceiver) -> tuple[Any, ...]:
        """The arrays :func:`sins.cbr.cycle.interval_end` takes, in its order: the same
        objects while the perceiver (a trial's) and the library are."""
        b, lib, rule = perceiver.batch, self.library, self._rule
        assert rule is not None
        rewards = lib.rewards if self.settings.reward == "external" else learning._NO_REWARDS
        return (
            perceiver.rows, b.high, b.goal, b.start, b.last, b.sums, b.steps, b.unit_step,
            b.contacts, self.history.buffer, self._association, *rule, lib.cases,
            lib.lengths, lib.pred_used, lib.pred_mean, lib.pred_var, lib.match_used,
            lib.match_mean, lib.match_var, lib.rewards, rewards, self.weights,
            self._constants, self._scale_row, self._draws.buffer, self._found, self._floats,
            self._outs, self._explored, self._step_table, self._summed,
        )

    def _perceive(self, perceiver: Perceiver) -> tuple[NDArray[np.float64], int]:
        """Push the interval's association (inputs, outputs in use) onto E; return E
        ``(H, D)`` (newest first) and its valid length."""
        if self._steps is not None:
            self._situation = interval_situation(perceiver, self._situations)
        association = self._association
        b = perceiver.batch  # its compiled rule called directly (Perceiver.inputs)
        _inputs(perceiver.rows, b.high, b.goal, b.start, b.last, b.sums, b.steps, b.unit_step,
                self._inputs_row)
        association[J:] = self._outputs
        self.history.push(association)  # copied into the history
        return self.history.view(), self.history.length

    def _learn(
        self,
        last: Match | None,
        trial: Trial | None,
        env: NDArray[np.float64],
        env_len: int,
        rho: float,
        contacts: int,
    ) -> Verdict:
        """Judge the interval the case ``last`` directed (with outputs on ``trial``, if
        any) and learn on it: keep a trial that earned it, then reinforce or explore."""
        if last is None:
            return Verdict()
        reward = 1.0 - rho
        # the table's value before this interval's update, for the trace
        tracing = self.on_cycle is not None
        expected = self._table_value(last, env[0, J:]) if tracing else float("nan")
        good = contacts == 0 and reward >= 1.0 - self.settings.good_threshold
        if not self._learning:
            return Verdict(good=good, expected=expected)
        lib = self.library
        if trial is not None and accepts(trial, good, reward):
            lib.cases[last.n, last.q, J:] = trial.outputs
        if good or self.settings.reward == "none":
            extended = self._reinforce(last, env, env_len, reward)
            return Verdict(good, "reinforce", extended, expected)
        self._rewarded(last, env, reward)
        return Verdict(good, self._explore(last, rho), False, expected)

    def _rewarded(self, m: Match, env: NDArray[np.float64], reward: float) -> None:
        """Update the case's expected-reward table with the interval's reward."""
        if self.settings.reward == "external":
            learning.update_rewards(
                self.library.rewards[m.n, 0], env[0, J:], reward, self.settings.reward_rate
            )

    def _reinforce(self, m: Match, env: NDArray[np.float64], env_len: int, reward: float) -> bool:
        """A good interval (or any, without external reward): update the rewards and the
        prediction statistics, reinforce the case, and extend it when it predicted well
        at its end (:func:`~sins.cbr.learning.reinforce_case`); returns whether it was
        extended."""
        lib, settings = self.library, self.settings
        self.stats.good += 1
        self._bad_run = 0
        # the compiled rule called directly (reinforce_case, less its argument packing),
        # the expected-reward update (_rewarded) inside it
        external = settings.reward == "external"
        extended: bool = learning._reinforce_case(
            lib.cases, lib.lengths, lib.pred_used, lib.pred_mean, lib.pred_var, m.n, m.q,
            env, env_len, self.weights, settings.learning_rate, lib.shape.max_case_size,
            lib.rewards if external else learning._NO_REWARDS, reward, settings.reward_rate,
            learning.SQUARE,
        )
        self.stats.reinforced += 1
        self.stats.extended += extended
        return extended

    def _explore(self, m: Match, rho: float) -> str:
        """A bad interval: after ``explore_after`` in a row of one case, explore new
        outputs for its position ``q`` (into the case, or on trial), a step of ρ (paper
        4.4); returns the action."""
        settings, lib, rules = self.settings, self.library, self.rules
        self.stats.bad += 1
        self._bad_run = self._bad_run + 1 if self._bad_case == m.n else 1
        self._bad_case = m.n
        if self._bad_run < settings.explore_after:
            return "none"
        case = lib.cases[m.n]
        chosen = np.empty(K)
        learning._choose(lib.rewards[m.n, 0], self._method, settings.temperature,
                         self._draws.take(self._draws_per_explore), 0, chosen)
        explored = learning._mix(case[m.q, J:], rho, chosen)
        bar = rules.commit.bar(self._case_value(m))
        self._trial = rules.placement.place(case[m.q, J:], explored, Trial(m, explored, bar))
        self.stats.explored += 1
        return "explore"

    def _adapt(self) -> None:
        """Install the outputs on trial, or those of the matched case's next association;
        with ``momentum``, plus a step of its table for the interval just over (with
        ``momentum_sum: case``, plus the steps summed while the case stays matched)."""
        if self._trial is not None:
            self._set_outputs(self._trial.outputs)
        elif self._match is not None:
            m = self._match
            self._set_outputs(self.library.cases[m.n, m.q, J:])
        else:
            return
        if self._steps is not None and self._situation is not None:
            # the compiled cycle's own step (the situation read from the association)
            case = -1 if self._match is None else self._match.n
            unit = self._outputs.copy()
            cycle._step(self._step_table, self._association, self._constants,
                        self._draws.take(K), 0, self._summed, self._summing, case, unit, K)
            if self._sum_per_case:
                self._summing = case
            self._set_outputs(unit)

    def _record(
        self,
        now: float,
        last: Match | None,
        verdict: Verdict,
        rho: float,
        contacts: int,
        used: NDArray[np.float64],
        created_before: int,
    ) -> CycleRecord:
        lib, match = self.library, self._match
        return CycleRecord(
            experience=lib.experience + 1,
            time=now,
            case=last.n if last is not None else -1,
            position=last.q if last is not None else -1,
            rho=rho,
            reward=1.0 - rho,
            collisions=contacts,
            good=verdict.good,
            action=verdict.action,
            extended=verdict.extended,
            expected=verdict.expected,
            next_case=match.n if match is not None else -1,
            next_position=match.q if match is not None else -1,
            sm=match.sm if match is not None else float("nan"),
            created=self.stats.created > created_before,
            n_cases=lib.n_cases,
            gains_used=_gains(used, self.ranges),
            gains_next=_gains(self._outputs, self.ranges),
        )

    def _table_value(self, m: Match, values: NDArray[np.float64]) -> float:
        """Mean expected reward, over the parameters, of the bins of ``values`` ``(K,)``
        (outputs, normalised) in case ``m``'s table."""
        return learning.table_value(self.library.rewards[m.n, 0], values)

    def _case_value(self, m: Match) -> float:
        """The expected reward of case position ``m.q``'s own outputs, for the commit
        rule's bar (NaN, not computed, for a rule that ignores it)."""
        if not self.rules.commit.uses_case_value:
            return float("nan")
        return self._table_value(m, self.library.cases[m.n, m.q, J:])

    def _retrieve(self, env: NDArray[np.float64], env_len: int) -> Match | None:
        """The best case and position for ``env`` (``None``: a frozen, empty library),
        or a new case for a poor match (:func:`~sins.cbr.learning.match_case`): its
        compiled scan called directly, since the library's arrays already have the
        kernel's layout (``retrieve`` checks and converts them, which costs more than the
        scan of a small library); on a bad value, ``retrieve`` itself raises its error."""
        lib = self.library
        if lib.n_cases == 0:
            return self._create(env) if self._learning else None
        status, n, p, q, sm = learning._match_case(  # match_case, less its argument packing
            lib.cases, lib.lengths, lib.n_cases, lib.match_used, lib.match_mean, lib.match_var,
            env, env_len, self.weights, self._learning, lib.full, learning.SQUARE,
        )
        if status != 0:
            cases, lengths = lib.cases[: lib.n_cases], lib.lengths[: lib.n_cases]
            retrieve(cases, lengths, env, env_len, self.weights)  # raises its message
            raise RuntimeError(f"retrieval failed with status {status}")
        if q < 0:
            return self._create(env)
        return Match(n, p, q, sm)

    def _create(self, env: NDArray[np.float64]) -> Match:
        """A new case: the current association, then one that keeps its inputs and
        recommends outputs drawn at random (paper 2.2: a new case must be able to
        recommend at once)."""
        first = env[0]
        second = first.copy()
        if self.settings.new_case_outputs == "random":
            second[J:] = self._draws.take(K)
        n = self.library.add_case(np.stack([first, second]))
        self.library.match_used[n], self.library.match_mean[n], self.library.match_var[n] = (
            learning.update_stats(0, 0.0, 0.0, 0.0)
        )
        self.stats.created += 1
        return Match(n, 0, 1, 0.0)


_NO_STUCK = (np.zeros((1, 1)), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
             np.zeros((1, 2)), np.zeros(1, dtype=np.bool_))
"""The stuck rule's state where there is none (:func:`_compiled_rule`)."""


def _compiled_rule(rule: Outcome) -> tuple[NDArray[Any], ...] | None:
    """``(constants, dst, best, first, filled, anchor, stuck)``: ``rule`` as
    :func:`sins.cbr.cycle.interval_end` takes it — towards the goal, or the stuck rule
    over it, for one trial — or ``None`` for a rule of another kind."""
    dst = np.zeros(1, dtype=np.intp)
    if type(rule) is TowardsGoal and rule.size == 1:
        return (np.array([rule.alpha, rule.beta, 0.0, 0.0, 0.0]), dst, *_NO_STUCK)
    if type(rule) is Stuck and type(rule.inner) is TowardsGoal and rule.size == 1:
        inner = rule.inner
        constants = np.array([inner.alpha, inner.beta, rule.window, rule.alpha, rule.beta])
        return (constants, dst, rule.best, rule.first, rule.filled, rule.anchor, rule._stuck)
    return None


def _gains(
    outputs: NDArray[np.float64], ranges: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    g = denormalise(outputs, ranges)
    return (float(g[0]), float(g[1]), float(g[2]), float(g[3]))
