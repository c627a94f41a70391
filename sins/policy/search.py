"""The offline search: CMA-ES over a policy's parameters, on a family's development worlds.

:func:`train_policy` searches θ = (W, b) of gains = σ(W·x + b) (``kind="linear"``: 20
numbers) or b alone (``kind="fixed"``: 4), starting from the configuration's ``params``
(W = 0, σ(b) = ``params``) with CMA-ES (Hansen's ``cma`` package). Each generation every
candidate drives ``episodes`` episodes in each development world through the vector env
(:mod:`sins.policy.rollout`), all candidates on the same seeds, and is scored by its mean
time (the time limit for an episode that did not reach the goal). The result is the
search distribution's mean after the last generation — what CMA-ES estimates best, not
the luckiest candidate's — evaluated with the starting gains on fresh episodes of the
same worlds. docs/policy.md says what is searched and why.

Randomness is passed in: CMA-ES samples from ``SeedSequence(seed, spawn_key=(0,))``
(never numpy's global stream), generation ``g``'s episode seeds come from
``SeedSequence(seed, spawn_key=(1, g))`` and the final evaluation's from ``(2,)``. Every
episode of a generation runs in one process, batched by the vector env: the same seed
gives the same file, byte for byte.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.config import MAX_SEED, SinsConfig, check_number, config_digest
from sins.errors import InputError, param
from sins.policy.file import KINDS, MAX_PARAMETER, PolicyFile
from sins.policy.linear import J, K, start_bias
from sins.policy.rollout import Episodes, Rollouts
from sins.sim.fleet import MAX_FLEET
from sins.sim.world import World, load_world, world_digest

log = logging.getLogger(__name__)

MAX_GENERATIONS = 10_000
"""Most CMA-ES generations of one search."""
MAX_POPULATION = 1024
"""Most candidates per generation."""
MAX_EPISODES = 1024
"""Most episodes per candidate and world in a generation."""
MAX_WORLDS = 64
"""Most development worlds."""
MAX_SIGMA = 10.0
"""Largest initial step size (σ's argument: beyond ±10 every gain is at its range's end)."""

_CMA, _EPISODES, _EVALUATION = 0, 1, 2
"""The spawn keys of the search's random streams."""


@dataclass(frozen=True)
class SearchBudget:
    """How much the search may spend: ``generations`` × ``population`` candidates, each
    driving ``episodes`` episodes in every development world; ``sigma`` is CMA-ES'
    initial step size (in σ's argument: 1 moves a centred gain to about 27 % or 73 % of
    its range). ``population × episodes`` envs run at once in each world's vector env.
    The final evaluation runs the result and the starting gains for ``evaluation``
    episodes in every world (the same episodes whatever the rest of the budget, so two
    searches of one seed report the same starting time)."""

    generations: int = 100
    population: int = 16
    episodes: int = 8
    sigma: float = 1.0
    evaluation: int = 16

    def check(self, worlds: int) -> None:
        """Refuse, in one line naming the parameter, a budget outside the limits for
        ``worlds`` development worlds."""
        check_number(self.generations, param("generations"), 1, MAX_GENERATIONS, integer=True)
        check_number(self.population, param("population"), 2, MAX_POPULATION, integer=True)
        check_number(self.episodes, param("episodes"), 1, MAX_EPISODES, integer=True)
        check_number(self.sigma, param("sigma"), 0.0, MAX_SIGMA, low_open=True)
        check_number(self.evaluation, param("evaluation"), 1, MAX_EPISODES, integer=True)
        check_number(worlds, "development worlds", 1, MAX_WORLDS, integer=True)
        if self.population * self.episodes > MAX_FLEET:
            raise InputError(
                f"{param('population')} {self.population} × {param('episodes')} "
                f"{self.episodes} = {self.population * self.episodes} episodes at once in a "
                f"world, more than a vector env holds ({MAX_FLEET})"
            )

    def episodes_total(self, worlds: int) -> int:
        """Episodes the search runs in ``worlds`` worlds (the final evaluation's included)."""
        return (self.generations * self.population * self.episodes + 2 * self.evaluation) * worlds


@dataclass(frozen=True)
class Generation:
    """One generation of the search: its number (1-based) and its candidates' mean times."""

    index: int
    best: float
    """The best candidate's mean time (s) over its episodes."""
    median: float
    """The median candidate's."""
    sigma: float
    """CMA-ES' step size after it (σ's argument)."""


@dataclass(frozen=True)
class TrainedPolicy:
    """What :func:`train_policy` found: the policy (save it with
    :func:`sins.policy.file.save_policy`), each generation, and the final evaluation."""

    policy: PolicyFile
    generations: list[Generation] = field(default_factory=list)
    start_time: float = math.nan
    """Mean time (s) of the starting gains (``params``) on the evaluation's episodes."""
    policy_time: float = math.nan
    """Mean time (s) of the policy on the same episodes."""
    cpu_seconds: float = 0.0
    """CPU time the search took (this process; not saved in the file)."""


GenerationCallback = Callable[[Generation], None]


def train_policy(
    worlds: Sequence[World | str | Path],
    *,
    kind: str = "linear",
    budget: SearchBudget | None = None,
    seed: int = 0,
    config: SinsConfig | None = None,
    on_generation: GenerationCallback | None = None,
) -> TrainedPolicy:
    """Search a policy of ``kind`` (``"linear"``: σ(W·x + b), the ``policy`` learner's;
    ``"fixed"``: σ(b), the ``tuned`` learner's) on the development ``worlds`` (World
    objects or files, each at most once) within ``budget``, seeded by ``seed``, under
    ``config`` (the robot, navigator, trial time limit, ranges and starting ``params``;
    default ``SinsConfig()``). ``on_generation`` hears of each generation as it ends.

    Bad input (an unknown kind, a budget outside its limits, a world twice or one the
    robot cannot navigate) is a one-line :class:`~sins.errors.InputError` before any
    episode runs.
    """
    budget = budget if budget is not None else SearchBudget()
    config = config if config is not None else SinsConfig()
    loaded = _check_request(worlds, kind, budget, seed, config)
    start_cpu = time.process_time()
    n = K * J if kind == "linear" else 0
    x0 = np.concatenate([np.zeros(n), start_bias(config.params.to_params().as_array(),
                                                 config.ranges.as_array())])
    es = _strategy(x0, budget, seed)
    history: list[Generation] = []
    with Rollouts(loaded, config) as rollouts:
        for g in range(1, budget.generations + 1):
            candidates = np.array(es.ask(), dtype=np.float64)
            episodes = rollouts.run(*_unpack(candidates), _seeds(seed, (_EPISODES, g), loaded,
                                                                 budget.episodes))
            scores = episodes.mean_times
            es.tell(list(candidates), scores.tolist())
            done = Generation(g, float(scores.min()), float(np.median(scores)), float(es.sigma))
            history.append(done)
            log.debug("generation %d: best %.2f s, median %.2f s", g, done.best, done.median)
            if on_generation is not None:
                on_generation(done)
        final = np.clip(np.asarray(es.result.xfavorite, dtype=np.float64), -MAX_PARAMETER,
                        MAX_PARAMETER)
        evaluation = rollouts.run(*_unpack(np.stack([final, x0])),
                                  _seeds(seed, (_EVALUATION,), loaded, budget.evaluation))
    weights, bias = _unpack(final[None])
    policy = PolicyFile(
        kind,  # type: ignore[arg-type]
        weights[0],
        bias[0],
        config.ranges.as_array(),
        _task(config),
        _training(kind, loaded, budget, seed, config, history, evaluation),
    )
    policy_time, start_time = evaluation.mean_times.tolist()
    return TrainedPolicy(policy, history, start_time, policy_time,
                         time.process_time() - start_cpu)


def check_judging_worlds(policy: PolicyFile, worlds: Sequence[World]) -> None:
    """Refuse to judge ``policy`` on a world it was trained on (its file names its
    development worlds by digest): judging worlds must be unseen."""
    trained = {w.get("digest") for w in policy.training.get("worlds", []) if isinstance(w, dict)}
    for world in worlds:
        if world_digest(world) in trained:
            raise InputError(
                f"{world.name}: a development world of this policy; judge it on worlds it "
                "was not trained on"
            )


# ---------------------------------------------------------------- the pieces


def _check_request(
    worlds: Sequence[World | str | Path],
    kind: str,
    budget: SearchBudget,
    seed: int,
    config: SinsConfig,
) -> list[World]:
    """The development worlds, loaded, after every check of the request."""
    if kind not in KINDS:
        raise InputError(f"{param('kind')}: unknown policy kind {kind!r} (the kinds: "
                         f"{', '.join(KINDS)})")
    check_number(seed, param("seed"), 0, MAX_SEED, integer=True)
    budget.check(len(worlds))
    loaded = [w if isinstance(w, World) else load_world(Path(w)) for w in worlds]
    seen: dict[str, str] = {}
    for world in loaded:
        digest = world_digest(world)
        if digest in seen:
            raise InputError(f"{world.name}: the same development world as {seen[digest]} "
                             "(each world once)")
        seen[digest] = world.name
        _check_world(world, config)
    from sins.policy.rollout import vector_env_class

    vector_env_class()  # Gymnasium installed: say so now, not after the first world
    return loaded


def _check_world(world: World, config: SinsConfig) -> None:
    """What ``sins run`` checks of a world before its first trial."""
    from sins.sim.generate import check_passable
    from sins.sim.simbody import SimBody
    from sins.sim.world import check_goal_tolerance

    check_goal_tolerance(world, config.trial.goal_tolerance)
    SimBody(world, config.robot, np.random.default_rng(0))
    check_passable(world, config.robot.radius, config.trial.goal_tolerance)


def _strategy(x0: NDArray[np.float64], budget: SearchBudget, seed: int) -> Any:
    """A CMA-ES from ``x0`` drawing from its own stream, quiet, writing no files, and
    stopping only when the budget is spent."""
    import cma

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_CMA,)))

    def randn(*shape: int) -> NDArray[np.float64]:
        return rng.standard_normal(shape)

    never = budget.generations + 1
    options = {
        "popsize": budget.population,
        "randn": randn,
        "seed": np.nan,  # cma seeds numpy's global stream unless told not to
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
        "maxiter": budget.generations,
        "tolfun": 0.0,
        "tolfunhist": 0.0,
        "tolx": 0.0,
        "tolstagnation": never,
        "tolflatfitness": never,
    }
    return cma.CMAEvolutionStrategy(x0.tolist(), budget.sigma, options)


def _unpack(theta: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Candidates ``(C, N)`` → W ``(C, K, J)`` (zeros when N = K: fixed gains) and b ``(C, K)``."""
    c = theta.shape[0]
    if theta.shape[1] == K:
        return np.zeros((c, K, J)), theta.copy()
    return theta[:, : K * J].reshape(c, K, J).copy(), theta[:, K * J :].copy()


def _seeds(
    seed: int, key: tuple[int, ...], worlds: Sequence[World], episodes: int
) -> NDArray[np.uint64]:
    """``(W, E)`` episode seeds from the stream ``key`` of ``seed``."""
    sequence = np.random.SeedSequence(seed, spawn_key=key)
    state = sequence.generate_state(len(worlds) * episodes, np.uint64)
    return state.astype(np.uint64).reshape(len(worlds), -1)


def _task(config: SinsConfig) -> Any:
    """What one step of the vector env perceives under ``config``: the policy's task."""
    from sins.gym.env import task_intervals, task_settings

    return task_intervals(task_settings(config))


def _training(
    kind: str,
    worlds: Sequence[World],
    budget: SearchBudget,
    seed: int,
    config: SinsConfig,
    history: Sequence[Generation],
    evaluation: Episodes,
) -> dict[str, Any]:
    """The file's ``training`` member: how the policy was found (deterministic values only)."""
    import cma

    policy_time, start_time = evaluation.mean_times.tolist()
    reached = evaluation.reached.reshape(2, -1).mean(axis=1).tolist()
    return {
        "search": f"CMA-ES (cma {cma.__version__})",
        "kind": kind,
        "seed": seed,
        "generations": budget.generations,
        "population": budget.population,
        "episodes": budget.episodes,
        "sigma": budget.sigma,
        "evaluation_episodes": budget.evaluation,
        "objective": "mean time (s) over each candidate's episodes, the time limit when "
        "the goal was not reached",
        "time_limit": config.trial.time_limit,
        "config_digest": config_digest(config),
        "worlds": [{"name": w.name, "digest": world_digest(w)} for w in worlds],
        "last_generation": {"best": history[-1].best, "median": history[-1].median,
                            "sigma": history[-1].sigma},
        "evaluation": {
            "episodes_per_world": budget.evaluation,
            "start_time": start_time,
            "policy_time": policy_time,
            "start_reached": reached[1],
            "policy_reached": reached[0],
        },
        "episodes_total": budget.episodes_total(len(worlds)),
    }
