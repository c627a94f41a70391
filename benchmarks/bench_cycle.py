"""Benchmark and bit-identity reference of the interval learners' cycle
(``SinsLearner.end_interval``, ``MomentumLearner.end_interval``).

Two jobs:

* **identity** — :func:`digests` runs a few short trials of a set of learner
  configurations (:data:`CASES`) in two worlds and hashes every number they produce:
  each :class:`~sins.agent.trials.TrialRecord` field but ``wall_time`` (the result's path
  included) and the final case library's arrays. ``tests/cbr/cycle_identity.json``
  holds the digests of the code before the cycle was optimised; the test
  ``tests/cbr/test_cycle_identity.py`` fails if any number changes. Regenerate it (only
  when a change is *meant* to change numbers) with ``python -m benchmarks.bench_cycle
  --write-reference``.
* **timing** — the default run prints, per configuration, the median CPU µs of one
  ``end_interval`` call (``time.thread_time_ns`` around each call) and the whole
  trials' CPU µs per body step (lowest of ``--repeat`` runs).

Run with ``python -m benchmarks.bench_cycle`` (``--trials N``, ``--time-limit S``,
``--cases NAME…``). To time another tree's learners (e.g. main's) under the same load, run
this file with that tree first on ``PYTHONPATH``:
``PYTHONPATH=/path/to/main python benchmarks/bench_cycle.py``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sins.agent.trials import TrialRecord, iter_trials
from sins.config import SinsConfig, deep_merge, load_config
from sins.engine.lockstep import LearnerJob, run_lockstep
from sins.learners import Learner, make_learner
from sins.sim.world import World, load_world

ROOT = Path(__file__).resolve().parent.parent
WORLDS = ("clutter15", "box-canyon")
REFERENCE = ROOT / "tests" / "cbr" / "cycle_identity.json"
TRIALS = 6
TIME_LIMIT = 80.0
SEED = 1997

CASES: dict[str, tuple[str | None, dict[str, Any]]] = {
    "default": (None, {}),
    "paper": ("paper", {}),
    "cautious": ("cautious", {}),
    "stuck-window-3": (None, {"learner": {"stuck_window": 3}}),
    "exploration-case": (None, {"learner": {"exploration": "case"}}),
    "frozen-after-2": (None, {"learner": {"memory": "frozen", "freeze_after": 2}}),
    "momentum": (None, {"learner": {"kind": "momentum"}}),
    "representation-low": (None, {"learner": {"representation": "low"}}),
    "reward-none-reset": (None, {"learner": {"reward": "none", "memory": "reset"}}),
    "commit-better": (None, {"learner": {"commit": "better"}}),
    "select-best-current": (
        None, {"learner": {"adaptation": "select-best", "new_case_outputs": "current"}}
    ),
}
"""Name → (shipped configuration or ``None`` for the defaults, overrides)."""


BEFORE = {"navigator": {"avoid_past": {"gain": 0.0}}, "learner": {"stuck_window": 0}}
"""The reference numbers were written before the avoid-past schema and the default stuck
outcome existed: every case runs on the defaults from then (the paper's three schemas,
``stuck_window`` 0, unless the case sets it), so that what is compared is the CBR cycle.
A case of another learner (``learner: {kind: momentum}``) replaces the learner section
whole (:func:`sins.config.deep_merge`)."""


def case_config(name: str, time_limit: float = TIME_LIMIT) -> SinsConfig:
    """The configuration of :data:`CASES` ``name`` with trials of ``time_limit`` s, on the
    defaults of :data:`BEFORE`."""
    preset, over = CASES[name]
    base = deep_merge(load_config(preset).model_dump(mode="python"), BEFORE)
    return SinsConfig.model_validate(
        deep_merge(base, {**over, "trial": {"time_limit": time_limit}})
    )


def world(name: str) -> World:
    return load_world(ROOT / "worlds" / f"{name}.yaml")


def _hash_value(h: Any, value: Any) -> None:
    if isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())
    h.update(b"|")


def run_digest(name: str, world_name: str, trials: int = TRIALS,
               time_limit: float = TIME_LIMIT, trace: bool = False) -> str:
    """SHA-256 of every number ``trials`` trials of case ``name`` in ``world_name``
    produce (records but ``wall_time``, then the final library's arrays); with
    ``trace``, every ``CycleRecord`` (SINS) or adjustment (Learning Momentum) too."""
    config = case_config(name, time_limit)
    learner: Any = make_learner(config)
    h = hashlib.sha256()
    records = iter_trials(world(world_name), config, learner, trials=trials, seed=SEED)
    if trace and hasattr(learner, "on_cycle"):
        learner.on_cycle = lambda record: _hash_value(h, record)
    elif trace and hasattr(learner, "on_adjust"):
        learner.on_adjust = lambda t, situation, params: _hash_value(h, (t, situation, params))
    return _digest(h, records, learner)


def _digest(h: Any, records: Iterable[TrialRecord], learner: Learner) -> str:
    for rec in records:
        r = rec.result
        for value in (rec.trial, rec.experience, rec.seed, rec.n_cases, rec.mean_case_length,
                      r.time, r.reached, r.collisions, r.virtual_collisions, r.path_length,
                      r.steps, r.path):
            _hash_value(h, value)
    library = getattr(learner, "library", None)
    if library is not None:
        for attr in ("cases", "rewards", "lengths", "match_used", "match_mean", "match_var",
                     "pred_used", "pred_mean", "pred_var"):
            _hash_value(h, getattr(library, attr))
        _hash_value(h, (library.n_cases, library.experience))
    return h.hexdigest()


def lockstep_digests(world_name: str, trials: int = TRIALS,
                     time_limit: float = TIME_LIMIT) -> dict[str, str]:
    """:func:`run_digest` of every case in ``world_name``, all run at once by the batched
    engine (``sins.engine.run_lockstep``): its learners' rows match a lone learner's."""
    w = world(world_name)
    configs = {name: case_config(name, time_limit) for name in CASES}
    jobs = [LearnerJob(w, c, make_learner(c), trials, SEED) for c in configs.values()]
    results = run_lockstep(jobs)
    return {
        f"{name}/{world_name}": _digest(hashlib.sha256(), records, job.learner)
        for name, job, records in zip(configs, jobs, results, strict=True)
    }


def digests(trials: int = TRIALS, time_limit: float = TIME_LIMIT) -> dict[str, str]:
    """``"case/world"`` → :func:`run_digest` for every case and world, and
    ``"case/world/trace"`` for the first world with the cycles traced."""
    out: dict[str, str] = {}
    for name in CASES:
        for w in WORLDS:
            out[f"{name}/{w}"] = run_digest(name, w, trials, time_limit)
        out[f"{name}/{WORLDS[0]}/trace"] = run_digest(name, WORLDS[0], trials, time_limit, True)
    return out


def _timed(learner: Any, samples: list[int]) -> None:
    """Make ``learner.end_interval`` append its CPU ns per call to ``samples``."""
    inner: Callable[..., Any] = learner.end_interval

    def timed(*args: Any) -> Any:
        t0 = time.thread_time_ns()
        out = inner(*args)
        samples.append(time.thread_time_ns() - t0)
        return out

    learner.end_interval = timed


def time_cycles(name: str, world_name: str, trials: int, time_limit: float,
                lockstep: int = 0) -> tuple[float, float]:
    """Median CPU µs of one ``end_interval`` call and CPU µs per body step of the whole
    trials, for case ``name`` in ``world_name``: one learner through ``iter_trials``, or
    with ``lockstep`` N, N learners (seeds ``SEED``, ``SEED + 1``, …) in the batched
    engine (µs per robot step)."""
    config = case_config(name, time_limit)
    samples: list[int] = []
    w = world(world_name)
    t0 = time.thread_time_ns()
    if lockstep:
        jobs = [LearnerJob(w, config, make_learner(config), trials, SEED + i)
                for i in range(lockstep)]
        for job in jobs:
            _timed(job.learner, samples)
        steps = sum(r.result.steps for records in run_lockstep(jobs) for r in records)
    else:
        learner = make_learner(config)
        _timed(learner, samples)
        steps = sum(r.result.steps for r in iter_trials(w, config, learner, trials=trials,
                                                         seed=SEED))
    total = time.thread_time_ns() - t0
    return statistics.median(samples) / 1e3, total / 1e3 / max(1, steps)


def table(cases: list[str], trials: int, time_limit: float, lockstep: int, repeat: int) -> str:
    """The timing table (Markdown) of :func:`time_cycles` for ``cases`` in both worlds."""
    how = f"{lockstep} learners in lockstep" if lockstep else "one learner (iter_trials)"
    lines = [
        f"{how}, {trials} trials of at most {time_limit:g} s, lowest of {repeat} runs:",
        "",
        "| case | world | µs / end_interval (median) | CPU µs / body step |",
        "|---|---|---:|---:|",
    ]
    for name in cases:
        time_cycles(name, WORLDS[0], 1, 5.0, min(lockstep, 2))  # load kernels, warm caches
        for w in WORLDS:
            runs = [time_cycles(name, w, trials, time_limit, lockstep) for _ in range(repeat)]
            cycle, step = min(r[0] for r in runs), min(r[1] for r in runs)
            lines.append(f"| {name} | {w} | {cycle:.1f} | {step:.2f} |")
    return "\n".join(lines)


def run() -> str:
    """The Markdown section of ``benchmarks/results.md``: one learner, and 32 in the
    batched engine."""
    cases = ["default", "paper", "momentum"]
    return "\n\n".join(
        [
            "## The interval learners' cycle (`end_interval`)",
            "CPU time (`time.thread_time`) of one `end_interval` call — perceive, outcome, "
            "learn, retrieve, adapt — and of the whole trials per body step.",
            table(cases, 10, TIME_LIMIT, 0, 3),
            table(cases[:1], 3, TIME_LIMIT, 32, 2),
        ]
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write-reference", action="store_true",
                    help=f"write the identity digests to {REFERENCE.relative_to(ROOT)}")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--time-limit", type=float, default=TIME_LIMIT)
    ap.add_argument("--cases", nargs="*", default=["default", "paper", "momentum"])
    ap.add_argument("--lockstep", type=int, default=0, metavar="N",
                    help="time N learners of each case at once in the batched engine")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each row; the lowest of their medians is shown (the "
                         "least disturbed by other processes)")
    args = ap.parse_args()
    if args.write_reference:
        meta = {"trials": TRIALS, "time_limit": TIME_LIMIT, "seed": SEED}
        text = json.dumps({"meta": meta, "digests": digests()}, indent=1, sort_keys=True)
        REFERENCE.write_text(text + "\n")
        print(f"wrote {REFERENCE}")
        return
    print(table(args.cases, args.trials, args.time_limit, args.lockstep, args.repeat))


if __name__ == "__main__":
    main()
