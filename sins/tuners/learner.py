"""The tuners as :class:`~sins.agent.contract.Learner` s of the reactive navigator
(``learner: {kind: tpe}``, ``learner: {kind: cmaes}``): one setting of the four gains per
trial, proposed from the history of the settings tried and their times."""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Percept
from sins.agent.contract import IntervalSpec
from sins.agent.params import PARAM_NAMES, SchemaParams, denormalise, normalise
from sins.agent.perception import Perceiver
from sins.config import SinsConfig
from sins.tuners.evaluations import TunerHistory, read_history
from sins.tuners.settings import CmaesSettings, TpeSettings


class TrialTuner:
    """What both tuners share: a setting per trial, its time recorded at the trial's end
    (:meth:`score_trial`), the next setting proposed from the history
    (:meth:`propose`). The first trial runs ``config.params``. Built from a configuration
    whose ``learner`` is the tuner's settings (another learner's gives its defaults), and
    from a saved history (``state``) to continue it."""

    kind: ClassVar[str]
    intervals: IntervalSpec | None = None
    """A tuner never decides within a trial."""

    def __init__(self, config: SinsConfig | None = None, state: TunerHistory | None = None):
        from sins.learners import with_learner

        self.config = config = with_learner(config or SinsConfig(), self.kind)
        self.settings = config.learner
        self.ranges = config.ranges.as_array()
        self.history = state if state is not None else empty_history(config)
        """The settings tried and their times (what the tuner saves)."""
        self._unit: NDArray[np.float64] | None = None
        self._time: float | None = None

    @property
    def experience(self) -> int:
        """Trials of experience: the settings tried."""
        return self.history.trials

    @property
    def best(self) -> tuple[SchemaParams, float] | None:
        """The fastest setting tried so far and its time (``None`` before a trial)."""
        if not self.history.trials:
            return None
        i = int(np.argmin(self.history.times))
        return self._params(self.history.tried[i]), self.history.times[i]

    def begin_trial(
        self, goal: NDArray[np.float64], start: Percept, v_max: float, rng: np.random.Generator
    ) -> SchemaParams:
        """The trial's setting: ``config.params`` first, then the optimiser's proposal.
        The first trial's ``rng`` seeds the optimiser for the tuner's whole history."""
        history = self.history
        if history.seed is None:
            history.seed = int(rng.integers(2**62))
        self._unit = history.start.copy() if not history.trials else self.propose()
        self._time = None
        return self._params(self._unit)

    def end_interval(self, interval: Perceiver, percept: Percept) -> SchemaParams:
        """Never called (no :attr:`intervals`)."""
        raise RuntimeError("a tuner does not decide within a trial")

    def score_trial(self, time: float, reached: bool) -> None:
        """The trial took ``time`` s (the time limit when it did not reach the goal)."""
        self._time = float(time)

    def end_trial(self, reached: bool) -> None:
        """Record the trial's setting and time (:meth:`score_trial` came first)."""
        if self._unit is None or self._time is None:
            raise RuntimeError("a tuner's trial ends after begin_trial and score_trial")
        self.history.record(self._unit, self._time)
        self._unit = self._time = None

    def dead_ends(self, place: str) -> DeadEnds | None:
        """``None``: a tuner learns gains only, no map of places."""
        return None

    def save(self, path: Path) -> None:
        """Write the history to ``path`` atomically (:mod:`sins.tuners.evaluations`)."""
        self.history.save(path)

    def snapshot(self) -> bytes:
        """The history as the file's bytes (a sweep's checkpoint)."""
        return self.history.to_bytes()

    def propose(self) -> NDArray[np.float64]:
        """The next setting (normalised ``(4,)``) from :attr:`history` (at least one trial)."""
        raise NotImplementedError

    def _params(self, unit: NDArray[np.float64]) -> SchemaParams:
        return SchemaParams.from_array(denormalise(np.asarray(unit), self.ranges))


class TpeTuner(TrialTuner):
    """Optuna's TPE: every proposal a new study holding the history, sampled with a seed
    of the tuner's seed and the trial's number, so continuing a saved tuner proposes what
    it would have proposed."""

    kind = "tpe"

    def propose(self) -> NDArray[np.float64]:
        import optuna

        settings = self.settings
        assert isinstance(settings, TpeSettings)
        history = self.history
        assert history.seed is not None
        seed = int(np.random.SeedSequence([history.seed, history.trials]).generate_state(1)[0])
        space: dict[str, optuna.distributions.BaseDistribution] = {
            name: optuna.distributions.FloatDistribution(0.0, 1.0) for name in PARAM_NAMES
        }
        verbosity = optuna.logging.get_verbosity()
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        try:
            sampler = optuna.samplers.TPESampler(
                seed=seed,
                n_startup_trials=settings.startup_trials,
                n_ei_candidates=settings.candidates,
            )
            study = optuna.create_study(sampler=sampler, direction="minimize")
            study.add_trials(
                optuna.trial.create_trial(
                    params=dict(zip(PARAM_NAMES, map(float, unit), strict=True)),
                    distributions=space,
                    value=time,
                )
                for unit, time in zip(history.tried, history.times, strict=True)
            )
            trial = study.ask(space)
        finally:
            optuna.logging.set_verbosity(verbosity)
        return np.array([trial.params[name] for name in PARAM_NAMES], dtype=np.float64)


class CmaesTuner(TrialTuner):
    """CMA-ES (the ``cma`` package) from ``params`` with step ``sigma``, within [0, 1] per
    gain: trial 1 runs the initial mean, trials 2 … are the candidates of generation after
    generation. Every proposal replays the history's generations on a new strategy drawing
    its normal samples from the tuner's seed (never numpy's global state), so it is the
    strategy an uninterrupted run would hold."""

    kind = "cmaes"

    def propose(self) -> NDArray[np.float64]:
        import cma

        settings = self.settings
        assert isinstance(settings, CmaesSettings)
        history = self.history
        assert history.seed is not None
        normal = np.random.default_rng(history.seed)
        options = {
            "seed": math.nan,  # not numpy's global state: ``randn`` draws from the tuner's
            "randn": lambda lam, n: normal.standard_normal((lam, n)),
            "bounds": [0.0, 1.0],
            "popsize": settings.population,
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "tolfun": 0.0,
            "tolx": 0.0,
            "tolfunhist": 0.0,
            "tolflatfitness": math.inf,
            "tolstagnation": math.inf,
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            strategy = cma.CMAEvolutionStrategy(history.start.tolist(), settings.sigma, options)
            times = history.times[1:]  # trial 1 ran the mean
            size = settings.population
            whole, at = divmod(len(times), size)
            for g in range(whole):
                strategy.tell(strategy.ask(), times[g * size : (g + 1) * size])
            candidates = strategy.ask()
        return np.clip(np.asarray(candidates[at], dtype=np.float64), 0.0, 1.0)


def empty_history(config: SinsConfig) -> TunerHistory:
    """A tuner's history before its first trial, for ``config``'s tuner."""
    settings = config.learner
    ranges = config.ranges.as_array()
    return TunerHistory(
        kind=settings.kind,
        settings=settings.model_dump(mode="json", exclude={"kind"}),
        ranges=ranges,
        start=normalise(config.params.to_params().as_array(), ranges),
    )


def load_for(path: Path, config: SinsConfig, data: bytes | None = None) -> TunerHistory:
    """The history in the tuner file ``path`` (or its bytes ``data``) for ``config``'s
    tuner: refused, one line naming what differs, when made with another kind, other
    settings, ranges or start. The state loader of the registered tuners."""
    history = read_history(path, data)
    history.check_matches(empty_history(config), path)
    return history


def restore(data: bytes, config: SinsConfig, name: str = "tuner") -> TunerHistory:
    """:func:`load_for` of a :meth:`TrialTuner.snapshot` (a sweep's checkpoint)."""
    return load_for(Path(name), config, data)
