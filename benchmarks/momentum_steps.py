"""Issue 29: Learning Momentum's step inside SINS' cases (``learner.momentum``), chosen on
development worlds, then judged on others.

The cases' gains stay near the centre of their ranges (``benchmarks/cases.md``): a case
changes only after a bad interval, by a random jump, and a good interval keeps whatever
was last drawn. With ``learner.momentum: STRATEGY`` every interval the installed gains
are the matched case's outputs plus one draw from Learning Momentum's delta table for the
interval's situation, and a good interval reinforces the case towards them: the case
keeps where the steps took it (docs/design.md, *Learning Momentum's step in the cases*).

Arms: SINS' default, with and without the steps (``steady``: ballooning, but progress
leaves the obstacle gain and the noise persistence alone; ``ballooning``: Learning
Momentum's own table), each beside its library reset every trial; ``--config directed``
(the steps summed while one case stays matched, ``learner.momentum_sum: case``, chosen on
the development worlds after the first run of this file) and the same with one step
from the case's outputs (``momentum_sum: one``, what ``directed`` was before); a scratch
variant (:class:`SummedSteps`: the steps summed over the whole trial, which lost);
Learning Momentum with either table; fixed gains.
Each arm ``learners`` × 30 trials in each world of a family, from an empty library, on
common random numbers (the same seeds in every arm).

``python -m benchmarks.momentum_steps`` (``make bench-momentum-steps``): the development
worlds (seeds 1–12 of the league's clutter15, mixed and traps families), then the judging
worlds (the league's, seeds 101–104) with the arms chosen → ``benchmarks/momentum-steps.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import mannwhitneyu

from benchmarks.learnlab import arm_seed
from benchmarks.run import packages
from sins.agent.params import PARAM_NAMES
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.library import K
from sins.config import SinsConfig, resolve_preset
from sins.fileio import atomic_write_text
from sins.league.suite import ClutterGenerator, MixedGenerator, TrapsGenerator
from sins.learners import make_learner
from sins.momentum.rules import step
from sins.sim.world import World

ROOT_SEED = 2026
TRIALS = 30
DEVELOPMENT = tuple(range(1, 13))
JUDGING = (101, 102, 103, 104)
FAMILIES: dict[str, ClutterGenerator | MixedGenerator | TrapsGenerator] = {
    "clutter15": ClutterGenerator(kind="clutter", clutter=0.15),
    "mixed": MixedGenerator(kind="mixed"),
    "traps": TrapsGenerator(kind="traps"),
}
"""The league's generators (``experiments/league.yaml``)."""


class SummedSteps(SinsLearner):
    """SINS with ``momentum`` whose steps add up over the whole trial, as Learning
    Momentum's gains do: the installed gains are the case's outputs plus the sum of the
    trial's steps so far (clipped to ±1 of each range), whichever case is matched. (Summed
    while one case stays matched, it is ``learner.momentum_sum: case``.)"""

    def __init__(self, config: SinsConfig) -> None:
        super().__init__(config)
        self._trial_sum = np.zeros(K)
        self._rule = None  # the cycle in Python, where _adapt is this class's

    def begin_trial(self, *args: Any, **kwargs: Any) -> Any:
        self._trial_sum = np.zeros(K)
        return super().begin_trial(*args, **kwargs)

    def _adapt(self) -> None:
        steps, situation = self._steps, self._situation
        self._steps = None  # the default's outputs, without its one step
        try:
            super()._adapt()
        finally:
            self._steps = steps
        if steps is None or situation is None or (self._trial is None and self._match is None):
            return
        change = step(steps[situation], self._draws.take(K))
        self._trial_sum = np.clip(self._trial_sum + change, -1.0, 1.0)
        self._set_outputs(self._outputs + self._trial_sum)


ARMS: dict[str, tuple[str, dict[str, Any]]] = {
    "sins": ("SINS, default", {}),
    "sins reset": ("SINS, default, library reset every trial", {"memory": "reset"}),
    "steps": ("SINS + steps (`momentum: steady`)", {"momentum": "steady"}),
    "steps reset": ("the same, library reset every trial",
                    {"momentum": "steady", "memory": "reset"}),
    "steps ballooning": ("SINS + steps of Momentum's own table (`momentum: ballooning`)",
                         {"momentum": "ballooning"}),
    "directed one": ("SINS, `directed` with one step (`momentum_sum: one`; steps, new cases "
                     "keep the gains, explore after 3)",
                     {"preset": "directed", "momentum_sum": "one"}),
    "directed one reset": ("the same, library reset every trial",
                           {"preset": "directed", "momentum_sum": "one", "memory": "reset"}),
    "current ea3": ("SINS, new cases keep the gains, explore after 3 (no steps)",
                    {"new_case_outputs": "current", "explore_after": 3}),
    "summed": ("SINS + the trial's steps summed (steady; scratch)", {"momentum": "steady"}),
    "directed": ("**SINS, `--config directed`** (its steps summed while one case stays "
                 "matched, `momentum_sum: case`)", {"preset": "directed"}),
    "directed reset": ("the same, library reset every trial",
                       {"preset": "directed", "memory": "reset"}),
    "momentum": ("Learning Momentum (ballooning)", {"kind": "momentum"}),
    "momentum steady": ("Learning Momentum, `strategy: steady`",
                        {"kind": "momentum", "strategy": "steady"}),
    "fixed centre": ("fixed: the centre gains", {"kind": "fixed"}),
    "fixed bold": ("fixed: obstacle 0.5, goal 2.0, noise 0, persistence 5",
                   {"kind": "fixed", "params": (0.5, 2.0, 0.0, 5.0)}),
}
"""Each arm: its label and its learner settings (``params``: fixed gains)."""

CHOSEN = ("sins", "sins reset", "directed one", "directed one reset", "directed",
          "directed reset", "momentum", "momentum steady", "fixed centre")
"""The arms run on the judging worlds."""


def arm_config(arm: str) -> SinsConfig:
    """The configuration of ``arm`` (:data:`ARMS`): SINS' defaults with its settings."""
    settings = dict(ARMS[arm][1])
    data: dict[str, Any] = {}
    preset = settings.pop("preset", None)
    if preset is not None:
        data["preset"] = preset
    params = settings.pop("params", None)
    if params is not None:
        data["params"] = dict(zip(PARAM_NAMES, params, strict=True))
    settings.setdefault("kind", "sins")
    data["learner"] = settings
    return SinsConfig.model_validate(resolve_preset(data, arm))


def _one(task: tuple[World, str, int]) -> tuple[list[float], np.ndarray]:
    """One learner's trial times, and the mean of the gains it set at the end of each
    control interval of its last five trials."""
    world, arm, seed = task
    config = arm_config(arm)
    learner: Any = SummedSteps(config) if arm == "summed" else make_learner(config)
    times: list[float] = []
    late: list[np.ndarray] = []
    if hasattr(learner, "end_interval"):
        inner = learner.end_interval

        def end_interval(interval: Any, percept: Any) -> Any:
            params = inner(interval, percept)
            if len(times) >= TRIALS - 5:
                late.append(params.as_array())
            return params

        learner.end_interval = end_interval
    for record in iter_trials(world, config, learner, trials=TRIALS, seed=seed):
        times.append(record.result.time)
    gains = np.mean(late, axis=0) if late else config.params.to_params().as_array()
    return times, gains


def _table(pool: ProcessPoolExecutor, family: str, seeds: tuple[int, ...], learners: int,
           arms: tuple[str, ...], gains_of: dict[str, np.ndarray]) -> list[str]:
    make = FAMILIES[family].make
    worlds = [make(s) for s in seeds]
    lines = [
        f"### {family}, seeds {seeds[0]}–{seeds[-1]}", "",
        "| arm | trials 1–5 | 26–30 | late / early | reached 1–5 | reached 26–30 "
        "| late vs SINS (HL ratio; p, one-sided) | vs its reset (p) |",
        "|---|---:|---:|---:|---:|---:|---|---|",
    ]
    late_of: dict[str, np.ndarray] = {}
    for arm in arms:
        tasks = [(w, arm, arm_seed(ROOT_SEED, "momentum-steps", family, s, i))
                 for w, s in zip(worlds, seeds, strict=True) for i in range(learners)]
        out = list(pool.map(_one, tasks))
        t = np.array([o[0] for o in out])
        label = ARMS[arm][0]
        if label.startswith("the same"):  # a reset arm: name the arm it is the same as
            label = f"{ARMS[arm.removesuffix(' reset')][0]}, library reset every trial"
        gains_of[f"{family}, seeds {seeds[0]}–{seeds[-1]}: {label}"] = np.mean(
            [o[1] for o in out], axis=0)
        early, late = float(np.median(t[:, :5])), float(np.median(t[:, -5:]))
        late_of[arm] = t[:, -5:].ravel()
        vs = reset = "—"
        if arm != "sins" and not arm.endswith("reset"):
            ratio = float(np.median(np.log(late_of[arm][:, None] / late_of["sins"][None, :])))
            p = mannwhitneyu(late_of[arm], late_of["sins"], alternative="less").pvalue
            vs = f"{np.exp(ratio):.3f}; {p:.2g}"
        if arm.endswith("reset"):
            full = arm.removesuffix(" reset")
            p = mannwhitneyu(late_of[full], late_of[arm], alternative="less").pvalue
            reset = f"{p:.2g} (the full learner faster)"
        lines.append(
            f"| {ARMS[arm][0]} | {early:.1f} | {late:.1f} | {late / early:.2f} "
            f"| {np.mean(t[:, :5] < 300.0):.0%} | {np.mean(t[:, -5:] < 300.0):.0%} "
            f"| {vs} | {reset} |")
        print(lines[-1], flush=True)
    return [*lines, ""]


def run(workers: int, learners: int, judging_learners: int) -> str:
    start = time.perf_counter()
    dev_arms = tuple(ARMS)
    body: list[str] = []
    gains_of: dict[str, np.ndarray] = {}
    with ProcessPoolExecutor(workers) as pool:
        body += ["## Development worlds (where the variant was chosen)", ""]
        for family in FAMILIES:
            body += _table(pool, family, DEVELOPMENT, learners, dev_arms, gains_of)
        body += ["## Judging worlds (nothing was chosen here)", ""]
        for family in FAMILIES:
            body += _table(pool, family, JUDGING, judging_learners, CHOSEN, gains_of)
    body += [
        "## The gains each arm sets late",
        "",
        "The mean of the gains set at the end of every control interval of trials 26–30 "
        "(learners pooled; fixed gains: the gains).",
        "",
        "| family and arm | " + " | ".join(PARAM_NAMES) + " |",
        "|---|" + "---:|" * len(PARAM_NAMES),
        *(f"| {name} | " + " | ".join(f"{g:.2f}" for g in gains) + " |"
          for name, gains in gains_of.items()),
        "",
    ]
    head = [
        "# Learning Momentum's step inside the cases (issue 29)",
        "",
        f"`make bench-momentum-steps` (`python -m benchmarks.momentum_steps`): sins, "
        f"{platform.machine()}, {os.cpu_count()} cores, {workers} workers, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{time.perf_counter() - start:.0f} s wall; {packages()}.",
        "",
        f"Each arm {learners} learners (judging worlds: {judging_learners}) × {TRIALS} "
        "trials in each world of a family, each learner from an empty library, the same "
        "seeds in every arm (common random numbers). Times are simulated seconds to the "
        "goal, 300 s when it is not reached; medians pool worlds and learners. *late vs "
        "SINS*: the Hodges–Lehmann ratio of the arm's trials 26–30 to the default's and "
        "the one-sided Mann–Whitney p that they are faster; *vs its reset*: the p that the "
        "full learner is faster late than the same learner with its library reset every "
        "trial (experience is what pays). The families are the league's generators "
        "(`experiments/league.yaml`): development seeds 1–12 here, judging seeds 101–104, "
        "the league's judging worlds.",
        "",
    ]
    return "\n".join(head + body)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/momentum-steps.md"))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--learners", type=int, default=3)
    parser.add_argument("--judging-learners", type=int, default=8)
    args = parser.parse_args()
    text = run(args.workers, args.learners, args.judging_learners)
    print(text)
    atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
