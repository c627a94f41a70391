"""SINS' cycle in one compiled call (``sins.cbr.cycle``) gives the numbers of the cycle
run step by step in Python, whatever the settings, alone and in lockstep.

``tests/cbr/test_cycle_identity.py`` holds the numbers to those of the code before either
existed, on the settings of then; here the two paths of today's learner are run side by
side on today's defaults and the shipped configurations: the step-by-step path is what a
learner with an outcome rule the kernel does not know runs (``_rule`` is ``None``).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.agent.perception import Perceiver
from sins.agent.trials import iter_trials
from sins.cbr import cycle
from sins.cbr.learner import SinsLearner
from sins.config import SinsConfig, deep_merge, load_config
from sins.engine.lockstep import LearnerJob, run_lockstep
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]
WORLD = load_world(ROOT / "worlds" / "clutter15.yaml")

CONFIGS: dict[str, tuple[str | None, dict[str, Any]]] = {
    "default": (None, {}),
    "paper": ("paper", {}),
    "cautious": ("cautious", {}),
    "no stuck rule": (None, {"learner": {"stuck_window": 0}}),
    "reward none": (None, {"learner": {"reward": "none"}}),
    "exploration case": (None, {"learner": {"exploration": "case"}}),
    "commit better": (None, {"learner": {"commit": "better"}}),
    "frozen after 1": (None, {"learner": {"memory": "frozen", "freeze_after": 1}}),
    "small library": (None, {"learner": {"max_cases": 3, "max_case_size": 3}}),
    "select-best": (None, {"learner": {"adaptation": "select-best"}}),
    "12 bins, temperature 1": (None, {"learner": {"reward_bins": 12, "temperature": 1.0}}),
    "explore after 2, new cases current": (
        None, {"learner": {"explore_after": 2, "new_case_outputs": "current"}}
    ),
    "directed": ("directed", {}),
    "momentum ballooning, one step": (None, {"learner": {"momentum": "ballooning"}}),
    "momentum squeezing, summed, exploration case": (
        None, {"learner": {"momentum": "squeezing", "momentum_sum": "case",
                           "exploration": "case"}}
    ),
}


def _config(name: str) -> SinsConfig:
    preset, over = CONFIGS[name]
    base = load_config(preset).model_dump(mode="python")
    return SinsConfig.model_validate(deep_merge(base, {**over, "trial": {"time_limit": 40.0}}))


def _stepwise(config: SinsConfig) -> SinsLearner:
    learner = SinsLearner(config)
    learner._rule = None  # the cycle step by step, in Python
    return learner


def _numbers(records: list[Any], learner: SinsLearner) -> list[Any]:
    out: list[Any] = []
    for rec in records:
        r = rec.result
        out += [rec.n_cases, rec.mean_case_length, r.time, r.reached, r.collisions,
                r.steps, r.path.tobytes()]
    lib = learner.library
    for name in ("cases", "lengths", "rewards", "match_used", "match_mean", "match_var",
                 "pred_used", "pred_mean", "pred_var"):
        out.append(np.ascontiguousarray(getattr(lib, name)).tobytes())
    out += [lib.n_cases, learner.stats]
    return out


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_compiled_cycle_is_the_stepwise_cycle(name: str) -> None:
    config = _config(name)
    compiled, stepwise = SinsLearner(config), _stepwise(config)
    assert compiled._rule is not None
    a = list(iter_trials(WORLD, config, compiled, trials=3, seed=4))
    b = list(iter_trials(WORLD, config, stepwise, trials=3, seed=4))
    assert _numbers(a, compiled) == _numbers(b, stepwise)


def test_in_lockstep_too() -> None:
    configs = [_config(name) for name in ("default", "paper", "reward none", "directed")]
    jobs = [LearnerJob(WORLD, c, SinsLearner(c), trials=2, seed=7 + i)
            for i, c in enumerate(configs)]
    alone = [LearnerJob(WORLD, c, _stepwise(c), trials=2, seed=7 + i)
             for i, c in enumerate(configs)]
    together, apart = run_lockstep(jobs), run_lockstep(alone)
    for job, twin, x, y in zip(jobs, alone, together, apart, strict=True):
        assert isinstance(job.learner, SinsLearner) and isinstance(twin.learner, SinsLearner)
        assert _numbers(x, job.learner) == _numbers(y, twin.learner)


def test_every_cycle_but_the_first_ends_in_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """A default run ends every cycle in the kernel — reinforcing, exploring (on trial),
    creating cases — but a learner's very first (an empty library: the Python steps
    create the first case); the tests above compare them with the Python steps."""
    seen: Counter[int] = Counter()
    did: Counter[str] = Counter()
    kernel = cycle.interval_end

    def counted(*args: Any) -> int:
        code: int = kernel(*args)
        seen[code] += 1
        found = args[32]
        if code == cycle.DONE:
            did.update(name for name, i in (("explored", cycle.EXPLORED),
                                            ("on trial", cycle.ON_TRIAL),
                                            ("created", cycle.CREATED)) if found[i])
            did["reinforced"] += found[cycle.LEARNT] == cycle.REINFORCE
        return code

    monkeypatch.setattr(cycle, "interval_end", counted)
    config = _config("default")
    learner = SinsLearner(config)
    list(iter_trials(WORLD, config, learner, trials=2, seed=4))
    assert seen == {cycle.JUDGED: 1, cycle.DONE: learner.stats.cycles - 1}
    assert did["explored"] == did["on trial"] == learner.stats.explored > 0
    assert did["created"] == learner.stats.created - 1 > 0
    assert did["reinforced"] == learner.stats.reinforced > 0


@pytest.mark.parametrize("stepwise", [False, True])
def test_a_failed_retrieval_raises_the_scans_error(stepwise: bool) -> None:
    """The kernel learns, then leaves a failed scan to the learner, which raises its
    message, as the Python steps do."""
    config = _config("default")
    learner = _stepwise(config) if stepwise else SinsLearner(config)
    list(iter_trials(WORLD, config, learner, trials=1, seed=4))
    learner.library.cases[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="finite"):
        list(iter_trials(WORLD, config, learner, trials=1, seed=5))


def test_an_interval_before_the_trial_began_is_refused() -> None:
    learner = SinsLearner(_config("default"))
    perceiver = Perceiver("high", 1.0, 0.1, 1.0)
    with pytest.raises(RuntimeError, match="before its trial began"):
        learner._cycle(perceiver, 0.0)
