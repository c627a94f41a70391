"""A scratch variant for issue 29, not a configuration key: explored outputs judged over a
window of intervals instead of one (``benchmarks/cases-horizon.md``: over ten intervals a
bolder goal gain keeps paying, and brushing past obstacles is paid back).

The default learner explores after a bad interval and keeps the explored outputs in the
case if the *next* interval is good (``exploration: trial``, ``commit: good``). Here the
explored outputs run for the next ``H`` intervals whatever case is matched, nothing is
learnt meanwhile, and they go into the case that explored only if those intervals had no
collision and their mean reward beats the mean of the ``H`` intervals before the
exploration (:class:`WindowLearner`). Or (:class:`CaseWindowLearner`) they are the
candidate of the case position that explored, installed whenever the match is that
position, and judged over its next ``H`` intervals against its own outputs' last ``H``.
Everything else is the default learner (its Python cycle, the same functions). Each arm
4 development worlds × 6 learners × 30 trials from an empty library, common random
numbers (``benchmarks/learnlab.py``'s seeds), never the judging worlds.

``python -m benchmarks.window_trial [--out FILE]``
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.learnlab import arm_seed, world_set
from benchmarks.run import packages
from sins.agent.perception import J
from sins.agent.trials import iter_trials
from sins.cbr.exploration import Match
from sins.cbr.learner import SinsLearner, Verdict
from sins.config import SinsConfig
from sins.fileio import atomic_write_text
from sins.sim.world import World

ROOT_SEED = 2026
LEARNERS, TRIALS = 6, 30
WINDOWS = (5, 10)


@dataclass
class _Window:
    match: Match
    outputs: np.ndarray
    baseline: float
    rewards: list[float] = field(default_factory=list)
    bumps: int = 0


class WindowLearner(SinsLearner):
    """SINS whose explorations are judged over ``window`` intervals (module docstring)."""

    def __init__(self, config: SinsConfig, window: int) -> None:
        super().__init__(config)
        self.window = window
        self._rule = None  # the Python cycle: _learn and _adapt below are its steps
        self._open: _Window | None = None
        self._recent: deque[float] = deque(maxlen=window)
        self.accepted = self.rejected = 0

    def begin_trial(self, *args: Any, **kwargs: Any) -> Any:
        self._open = None
        self._recent.clear()
        return super().begin_trial(*args, **kwargs)

    def _learn(self, last: Any, trial: Any, env: Any, env_len: int, rho: float,
               contacts: int) -> Verdict:
        w = self._open
        if w is not None:  # judging an exploration: nothing else is learnt meanwhile
            w.rewards.append(1.0 - rho)
            w.bumps += contacts
            if len(w.rewards) == self.window:
                self._open = None
                if w.bumps == 0 and statistics.fmean(w.rewards) > w.baseline:
                    self.library.cases[w.match.n, w.match.q, J:] = w.outputs
                    self.accepted += 1
                else:
                    self.rejected += 1
            return Verdict()
        verdict = super()._learn(last, None, env, env_len, rho, contacts)
        self._recent.append(1.0 - rho)
        explored = self._trial
        if explored is not None:  # on trial for the window, not for one interval
            self._trial = None
            baseline = statistics.fmean(self._recent) if self._recent else 1.0 - rho
            self._open = _Window(explored.match, explored.outputs.copy(), baseline)
        return verdict

    def _adapt(self) -> None:
        if self._open is not None:
            self._set_outputs(self._open.outputs)
        else:
            super()._adapt()


@dataclass
class _Candidate:
    outputs: np.ndarray
    baseline: float
    rewards: list[float] = field(default_factory=list)
    bumps: int = 0


class CaseWindowLearner(SinsLearner):
    """SINS whose explored outputs are a case position's candidate, judged over the next
    ``window`` intervals that position directs (the others go on as by default): they
    are installed whenever the match is that position, and written into it only if those
    intervals had no collision and beat the mean reward of the position's own outputs
    over its last ``window`` intervals before."""

    def __init__(self, config: SinsConfig, window: int) -> None:
        super().__init__(config)
        self.window = window
        self._rule = None
        self._candidates: dict[tuple[int, int], _Candidate] = {}
        self._own: dict[tuple[int, int], deque[float]] = {}
        self._using: tuple[int, int] | None = None
        self.accepted = self.rejected = 0

    def begin_trial(self, *args: Any, **kwargs: Any) -> Any:
        self._using = None
        return super().begin_trial(*args, **kwargs)

    def _learn(self, last: Any, trial: Any, env: Any, env_len: int, rho: float,
               contacts: int) -> Verdict:
        reward = 1.0 - rho
        if last is not None and self._using == (last.n, last.q):
            key = (last.n, last.q)
            c = self._candidates[key]
            c.rewards.append(reward)
            c.bumps += contacts
            if len(c.rewards) == self.window:
                del self._candidates[key]
                if c.bumps == 0 and statistics.fmean(c.rewards) > c.baseline:
                    self.library.cases[last.n, last.q, J:] = c.outputs
                    self.accepted += 1
                else:
                    self.rejected += 1
            return Verdict()
        verdict = super()._learn(last, None, env, env_len, rho, contacts)
        if last is None:
            return verdict
        key = (last.n, last.q)
        own = self._own.setdefault(key, deque(maxlen=self.window))
        own.append(reward)
        explored = self._trial
        if explored is not None:
            self._trial = None
            if key not in self._candidates and self.library.n_cases > last.n:
                self._candidates[key] = _Candidate(explored.outputs.copy(), statistics.fmean(own))
        return verdict

    def _adapt(self) -> None:
        m = self._match
        c = None if m is None else self._candidates.get((m.n, m.q))
        if c is not None and m is not None:
            self._using = (m.n, m.q)
            self._set_outputs(c.outputs)
        else:
            self._using = None
            super()._adapt()


def _one(task: tuple[World, int | None, int]) -> dict[str, Any]:
    world, window, seed = task
    config = SinsConfig()
    learner: SinsLearner
    if window is None:
        learner = SinsLearner(config)
    elif window > 0:
        learner = WindowLearner(config, window)
    else:
        learner = CaseWindowLearner(config, -window)
    times = [r.result.time for r in iter_trials(world, config, learner, trials=TRIALS, seed=seed)]
    return {
        "times": times,
        "accepted": getattr(learner, "accepted", 0),
        "rejected": getattr(learner, "rejected", 0),
    }


def run(workers: int) -> str:
    worlds = world_set("dev")
    start = time.perf_counter()
    arms: list[tuple[str, int | None]] = [("default (one interval judges)", None)]
    arms += [(f"explorations judged over {h} intervals", h) for h in WINDOWS]
    arms += [(f"a case position's candidate, judged over its next {h}", -h) for h in WINDOWS]
    rows = []
    with ProcessPoolExecutor(workers) as pool:
        for name, window in arms:
            tasks = [
                (w, window, arm_seed(ROOT_SEED, "window", w.name, w.seed, i))
                for w in worlds
                for i in range(LEARNERS)
            ]
            out = list(pool.map(_one, tasks))
            t = np.array([o["times"] for o in out])
            early, late = float(np.median(t[:, :5])), float(np.median(t[:, -5:]))
            reached = float(np.mean(t[:, -5:] < 300.0))
            judged = sum(o["accepted"] + o["rejected"] for o in out)
            kept = sum(o["accepted"] for o in out) / judged if judged else float("nan")
            rows.append(
                f"| {name} | {early:.1f} | {late:.1f} | {late / early:.2f} | {reached:.1%} | "
                + (f"{judged:,} ({kept:.0%} kept)" if window is not None else "—")
                + " |"
            )
    return "\n".join([
        "# Explorations judged over a window (scratch variant, issue 29)",
        "",
        f"`python -m benchmarks.window_trial`: sins, {platform.machine()}, "
        f"{os.cpu_count()} cores, {workers} workers, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{time.perf_counter() - start:.0f} s wall; {packages()}. Each arm "
        f"{len(worlds)} development worlds (`benchmarks/learnlab.py`'s `dev`, 15 % clutter) × "
        f"{LEARNERS} learners × {TRIALS} trials from an empty library, the same seeds in "
        "every arm; medians of trials 1–5 and 26–30 (pooled), simulated seconds.",
        "",
        "| arm | trials 1–5 | 26–30 | late / early | reached late | explorations judged |",
        "|---|---:|---:|---:|---:|---|",
        *rows,
        "",
    ])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("benchmarks/window-trial.md"))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    text = run(args.workers)
    print(text)
    atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
